// libFuzzer harness (scripts/fuzz.sh): the density-grid loader on arbitrary bytes as a .vdb file,
// the way a scene's density.file reaches it (its seeds are truncated and corrupted copies of valid
// files). Only a vrc::Error with a one-line message under 1 KB may come out; libFuzzer's -rss_limit_mb
// and -malloc_limit_mb catch a file that makes OpenVDB allocate without bound, -timeout one that
// makes it read without end.
#include <cstddef>
#include <cstdint>
#include <string>
#include <fcntl.h>
#include <unistd.h>
#include "core/error.h"
#include "scene/density_grid.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // One file per process, rewritten for each input (the loader reads a path, as scenes name it).
  static const std::string path = "/tmp/vrc_fuzz_vdb_" + std::to_string(::getpid()) + ".vdb";
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) return 0;
  size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n <= 0) break;
    done += size_t(n);
  }
  ::close(fd);
  if (done != size) return 0;
  try {
    const auto grid = vrc::load_density_grid(path, "", {});
    if (!grid || grid->nanovdb.empty()) __builtin_trap();  // a grid that loads is a whole one
  } catch (const vrc::Error& e) {
    const std::string m = e.what();
    if (m.find('\n') != std::string::npos || m.size() >= 1024) __builtin_trap();
  }
  return 0;
}
