// The OpenCL device layer: device selection, include expansion of the embedded kernels, program
// builds (build log on failure), the on-disk binary cache and buffers.
#include <gtest/gtest.h>

#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "device/device.h"

using namespace vrc;
namespace fs = std::filesystem;

namespace {

// Sets (or unsets, with nullptr) an environment variable for one scope, restoring it afterwards.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = getenv(name)) old_ = std::string(old);
    if (value)
      setenv(name, value, 1);
    else
      unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_)
      setenv(name_.c_str(), old_->c_str(), 1);
    else
      unsetenv(name_.c_str());
  }

 private:
  std::string name_;
  std::optional<std::string> old_;
};

// A fresh empty folder, removed with everything in it at the end of the scope.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "vrc-test-device-XXXXXX").string();
    path_ = mkdtemp(&pattern[0]);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  std::vector<std::string> files() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(path_)) out.push_back(e.path().filename().string());
    return out;
  }

 private:
  fs::path path_;
};

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

const char* kAddOne =
    "kernel void add_one(global float* a, int n) {\n"
    "  int i = get_global_id(0);\n"
    "  if (i < n) a[i] = a[i] + 1.0f;\n"
    "}\n";

// Runs add_one from `program` over {0, 1, 2, 3} and returns the result.
std::vector<float> run_add_one(Device& device, cl_program program) {
  cl_int err = CL_SUCCESS;
  cl_kernel kernel = clCreateKernel(program, "add_one", &err);
  check_cl(err, "clCreateKernel");
  std::vector<float> data = {0, 1, 2, 3};
  Buffer buf = Buffer::upload(device, data, CL_MEM_READ_WRITE);
  int n = 4;
  check_cl(clSetKernelArg(kernel, 0, sizeof(cl_mem), buf.arg()), "clSetKernelArg");
  check_cl(clSetKernelArg(kernel, 1, sizeof(int), &n), "clSetKernelArg");
  size_t global = 4;
  check_cl(clEnqueueNDRangeKernel(device.queue(), kernel, 1, nullptr, &global, nullptr, 0, nullptr, nullptr),
           "clEnqueueNDRangeKernel");
  std::vector<float> out(4);
  buf.read(device, out.data(), out.size() * sizeof(float));
  clReleaseKernel(kernel);
  return out;
}

}  // namespace

TEST(Device, ListNamesEveryDevice) {
  auto devices = Device::list();
  ASSERT_FALSE(devices.empty());
  EXPECT_EQ(devices[0].rfind("0:0 ", 0), 0u) << devices[0];
  for (const auto& d : devices) {
    EXPECT_NE(d.find(" / "), std::string::npos) << d;
    EXPECT_EQ(d.back(), ')') << d;
  }
}

TEST(Device, CreateCpu) {
  auto d = Device::create("cpu");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->type(), "cpu");
  EXPECT_NE(d->context(), nullptr);
  EXPECT_NE(d->queue(), nullptr);
  EXPECT_NE(d->id(), nullptr);
  EXPECT_FALSE(d->name().empty());
  EXPECT_FALSE(d->platform().empty());
  EXPECT_NE(d->spec().find(':'), std::string::npos);
  // The spec it reports selects the same device again.
  auto again = Device::create(d->spec());
  EXPECT_EQ(again->id(), d->id());
}

TEST(Device, NoMatchListsTheAvailableDevices) {
  try {
    Device::create("7:7");
    FAIL() << "create(\"7:7\") succeeded";
  } catch (const Error& e) {
    EXPECT_EQ(e.code, VRC_ERROR_NO_DEVICE);
    std::string m = e.what();
    EXPECT_NE(m.find("no OpenCL device matches '7:7'"), std::string::npos) << m;
    EXPECT_NE(m.find("available: "), std::string::npos) << m;
    EXPECT_NE(m.find(Device::list()[0]), std::string::npos) << m;
  }
}

TEST(Device, MalformedSpecIsAnInvalidArgument) {
  for (const char* spec : {"banana", "1:", ":1", "0:0:0", "-1:0", "x:y"}) {
    try {
      Device::create(spec);
      ADD_FAILURE() << "create(\"" << spec << "\") succeeded";
    } catch (const Error& e) {
      EXPECT_EQ(e.code, VRC_ERROR_INVALID_ARGUMENT) << spec;
      EXPECT_NE(std::string(e.what()).find("invalid device spec"), std::string::npos) << e.what();
    }
  }
}

TEST(Device, DefaultFollowsVrcDeviceEnvironment) {
  {
    ScopedEnv env("VRC_DEVICE", "7:7");
    for (const char* spec : {"", "default"}) {
      try {
        Device::create(spec);
        ADD_FAILURE() << "VRC_DEVICE=7:7 was ignored";
      } catch (const Error& e) {
        EXPECT_EQ(e.code, VRC_ERROR_NO_DEVICE);
        EXPECT_NE(std::string(e.what()).find("$VRC_DEVICE"), std::string::npos) << e.what();
      }
    }
    // An explicit spec is not overridden by the environment.
    EXPECT_EQ(Device::create("0:0")->spec(), "0:0");
  }
  {
    ScopedEnv env("VRC_DEVICE", "cpu");
    EXPECT_EQ(Device::create("")->type(), "cpu");
  }
  {
    ScopedEnv env("VRC_DEVICE", nullptr);
    EXPECT_EQ(Device::create("default")->spec(), "0:0");
  }
}

TEST(Device, ErrorNames) {
  EXPECT_STREQ(cl_error_name(CL_SUCCESS), "CL_SUCCESS");
  EXPECT_STREQ(cl_error_name(CL_BUILD_PROGRAM_FAILURE), "CL_BUILD_PROGRAM_FAILURE");
  EXPECT_STREQ(cl_error_name(CL_INVALID_KERNEL_ARGS), "CL_INVALID_KERNEL_ARGS");
  EXPECT_NO_THROW(check_cl(CL_SUCCESS, "nothing"));
  try {
    check_cl(CL_OUT_OF_RESOURCES, "clEnqueueNDRangeKernel(vrc_pt)");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code, VRC_ERROR_DEVICE);
    EXPECT_STREQ(e.what(), "clEnqueueNDRangeKernel(vrc_pt): CL_OUT_OF_RESOURCES");
  }
}

TEST(Device, ExpandSourceOfAHeader) {
  std::string s = Device::expand_source("shared/types.h");
  EXPECT_EQ(s.rfind("#line 1 \"kernels/shared/types.h\"\n", 0), 0u) << s.substr(0, 80);
  EXPECT_NE(s.find("vrc_triangle"), std::string::npos);
  EXPECT_EQ(Device::expand_source("./shared/../shared/types.h"), s);
}

TEST(Device, ExpandSourceInlinesEveryIncludeOnce) {
  std::string s = Device::expand_source("pt.cl");
  EXPECT_EQ(s.rfind("#line 1 \"kernels/pt.cl\"\n", 0), 0u);
  // Several headers include shared/types.h; it is expanded exactly once.
  EXPECT_EQ(count(s, "#line 1 \"kernels/shared/types.h\""), 1u);
  // No quoted include is left for the OpenCL compiler to resolve.
  std::istringstream in(s);
  std::string line;
  while (std::getline(in, line)) {
    size_t first = line.find_first_not_of(" \t");
    std::string t = first == std::string::npos ? std::string() : line.substr(first);
    EXPECT_FALSE(t.rfind("#include \"", 0) == 0 || t.rfind("# include \"", 0) == 0) << line;
  }
  // After an included file, numbering returns to the includer's next line.
  EXPECT_NE(s.find("\"kernels/pt.cl\"\n"), s.rfind("\"kernels/pt.cl\"\n"));
}

TEST(Device, ExpandSourceOfAMissingFileThrows) {
  try {
    Device::expand_source("no/such/kernel.cl");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code, VRC_ERROR_DEVICE);
    EXPECT_NE(std::string(e.what()).find("no/such/kernel.cl"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Device::expand_source("../CMakeLists.txt"), Error);
  EXPECT_THROW(Device::expand_source(""), Error);
}

TEST(Device, BuildFailureCarriesTheBuildLog) {
  auto d = Device::create("cpu");
  const std::string broken =
      "kernel void broken(global float* a) {\n"
      "  a[0] = this_identifier_does_not_exist;\n"
      "}\n";
  try {
    cl_program p = d->build_source(broken, "", "kernels/broken.cl");
    clReleaseProgram(p);
    FAIL() << "a broken kernel built";
  } catch (const Error& e) {
    EXPECT_EQ(e.code, VRC_ERROR_DEVICE);
    std::string m = e.what();
    // The first line says why (the compiler's first error, bounded); the whole log follows it.
    const std::string head = "building kernels/broken.cl for " + d->name() + " failed: ";
    EXPECT_EQ(m.rfind(head, 0), 0u) << m;
    const size_t eol = m.find('\n');
    ASSERT_NE(eol, std::string::npos) << m;
    const std::string first = m.substr(0, eol);
    EXPECT_NE(first.find("error"), std::string::npos) << first;
    EXPECT_NE(first.find("this_identifier_does_not_exist"), std::string::npos) << first;
    EXPECT_LE(first.size(), head.size() + 200) << first;
    EXPECT_NE(m.find("this_identifier_does_not_exist", eol), std::string::npos) << m;
  }
}

TEST(Device, FirstBuildErrorIsBoundedAndSkipsWarnings) {
  const std::string log = "<source>:1:2: warning: unused variable 'x'\n"
                          "<source>:3:4: error: " + std::string(500, 'e') + "\n"
                          "<source>:5:6: error: second\n";
  const std::string first = first_build_error(log);
  EXPECT_EQ(first.rfind("<source>:3:4: error: eee", 0), 0u) << first;
  EXPECT_LE(first.size(), 200u);
  EXPECT_EQ(first.substr(first.size() - 3), "...");
  // Without a line that says "error", the first line that says anything.
  EXPECT_EQ(first_build_error("\n  \nCompilation failed\nmore"), "Compilation failed");
  EXPECT_EQ(first_build_error(""), "");
}

TEST(Device, BuildAndRunATinyKernel) {
  auto d = Device::create("cpu");
  cl_program p = d->build_source(kAddOne, "-DUNUSED=1", "add_one");
  std::vector<float> out = run_add_one(*d, p);
  clReleaseProgram(p);
  EXPECT_EQ(out, (std::vector<float>{1, 2, 3, 4}));
}

TEST(Device, ProgramsAreCachedOnDisk) {
  TempDir dir;
  ScopedEnv env("VRC_CACHE_DIR", (dir.path() / "nested" / "cache").string().c_str());
  const fs::path cache = dir.path() / "nested" / "cache";
  const std::string source = std::string("/* cache test */\n") + kAddOne;
  {
    auto d = Device::create("cpu");
    cl_program p = d->program_from_source(source, "", "cache test");
    EXPECT_EQ(d->source_builds(), 1);
    EXPECT_EQ(d->cache_loads(), 0);
    // The same request again comes from memory.
    EXPECT_EQ(d->program_from_source(source, "", "cache test"), p);
    EXPECT_EQ(d->source_builds(), 1);
    EXPECT_EQ(run_add_one(*d, p), (std::vector<float>{1, 2, 3, 4}));
  }
  ASSERT_TRUE(fs::is_directory(cache));
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(cache)) files.push_back(e.path().filename().string());
  ASSERT_EQ(files.size(), 1u);  // one binary, no temporary left behind
  EXPECT_EQ(files[0].size(), 16u + 4u) << files[0];
  EXPECT_EQ(files[0].substr(16), ".bin");

  {
    // A second Device (as in a new process) loads the binary instead of compiling.
    auto d = Device::create("cpu");
    cl_program p = d->program_from_source(source, "", "cache test");
    EXPECT_EQ(d->cache_loads(), 1);
    EXPECT_EQ(d->source_builds(), 0);
    EXPECT_EQ(run_add_one(*d, p), (std::vector<float>{1, 2, 3, 4}));
    // Other options are another program.
    d->program_from_source(source, "-DVARIANT=2", "cache test");
    EXPECT_EQ(d->source_builds(), 1);
  }
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(cache)) n += e.path().extension() == ".bin";
  EXPECT_EQ(n, 2u);

  // A damaged cache file is ignored (and replaced by a fresh build).
  for (const auto& e : fs::directory_iterator(cache)) {
    std::fstream f(e.path(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(40);
    f.write("garbage!", 8);
  }
  {
    auto d = Device::create("cpu");
    cl_program p = d->program_from_source(source, "", "cache test");
    EXPECT_EQ(d->cache_loads(), 0);
    EXPECT_EQ(d->source_builds(), 1);
    EXPECT_EQ(run_add_one(*d, p), (std::vector<float>{1, 2, 3, 4}));
  }
  {
    auto d = Device::create("cpu");
    d->program_from_source(source, "", "cache test");
    EXPECT_EQ(d->cache_loads(), 1);
  }
}

TEST(Device, UnusableCacheFolderIsSkippedSilently) {
  TempDir dir;
  const fs::path file = dir.path() / "a-file";
  std::ofstream(file) << "not a folder";
  ScopedEnv env("VRC_CACHE_DIR", (file / "cache").string().c_str());
  auto d = Device::create("cpu");
  cl_program p = d->program_from_source(std::string("/* unusable cache */\n") + kAddOne, "", "t");
  EXPECT_EQ(run_add_one(*d, p), (std::vector<float>{1, 2, 3, 4}));
  EXPECT_EQ(dir.files().size(), 1u);
}

TEST(Device, CacheFolderFallsBackToXdgThenHome) {
  {
    ScopedEnv a("VRC_CACHE_DIR", "/tmp/vrc-explicit");
    EXPECT_EQ(Device::cache_dir(), "/tmp/vrc-explicit");
  }
  {
    ScopedEnv a("VRC_CACHE_DIR", nullptr);
    ScopedEnv b("XDG_CACHE_HOME", "/tmp/xdg");
    EXPECT_EQ(Device::cache_dir(), "/tmp/xdg/vrc");
  }
  {
    ScopedEnv a("VRC_CACHE_DIR", nullptr);
    ScopedEnv b("XDG_CACHE_HOME", nullptr);
    ScopedEnv c("HOME", "/tmp/home");
    EXPECT_EQ(Device::cache_dir(), "/tmp/home/.cache/vrc");
  }
}

TEST(Device, BuffersRoundTripFillAndMove) {
  auto d = Device::create("cpu");
  std::vector<int> data = {1, 2, 3, 4, 5, 6, 7, 8};
  Buffer b = Buffer::upload(*d, data);
  EXPECT_EQ(b.bytes(), data.size() * sizeof(int));
  std::vector<int> out(8, 0);
  b.read(*d, out.data(), out.size() * sizeof(int));
  EXPECT_EQ(out, data);
  // Partial write at an offset.
  int nine = 9;
  b.write(*d, &nine, sizeof(int), 2 * sizeof(int));
  b.read(*d, out.data(), out.size() * sizeof(int));
  EXPECT_EQ(out[2], 9);
  // Out of range is refused.
  EXPECT_THROW(b.write(*d, data.data(), data.size() * sizeof(int), 4), Error);
  EXPECT_THROW(b.read(*d, out.data(), 4, b.bytes()), Error);

  b.fill_zero(*d);
  b.read(*d, out.data(), out.size() * sizeof(int));
  EXPECT_EQ(out, std::vector<int>(8, 0));

  cl_mem mem = b.mem();
  Buffer moved(std::move(b));
  EXPECT_EQ(moved.mem(), mem);
  EXPECT_EQ(b.mem(), nullptr);
  EXPECT_EQ(b.bytes(), 0u);
  Buffer assigned;
  assigned = std::move(moved);
  EXPECT_EQ(assigned.mem(), mem);
  EXPECT_EQ(moved.mem(), nullptr);

  // Empty uploads still allocate, so a kernel always gets a valid pointer.
  Buffer empty = Buffer::upload(*d, std::vector<float>{});
  EXPECT_NE(empty.mem(), nullptr);
}

TEST(Device, WorkGroupSizeStaysWithinTheKernelsAndTheDevicesLimits) {
  EXPECT_EQ(choose_work_group_size(0, 0), kWorkGroupSize);        // limits unknown
  EXPECT_EQ(choose_work_group_size(8192, 8192), kWorkGroupSize);  // a CPU runtime
  EXPECT_EQ(choose_work_group_size(48, 1024), 32u);               // a GPU kernel with many registers
  EXPECT_EQ(choose_work_group_size(1024, 16), 16u);
  EXPECT_EQ(choose_work_group_size(1, 1024), 1u);
  // On this device: within what it reports for a real kernel.
  auto d = Device::create("");
  cl_int err = CL_SUCCESS;
  cl_kernel k = clCreateKernel(d->program("trace.cl"), "vrc_trace_closest", &err);
  ASSERT_EQ(err, CL_SUCCESS);
  size_t limit = 0;
  ASSERT_EQ(clGetKernelWorkGroupInfo(k, d->id(), CL_KERNEL_WORK_GROUP_SIZE, sizeof limit, &limit, nullptr), CL_SUCCESS);
  const size_t local = d->local_size(k);
  EXPECT_LE(local, limit);
  EXPECT_GE(local, 1u);
  EXPECT_EQ(Device::global_size(100, local) % local, 0u);
  clReleaseKernel(k);
}

TEST(Device, ABufferAboveTheLargestAllocationIsRefusedClearly) {
  auto d = Device::create("");
  const unsigned long long largest = d->max_allocation();
  ASSERT_GT(largest, 0ull);
  try {
    Buffer b(*d, size_t(largest) + 1);
    FAIL() << "a buffer one byte above CL_DEVICE_MAX_MEM_ALLOC_SIZE was created";
  } catch (const Error& e) {
    EXPECT_EQ(e.code, VRC_ERROR_OUT_OF_MEMORY);
    EXPECT_NE(std::string(e.what()).find("CL_DEVICE_MAX_MEM_ALLOC_SIZE"), std::string::npos) << e.what();
  }
}

TEST(Device, ClStdFollowsTheDevicesOpenClCVersions) {
  auto d = Device::create("");
  EXPECT_TRUE(d->cl_std().rfind("-cl-std=CL1.2", 0) == 0 || d->cl_std().rfind("-cl-std=CL3.0", 0) == 0)
      << d->cl_std();
  // A 1.x or 2.x device never gets 3.0.
  char version[256] = {0};
  ASSERT_EQ(clGetDeviceInfo(d->id(), CL_DEVICE_VERSION, sizeof version - 1, version, nullptr), CL_SUCCESS);
  if (std::atoi(version + 7) < 3) {
    EXPECT_EQ(d->cl_std().rfind("-cl-std=CL1.2", 0), 0u) << version;
  }
}

TEST(Device, KernelWarningsAreErrorsWhenAsked) {
  const std::string warns = "#warning vrc test warning\nkernel void w(global float* a) { a[0] = 1.0f; }\n";
  {
    ScopedEnv e("VRC_KERNEL_WERROR", "1");
    auto d = Device::create("");
    EXPECT_NE(d->cl_std().find("-Werror"), std::string::npos);
    try {
      clReleaseProgram(d->build_source(warns, "", "kernels/warns.cl"));
      FAIL() << "a kernel with a warning built under VRC_KERNEL_WERROR=1";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("vrc test warning"), std::string::npos) << e.what();
    }
  }
  ScopedEnv e("VRC_KERNEL_WERROR", nullptr);
  auto d = Device::create("");
  EXPECT_EQ(d->cl_std().find("-Werror"), std::string::npos);
  clReleaseProgram(d->build_source(warns, "", "kernels/warns.cl"));
}
