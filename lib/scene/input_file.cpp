// Reading an input file (scene JSON, OBJ) whole, refusing what is not a bounded regular file
// before reading a byte of it: a FIFO or a terminal would block, a character device such as
// /dev/zero never ends, and a huge file would be read into memory only to fail later.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include "core/error.h"
#include "scene/checks.h"

namespace vrc::scene_detail {

namespace {

std::string file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string size_text(size_t bytes) {
  if (bytes >= (size_t(1) << 30) && bytes % (size_t(1) << 30) == 0) return std::to_string(bytes >> 30) + " GiB";
  if (bytes >= (size_t(1) << 20) && bytes % (size_t(1) << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
  return std::to_string(bytes) + " bytes";
}

}  // namespace

std::string read_text_file(const std::string& path, const char* what, size_t max_bytes) {
  const std::string name = std::string(what) + " " + squote(path);
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer. Regular files
  // ignore the flag.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) fail(VRC_ERROR_IO, "cannot open " + name + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    fail(VRC_ERROR_IO, "cannot read " + name + ": " + std::strerror(err));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    fail(VRC_ERROR_IO, "cannot read " + name + ": it is " + file_kind(st.st_mode) + ", not a regular file");
  }
  if (st.st_size < 0 || static_cast<unsigned long long>(st.st_size) > max_bytes) {
    ::close(fd);
    fail(VRC_ERROR_IO, "cannot read " + name + ": it has " + std::to_string(st.st_size) +
                           " bytes, more than the " + size_text(max_bytes) + " a " + what + " may have");
  }
  std::string data;
  data.reserve(static_cast<size_t>(st.st_size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      fail(VRC_ERROR_IO, "cannot read " + name + ": " + std::strerror(err));
    }
    // A file that grows while it is read is still held to the bound.
    if (data.size() + static_cast<size_t>(n) > max_bytes) {
      ::close(fd);
      fail(VRC_ERROR_IO, "cannot read " + name + ": it grew past the " + size_text(max_bytes) + " a " + what +
                             " may have while it was read");
    }
    data.append(buf, static_cast<size_t>(n));
  }
  ::close(fd);
  return data;
}

}  // namespace vrc::scene_detail
