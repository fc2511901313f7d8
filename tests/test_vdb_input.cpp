// Hostile .vdb files: truncated and corrupted copies of a valid one are refused quickly, within
// bounded memory, with one short line naming the file, and the same way on every run; the valid
// file still loads. (A copy cut at 250 bytes took 72 s and 18 GB; one byte in 37 randomised from
// byte 400 gave a 538 MB message.)
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>
#include <sys/resource.h>
#include <unistd.h>
#include "core/error.h"
#include "scene/density_grid.h"
#include "vrc.h"

using namespace vrc;
namespace fs = std::filesystem;

namespace {

std::vector<char> smoke40() {
  std::ifstream in(std::string(VRC_SOURCE_DIR) + "/tests/data/grids/smoke40.vdb", std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}

fs::path write_temp(const std::string& name, const std::vector<char>& bytes, size_t n) {
  const fs::path dir = fs::temp_directory_path() / ("vrc_vdb_input_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(n));
  return p;
}

long peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

struct Outcome {
  VRCError code = VRC_ERROR_NONE;
  std::string message;
  double seconds = 0;
};

Outcome load(const fs::path& p) {
  Outcome o;
  const auto start = std::chrono::steady_clock::now();
  try {
    load_density_grid(p.string(), "", {});
  } catch (const Error& e) {
    o.code = e.code;
    o.message = e.what();
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return o;
}

void expect_refused(const Outcome& o, const std::string& what) {
  EXPECT_NE(o.code, VRC_ERROR_NONE) << what;
  EXPECT_TRUE(o.code == VRC_ERROR_IO || o.code == VRC_ERROR_INVALID_ARGUMENT) << what << ": " << o.message;
  EXPECT_LT(o.message.size(), 1024u) << what;
  EXPECT_EQ(o.message.find('\n'), std::string::npos) << what;
  EXPECT_NE(o.message.find(".vdb"), std::string::npos) << what << ": " << o.message;
  EXPECT_LT(o.seconds, 2.0) << what << ": " << o.message;
}

}  // namespace

TEST(VdbInput, TruncatedFilesAreRefusedQuicklyInBoundedMemory) {
  const std::vector<char> file = smoke40();
  ASSERT_GT(file.size(), 40000u);
  const long rss_before = peak_rss_mib();
  std::vector<size_t> cuts;
  for (size_t n = 0; n <= 2000; n += 10) cuts.push_back(n);
  for (size_t n = 2000; n < file.size(); n += 997) cuts.push_back(n);
  cuts.push_back(file.size() - 1);
  for (size_t n : cuts) {
    const Outcome o = load(write_temp("cut.vdb", file, n));
    expect_refused(o, "cut at " + std::to_string(n));
    if (n == 250) {
      EXPECT_NE(o.message.find("truncated"), std::string::npos) << o.message;
    }
  }
  EXPECT_LT(peak_rss_mib() - rss_before, 200) << "peak resident memory grew";
  // The whole file still loads.
  EXPECT_EQ(load(write_temp("whole.vdb", file, file.size())).code, VRC_ERROR_NONE);
}

TEST(VdbInput, CorruptedFilesGiveTheSameShortMessageEveryRun) {
  const std::vector<char> file = smoke40();
  const long rss_before = peak_rss_mib();
  int refused = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    std::vector<char> bad = file;
    std::mt19937 rng(seed);
    // One byte in 37 randomised from byte 400 (the case), or a few bytes anywhere.
    if (seed <= 20) {
      for (size_t i = 400; i < bad.size(); i += 37) bad[i] = char(rng());
    } else {
      for (int k = 0; k < 4; ++k) bad[rng() % bad.size()] = char(rng());
    }
    const fs::path p = write_temp("bad.vdb", bad, bad.size());
    const Outcome first = load(p), second = load(p);
    EXPECT_EQ(first.code, second.code) << seed;
    EXPECT_EQ(first.message, second.message) << seed;
    if (first.code != VRC_ERROR_NONE) {
      ++refused;
      expect_refused(first, "seed " + std::to_string(seed));
    }
  }
  EXPECT_GT(refused, 20);
  EXPECT_LT(peak_rss_mib() - rss_before, 200) << "peak resident memory grew";
}

TEST(VdbInput, TheCApiMessageOfATruncatedFileIsOneShortLine) {
  // Python's add_grid_medium_file on the first 100 bytes raised a message of 843 M characters.
  const std::vector<char> file = smoke40();
  const fs::path p = write_temp("first100.vdb", file, 100);
  VRCDevice dev = vrcNewDevice(nullptr);
  ASSERT_NE(dev, nullptr);
  VRCScene s = vrcNewScene(dev);
  const float sigma_t[3] = {1, 1, 1}, albedo[3] = {0.8f, 0.8f, 0.8f};
  const char* message = nullptr;
  vrcGetError(dev, &message);  // an error another test left on this thread
  for (int run = 0; run < 3; ++run) {
    EXPECT_EQ(vrcSceneAddGridMediumFile(s, p.string().c_str(), nullptr, sigma_t, albedo, 0.0f, nullptr, 0, nullptr, 0),
              VRC_ERROR_IO);
    vrcGetError(dev, &message);
    ASSERT_NE(message, nullptr);
    EXPECT_LT(std::string(message).size(), 1024u);
    EXPECT_NE(std::string(message).find("truncated"), std::string::npos) << message;
  }
  vrcReleaseScene(s);
  vrcReleaseDevice(dev);
}

TEST(VdbInput, ACorruptCompressedBlockIsRefusedBeforeOpenVdbAllocatesItsNode) {
  // Found by the vdb fuzz harness: OpenVDB threw "Expected to decompress 120 bytes, got 0 bytes"
  // from inside a root child it had just allocated, and leaked it (270 KB per load).
  const fs::path p = fs::path(VRC_SOURCE_DIR) / "tests/fuzz/corpus/vdb/corrupt_blosc_block.vdb";
  const Outcome o = load(p);
  expect_refused(o, p.string());
  EXPECT_EQ(o.code, VRC_ERROR_IO);
  EXPECT_NE(o.message.find("not a readable OpenVDB file: a blosc block that does not decompress"), std::string::npos)
      << o.message;
}
