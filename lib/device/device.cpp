// OpenCL device layer: device selection, include expansion of the embedded kernel sources,
// program builds with an in-memory and an on-disk binary cache, and RAII buffers.
#include "device/device.h"
#include "core/quote.h"

#include <chrono>
#include <thread>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <unordered_map>

#include "core/error.h"
#include "device/embedded_kernels.h"
#include "device/settled_waits.h"

namespace vrc {

namespace fs = std::filesystem;

const char* cl_error_name(cl_int err) {
  switch (err) {
    case 0: return "CL_SUCCESS";
    case -1: return "CL_DEVICE_NOT_FOUND";
    case -2: return "CL_DEVICE_NOT_AVAILABLE";
    case -3: return "CL_COMPILER_NOT_AVAILABLE";
    case -4: return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
    case -5: return "CL_OUT_OF_RESOURCES";
    case -6: return "CL_OUT_OF_HOST_MEMORY";
    case -7: return "CL_PROFILING_INFO_NOT_AVAILABLE";
    case -8: return "CL_MEM_COPY_OVERLAP";
    case -9: return "CL_IMAGE_FORMAT_MISMATCH";
    case -10: return "CL_IMAGE_FORMAT_NOT_SUPPORTED";
    case -11: return "CL_BUILD_PROGRAM_FAILURE";
    case -12: return "CL_MAP_FAILURE";
    case -13: return "CL_MISALIGNED_SUB_BUFFER_OFFSET";
    case -14: return "CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST";
    case -15: return "CL_COMPILE_PROGRAM_FAILURE";
    case -16: return "CL_LINKER_NOT_AVAILABLE";
    case -17: return "CL_LINK_PROGRAM_FAILURE";
    case -18: return "CL_DEVICE_PARTITION_FAILED";
    case -19: return "CL_KERNEL_ARG_INFO_NOT_AVAILABLE";
    case -30: return "CL_INVALID_VALUE";
    case -31: return "CL_INVALID_DEVICE_TYPE";
    case -32: return "CL_INVALID_PLATFORM";
    case -33: return "CL_INVALID_DEVICE";
    case -34: return "CL_INVALID_CONTEXT";
    case -35: return "CL_INVALID_QUEUE_PROPERTIES";
    case -36: return "CL_INVALID_COMMAND_QUEUE";
    case -37: return "CL_INVALID_HOST_PTR";
    case -38: return "CL_INVALID_MEM_OBJECT";
    case -39: return "CL_INVALID_IMAGE_FORMAT_DESCRIPTOR";
    case -40: return "CL_INVALID_IMAGE_SIZE";
    case -41: return "CL_INVALID_SAMPLER";
    case -42: return "CL_INVALID_BINARY";
    case -43: return "CL_INVALID_BUILD_OPTIONS";
    case -44: return "CL_INVALID_PROGRAM";
    case -45: return "CL_INVALID_PROGRAM_EXECUTABLE";
    case -46: return "CL_INVALID_KERNEL_NAME";
    case -47: return "CL_INVALID_KERNEL_DEFINITION";
    case -48: return "CL_INVALID_KERNEL";
    case -49: return "CL_INVALID_ARG_INDEX";
    case -50: return "CL_INVALID_ARG_VALUE";
    case -51: return "CL_INVALID_ARG_SIZE";
    case -52: return "CL_INVALID_KERNEL_ARGS";
    case -53: return "CL_INVALID_WORK_DIMENSION";
    case -54: return "CL_INVALID_WORK_GROUP_SIZE";
    case -55: return "CL_INVALID_WORK_ITEM_SIZE";
    case -56: return "CL_INVALID_GLOBAL_OFFSET";
    case -57: return "CL_INVALID_EVENT_WAIT_LIST";
    case -58: return "CL_INVALID_EVENT";
    case -59: return "CL_INVALID_OPERATION";
    case -60: return "CL_INVALID_GL_OBJECT";
    case -61: return "CL_INVALID_BUFFER_SIZE";
    case -62: return "CL_INVALID_MIP_LEVEL";
    case -63: return "CL_INVALID_GLOBAL_WORK_SIZE";
    case -64: return "CL_INVALID_PROPERTY";
    case -65: return "CL_INVALID_IMAGE_DESCRIPTOR";
    case -66: return "CL_INVALID_COMPILER_OPTIONS";
    case -67: return "CL_INVALID_LINKER_OPTIONS";
    case -68: return "CL_INVALID_DEVICE_PARTITION_COUNT";
    case -69: return "CL_INVALID_PIPE_SIZE";
    case -70: return "CL_INVALID_DEVICE_QUEUE";
    case -71: return "CL_INVALID_SPEC_ID";
    case -72: return "CL_MAX_SIZE_RESTRICTION_EXCEEDED";
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
    default: return "unknown OpenCL error";
  }
}

void check_cl(cl_int err, const char* what) {
  if (err == CL_SUCCESS) return;
  std::string name = cl_error_name(err);
  if (name == "unknown OpenCL error") name += " " + std::to_string(err);
  if (err == CL_OUT_OF_HOST_MEMORY) fail(VRC_ERROR_OUT_OF_MEMORY, std::string(what) + ": " + name);
  fail(VRC_ERROR_DEVICE, std::string(what) + ": " + name);
}

// ---- enumeration ------------------------------------------------------------------------------

namespace {

std::string platform_string(cl_platform_id p, cl_platform_info what) {
  size_t size = 0;
  if (clGetPlatformInfo(p, what, 0, nullptr, &size) != CL_SUCCESS || size == 0) return "";
  std::string s(size, '\0');
  if (clGetPlatformInfo(p, what, size, &s[0], nullptr) != CL_SUCCESS) return "";
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string device_string(cl_device_id d, cl_device_info what) {
  size_t size = 0;
  if (clGetDeviceInfo(d, what, 0, nullptr, &size) != CL_SUCCESS || size == 0) return "";
  std::string s(size, '\0');
  if (clGetDeviceInfo(d, what, size, &s[0], nullptr) != CL_SUCCESS) return "";
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string device_type_name(cl_device_id d) {
  cl_device_type t = 0;
  if (clGetDeviceInfo(d, CL_DEVICE_TYPE, sizeof(t), &t, nullptr) != CL_SUCCESS) return "other";
  if (t & CL_DEVICE_TYPE_GPU) return "gpu";
  if (t & CL_DEVICE_TYPE_CPU) return "cpu";
  return "other";
}

struct PlatformDevices {
  cl_platform_id platform;
  std::vector<cl_device_id> devices;
};

// Every platform with its devices; no platform (or an ICD loader without any) is an empty list.
std::vector<PlatformDevices> enumerate() {
  cl_uint n = 0;
  cl_int err = clGetPlatformIDs(0, nullptr, &n);
  if (err == -1001 /* CL_PLATFORM_NOT_FOUND_KHR */ || n == 0) return {};
  check_cl(err, "clGetPlatformIDs");
  std::vector<cl_platform_id> ids(n);
  check_cl(clGetPlatformIDs(n, ids.data(), nullptr), "clGetPlatformIDs");
  std::vector<PlatformDevices> out;
  for (cl_platform_id p : ids) {
    PlatformDevices pd{p, {}};
    cl_uint m = 0;
    err = clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &m);
    if (err == CL_SUCCESS && m > 0) {
      pd.devices.resize(m);
      if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, m, pd.devices.data(), nullptr) != CL_SUCCESS)
        pd.devices.clear();
    }
    out.push_back(std::move(pd));
  }
  return out;
}

std::string describe(size_t p, size_t d, cl_platform_id platform, cl_device_id device) {
  return std::to_string(p) + ":" + std::to_string(d) + " " + platform_string(platform, CL_PLATFORM_NAME) +
         " / " + device_string(device, CL_DEVICE_NAME) + " (" + device_type_name(device) + ")";
}

std::string lower_trimmed(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  std::string out = s.substr(b, e - b);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool parse_index(const std::string& s, size_t& value) {
  if (s.empty() || s.size() > 6) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  value = static_cast<size_t>(std::stoul(s));
  return true;
}

}  // namespace

std::vector<std::string> Device::list() {
  std::vector<std::string> out;
  auto all = enumerate();
  for (size_t p = 0; p < all.size(); ++p)
    for (size_t d = 0; d < all[p].devices.size(); ++d)
      out.push_back(describe(p, d, all[p].platform, all[p].devices[d]));
  return out;
}

std::shared_ptr<Device> Device::create(const std::string& spec_in) {
  std::string spec = lower_trimmed(spec_in);
  std::string origin;
  if (spec.empty() || spec == "default") {
    const char* env = std::getenv("VRC_DEVICE");
    std::string env_spec = env ? lower_trimmed(env) : "";
    if (!env_spec.empty() && env_spec != "default") {
      spec = env_spec;
      origin = " (from $VRC_DEVICE)";
    } else {
      spec = "default";
    }
  }

  enum class Kind { First, Type, Index } kind;
  cl_device_type want_type = 0;
  size_t want_p = 0, want_d = 0;
  if (spec == "default") {
    kind = Kind::First;
  } else if (spec == "cpu" || spec == "gpu") {
    kind = Kind::Type;
    want_type = spec == "cpu" ? CL_DEVICE_TYPE_CPU : CL_DEVICE_TYPE_GPU;
  } else {
    size_t colon = spec.find(':');
    if (colon == std::string::npos || !parse_index(spec.substr(0, colon), want_p) ||
        !parse_index(spec.substr(colon + 1), want_d))
      fail(VRC_ERROR_INVALID_ARGUMENT, "invalid device spec " + squote(spec) + origin +
                                           ": expected \"default\", \"cpu\", \"gpu\" or \"P:D\" (e.g. \"0:0\")");
    kind = Kind::Index;
  }

  auto all = enumerate();
  cl_platform_id platform = nullptr;
  cl_device_id device = nullptr;
  size_t found_p = 0, found_d = 0;
  for (size_t p = 0; p < all.size() && !device; ++p) {
    for (size_t d = 0; d < all[p].devices.size() && !device; ++d) {
      bool match = false;
      if (kind == Kind::First) {
        match = true;
      } else if (kind == Kind::Type) {
        cl_device_type t = 0;
        match = clGetDeviceInfo(all[p].devices[d], CL_DEVICE_TYPE, sizeof(t), &t, nullptr) == CL_SUCCESS &&
                (t & want_type) != 0;
      } else {
        match = p == want_p && d == want_d;
      }
      if (match) {
        platform = all[p].platform;
        device = all[p].devices[d];
        found_p = p;
        found_d = d;
      }
    }
  }
  if (!device) {
    std::string available;
    for (size_t p = 0; p < all.size(); ++p)
      for (size_t d = 0; d < all[p].devices.size(); ++d)
        available += (available.empty() ? "" : "; ") + describe(p, d, all[p].platform, all[p].devices[d]);
    if (available.empty()) available = "none";
    fail(VRC_ERROR_NO_DEVICE, "no OpenCL device matches " + squote(spec) + origin + " (available: " + available + ")");
  }

  std::shared_ptr<Device> dev(new Device());
  cl_int err = CL_SUCCESS;
  cl_context_properties props[] = {CL_CONTEXT_PLATFORM, reinterpret_cast<cl_context_properties>(platform), 0};
  dev->context_ = clCreateContext(props, 1, &device, nullptr, nullptr, &err);
  check_cl(err, "clCreateContext");
  dev->device_ = device;
  dev->queue_ = clCreateCommandQueue(dev->context_, device, 0, &err);
  check_cl(err, "clCreateCommandQueue");
  dev->name_ = device_string(device, CL_DEVICE_NAME);
  dev->platform_ = platform_string(platform, CL_PLATFORM_NAME);
  dev->type_ = device_type_name(device);
  dev->driver_version_ = device_string(device, CL_DRIVER_VERSION);
  dev->spec_ = std::to_string(found_p) + ":" + std::to_string(found_d);
  dev->query_capabilities();
  return dev;
}

std::shared_ptr<Device> Device::from_cl(cl_context context, cl_device_id device, cl_command_queue queue) {
  require(context != nullptr, "the OpenCL context is NULL");
  require(device != nullptr, "the OpenCL device is NULL");
  require(queue != nullptr, "the OpenCL command queue is NULL");
  cl_context queue_context = nullptr;
  cl_device_id queue_device = nullptr;
  cl_command_queue_properties queue_props = 0;
  require(clGetCommandQueueInfo(queue, CL_QUEUE_CONTEXT, sizeof(queue_context), &queue_context, nullptr) ==
              CL_SUCCESS,
          "the OpenCL command queue is not a valid cl_command_queue");
  require(clGetCommandQueueInfo(queue, CL_QUEUE_DEVICE, sizeof(queue_device), &queue_device, nullptr) ==
              CL_SUCCESS,
          "the OpenCL command queue is not a valid cl_command_queue");
  require(clGetCommandQueueInfo(queue, CL_QUEUE_PROPERTIES, sizeof(queue_props), &queue_props, nullptr) ==
              CL_SUCCESS,
          "the OpenCL command queue is not a valid cl_command_queue");
  require(queue_context == context, "the OpenCL command queue does not belong to the given context");
  require(queue_device == device, "the OpenCL command queue does not belong to the given device");
  require((queue_props & CL_QUEUE_OUT_OF_ORDER_EXEC_MODE_ENABLE) == 0,
          "the OpenCL command queue must be in-order (CL_QUEUE_OUT_OF_ORDER_EXEC_MODE_ENABLE is set)");
  cl_platform_id platform = nullptr;
  require(clGetDeviceInfo(device, CL_DEVICE_PLATFORM, sizeof(platform), &platform, nullptr) == CL_SUCCESS,
          "the OpenCL device is not a valid cl_device_id");

  std::shared_ptr<Device> dev(new Device());
  check_cl(clRetainContext(context), "clRetainContext");
  dev->context_ = context;
  check_cl(clRetainCommandQueue(queue), "clRetainCommandQueue");
  dev->queue_ = queue;
  // Root devices ignore retain/release; sub-devices are counted, and the destructor releases it.
  check_cl(clRetainDevice(device), "clRetainDevice");
  dev->device_ = device;
  dev->name_ = device_string(device, CL_DEVICE_NAME);
  dev->platform_ = platform_string(platform, CL_PLATFORM_NAME);
  dev->type_ = device_type_name(device);
  dev->driver_version_ = device_string(device, CL_DRIVER_VERSION);
  dev->spec_ = "interop";
  dev->query_capabilities();
  return dev;
}

Device::~Device() {
  for (auto& kv : programs_) clReleaseProgram(kv.second);
  programs_.clear();
  if (queue_) {
    // Our own queue is drained first; a caller's queue (interop) is only released (flushed).
    if (spec_ != "interop") clFinish(queue_);
    clReleaseCommandQueue(queue_);
  }
  if (context_) clReleaseContext(context_);
  // Devices from create() are root devices (never retained); from_cl() retained its device.
  if (device_ && spec_ == "interop") clReleaseDevice(device_);
}

namespace {

// Set once a runtime kept a reference longer than wait_until_settled allows; then not waited for again.
std::atomic<bool> slow_release{false};

// Spins (yielding) until count() <= settled, for at most a second.
template <class Count>
void wait_until_settled(Count count, cl_uint settled) {
  if (slow_release) return;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  for (;;) {
    cl_uint refs = 0;
    if (!count(refs) || refs <= settled) return;
    if (std::chrono::steady_clock::now() > deadline) {
      slow_release = true;
      return;
    }
    std::this_thread::yield();
  }
}

}  // namespace

bool device_waits_gave_up() { return slow_release; }

unsigned long long Device::global_memory() const {
  cl_ulong bytes = 0;
  return clGetDeviceInfo(device_, CL_DEVICE_GLOBAL_MEM_SIZE, sizeof bytes, &bytes, nullptr) == CL_SUCCESS ? bytes : 0;
}

unsigned long long Device::max_allocation() const { return max_allocation_; }

namespace {

// OpenCL 3.0's query of every OpenCL C version a device compiles (absent from the 1.2 headers).
constexpr cl_device_info kDeviceOpenclCAllVersions = 0x1066;
struct NameVersion {
  cl_uint version;  // major << 22 | minor << 12 | patch
  char name[64];
};

bool compiles_opencl_c_3(cl_device_id device) {
  // "OpenCL 3.0 ...": only a 3.0 device answers the query; older ones may fail it or answer garbage.
  const std::string version = device_string(device, CL_DEVICE_VERSION);
  if (version.rfind("OpenCL ", 0) != 0 || std::atoi(version.c_str() + 7) < 3) return false;
  size_t size = 0;
  if (clGetDeviceInfo(device, kDeviceOpenclCAllVersions, 0, nullptr, &size) != CL_SUCCESS || size == 0) return false;
  std::vector<NameVersion> all(size / sizeof(NameVersion));
  if (all.empty() || clGetDeviceInfo(device, kDeviceOpenclCAllVersions, all.size() * sizeof(NameVersion),
                                     all.data(), nullptr) != CL_SUCCESS)
    return false;
  for (const NameVersion& v : all)
    if ((v.version >> 22) == 3) return true;
  return false;
}

}  // namespace

void Device::query_capabilities() {
  cl_ulong bytes = 0;
  if (clGetDeviceInfo(device_, CL_DEVICE_MAX_MEM_ALLOC_SIZE, sizeof bytes, &bytes, nullptr) == CL_SUCCESS)
    max_allocation_ = bytes;
  size_t size = 0;
  if (clGetDeviceInfo(device_, CL_DEVICE_MAX_WORK_ITEM_SIZES, 0, nullptr, &size) == CL_SUCCESS &&
      size >= sizeof(size_t)) {
    std::vector<size_t> sizes(size / sizeof(size_t));
    if (clGetDeviceInfo(device_, CL_DEVICE_MAX_WORK_ITEM_SIZES, sizes.size() * sizeof(size_t), sizes.data(),
                        nullptr) == CL_SUCCESS)
      max_work_item_size_ = sizes[0];
  }
  cl_std_ = compiles_opencl_c_3(device_) ? "-cl-std=CL3.0" : "-cl-std=CL1.2";
  // The tests build with warnings as errors, so every kernel stays warning-free on every
  // implementation they run on; a user's build never fails on a new compiler's new warning.
  const char* werror = std::getenv("VRC_KERNEL_WERROR");
  if (werror && std::string(werror) == "1") cl_std_ += " -Werror";
}

size_t choose_work_group_size(size_t kernel_limit, size_t device_limit) {
  size_t limit = kWorkGroupSize;
  if (kernel_limit > 0) limit = std::min(limit, kernel_limit);
  if (device_limit > 0) limit = std::min(limit, device_limit);
  size_t local = 1;
  while (local * 2 <= limit) local *= 2;  // a power of two, so a group still fills a SIMD width evenly
  return local;
}

size_t Device::local_size(cl_kernel kernel) const {
  size_t kernel_limit = 0;
  if (clGetKernelWorkGroupInfo(kernel, device_, CL_KERNEL_WORK_GROUP_SIZE, sizeof kernel_limit, &kernel_limit,
                               nullptr) != CL_SUCCESS)
    kernel_limit = 0;
  return choose_work_group_size(kernel_limit, max_work_item_size_);
}

void Device::wait(cl_event event, const char* what, cl_uint settled_refs) {
  const cl_int err = clWaitForEvents(1, &event);
  if (err == CL_SUCCESS)
    wait_until_settled([&](cl_uint& refs) {
      return clGetEventInfo(event, CL_EVENT_REFERENCE_COUNT, sizeof refs, &refs, nullptr) == CL_SUCCESS;
    }, settled_refs);
  clReleaseEvent(event);
  check_cl(err, what);
}

// ---- include expansion ------------------------------------------------------------------------

namespace {

const std::unordered_map<std::string, const char*>& embedded_files() {
  static const std::unordered_map<std::string, const char*> files = [] {
    std::unordered_map<std::string, const char*> m;
    for (int i = 0; i < kEmbeddedKernelCount; ++i) m.emplace(kEmbeddedKernels[i].path, kEmbeddedKernels[i].text);
    return m;
  }();
  return files;
}

// "a/./b/../c.h" -> "a/c.h"; "" when the path leaves the kernels/ root or is absolute.
std::string normalize_path(const std::string& path) {
  if (path.empty() || path[0] == '/') return "";
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(path);
  while (std::getline(in, part, '/')) {
    if (part.empty() || part == ".") continue;
    if (part == "..") {
      if (parts.empty()) return "";
      parts.pop_back();
    } else {
      parts.push_back(part);
    }
  }
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : "/") + p;
  return out;
}

std::string folder_of(const std::string& path) {
  size_t slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash + 1);
}

// Parses `#include "name"` (whitespace allowed around '#'); false for any other line.
bool parse_quoted_include(const std::string& line, std::string& name) {
  size_t i = 0, n = line.size();
  auto skip_space = [&] {
    while (i < n && (line[i] == ' ' || line[i] == '\t')) ++i;
  };
  skip_space();
  if (i >= n || line[i] != '#') return false;
  ++i;
  skip_space();
  if (line.compare(i, 7, "include") != 0) return false;
  i += 7;
  skip_space();
  if (i >= n || line[i] != '"') return false;
  size_t end = line.find('"', i + 1);
  if (end == std::string::npos) return false;
  name = line.substr(i + 1, end - i - 1);
  return !name.empty();
}

struct Expander {
  std::set<std::string> included;
  std::string out;

  void expand(const std::string& path, const char* text) {
    included.insert(path);
    out += "#line 1 \"kernels/" + path + "\"\n";
    std::istringstream in(text);
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      std::string name;
      if (!parse_quoted_include(line, name)) {
        out += line;
        out += '\n';
        continue;
      }
      std::string resolved;
      const char* child = nullptr;
      for (const std::string& candidate : {normalize_path(name), normalize_path(folder_of(path) + name)}) {
        if (candidate.empty()) continue;
        auto it = embedded_files().find(candidate);
        if (it != embedded_files().end()) {
          resolved = candidate;
          child = it->second;
          break;
        }
      }
      if (!child)
        fail(VRC_ERROR_DEVICE, "kernels/" + path + ":" + std::to_string(number) + ": included file \"" + name +
                                   "\" is not among the embedded kernel sources");
      if (included.count(resolved)) {
        out += "\n";  // already expanded once: keeps the line numbering without a #line
        continue;
      }
      expand(resolved, child);
      out += "#line " + std::to_string(number + 1) + " \"kernels/" + path + "\"\n";
    }
  }
};

}  // namespace

std::string Device::expand_source(const std::string& main_file) {
  std::string path = normalize_path(main_file.rfind("kernels/", 0) == 0 ? main_file.substr(8) : main_file);
  auto it = path.empty() ? embedded_files().end() : embedded_files().find(path);
  if (it == embedded_files().end())
    fail(VRC_ERROR_DEVICE, "kernel source \"kernels/" + main_file + "\" is not among the embedded kernel sources");
  Expander e;
  e.expand(path, it->second);
  return e.out;
}

// ---- programs and the binary cache ------------------------------------------------------------

namespace {

struct Fnv1a {
  uint64_t h = 1469598103934665603ull;
  void add(const void* data, size_t n) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ull;
    }
  }
  // Length-prefixed so that ("ab","c") and ("a","bc") hash differently.
  void add(const std::string& s) {
    uint64_t n = s.size();
    add(&n, sizeof(n));
    add(s.data(), s.size());
  }
};

std::string hex64(uint64_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, v >>= 4) s[i] = digits[v & 15];
  return s;
}

const char kCacheMagic[8] = {'V', 'R', 'C', 'P', 'R', 'O', 'G', '1'};

// A cache file: magic, payload size, FNV-1a of the payload, payload (the CL program binary).
bool read_cache_file(const fs::path& file, std::vector<unsigned char>& payload) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  char magic[8];
  uint64_t size = 0, hash = 0;
  if (!in.read(magic, 8) || std::memcmp(magic, kCacheMagic, 8) != 0) return false;
  if (!in.read(reinterpret_cast<char*>(&size), 8) || !in.read(reinterpret_cast<char*>(&hash), 8)) return false;
  if (size == 0 || size > (uint64_t(1) << 32)) return false;
  payload.resize(size);
  if (!in.read(reinterpret_cast<char*>(payload.data()), static_cast<std::streamsize>(size))) return false;
  Fnv1a f;
  f.add(payload.data(), payload.size());
  return f.h == hash;
}

void write_cache_file(const fs::path& file, const std::vector<unsigned char>& payload) {
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  if (ec) return;
  static std::atomic<unsigned> counter{0};
  fs::path tmp = file;
  tmp += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return;
    Fnv1a f;
    f.add(payload.data(), payload.size());
    uint64_t size = payload.size(), hash = f.h;
    out.write(kCacheMagic, 8);
    out.write(reinterpret_cast<const char*>(&size), 8);
    out.write(reinterpret_cast<const char*>(&hash), 8);
    out.write(reinterpret_cast<const char*>(payload.data()), static_cast<std::streamsize>(payload.size()));
    out.close();
    if (!out) {
      fs::remove(tmp, ec);
      return;
    }
  }
  fs::rename(tmp, file, ec);
  if (ec) fs::remove(tmp, ec);
}

std::string build_log(cl_program program, cl_device_id device) {
  size_t size = 0;
  if (clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, 0, nullptr, &size) != CL_SUCCESS || size == 0)
    return "";
  std::string log(size, '\0');
  if (clGetProgramBuildInfo(program, device, CL_PROGRAM_BUILD_LOG, size, &log[0], nullptr) != CL_SUCCESS) return "";
  while (!log.empty() && (log.back() == '\0' || log.back() == '\n' || log.back() == ' ')) log.pop_back();
  return log;
}

}  // namespace

std::string first_build_error(const std::string& log) {
  constexpr size_t kMax = 200;
  std::string first, line;
  std::istringstream in(log);
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t b = line.find_first_not_of(" \t");
    if (b == std::string::npos) continue;
    line = line.substr(b);
    if (first.empty()) first = line;
    // Compilers write "file:line:col: error: ..." (clang: PoCL, Intel) or "... ERROR ..." (some GPU drivers).
    std::string lower = line;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower.find("error") != std::string::npos) {
      first = line;
      break;
    }
  }
  if (first.size() > kMax) first = first.substr(0, kMax - 3) + "...";
  return first;
}

std::string Device::cache_dir() {
  auto env = [](const char* name) -> std::string {
    const char* v = std::getenv(name);
    return v ? std::string(v) : std::string();
  };
  std::string dir = env("VRC_CACHE_DIR");
  if (!dir.empty()) return dir;
  dir = env("XDG_CACHE_HOME");
  if (!dir.empty()) return (fs::path(dir) / "vrc").string();
  dir = env("HOME");
  if (!dir.empty()) return (fs::path(dir) / ".cache" / "vrc").string();
  return "";
}

std::string Device::full_options(const std::string& options) const {
  return options.empty() ? cl_std_ : cl_std_ + " " + options;
}

cl_program Device::build_source(const std::string& source, const std::string& options, const std::string& label) {
  const char* text = source.c_str();
  size_t length = source.size();
  cl_int err = CL_SUCCESS;
  cl_program program = clCreateProgramWithSource(context_, 1, &text, &length, &err);
  check_cl(err, "clCreateProgramWithSource");
  std::string opts = full_options(options);
  err = clBuildProgram(program, 1, &device_, opts.c_str(), nullptr, nullptr);
  if (err != CL_SUCCESS) {
    std::string log = build_log(program, device_);
    clReleaseProgram(program);
    if (err == CL_OUT_OF_HOST_MEMORY) fail(VRC_ERROR_OUT_OF_MEMORY, "building " + label + ": out of host memory");
    if (log.empty()) log = std::string("(no build log; ") + cl_error_name(err) + ")";
    // The cause on the first line, which is all a one-line report (vrc-render without -v) shows.
    fail(VRC_ERROR_DEVICE, "building " + label + " for " + name_ + " failed: " + first_build_error(log) + "\n" + log);
  }
  return program;
}

cl_program Device::program(const std::string& main_file, const std::string& options) {
  std::string source = expand_source(main_file);
  return program_from_source(source, options, "kernels/" + main_file);
}

cl_program Device::program_from_source(const std::string& source, const std::string& options,
                                       const std::string& label) {
  Fnv1a f;
  f.add(std::string("vrc program cache 1"));
  f.add(source);
  f.add(full_options(options));
  f.add(name_);
  f.add(driver_version_);
  f.add(platform_);
  const std::string key = hex64(f.h);

  std::lock_guard<std::mutex> lock(mutex_);
  auto it = programs_.find(key);
  if (it != programs_.end()) return it->second;

  const std::string dir = cache_dir();
  const fs::path file = dir.empty() ? fs::path() : fs::path(dir) / (key + ".bin");
  cl_program program = nullptr;

  // The disk cache: any failure (missing, corrupt, rejected by the driver) falls back to a source build.
  std::vector<unsigned char> binary;
  if (!dir.empty() && read_cache_file(file, binary)) {
    const unsigned char* ptr = binary.data();
    size_t size = binary.size();
    cl_int status = CL_SUCCESS, err = CL_SUCCESS;
    cl_program p = clCreateProgramWithBinary(context_, 1, &device_, &size, &ptr, &status, &err);
    if (err == CL_SUCCESS && status == CL_SUCCESS && p) {
      std::string opts = full_options(options);
      if (clBuildProgram(p, 1, &device_, opts.c_str(), nullptr, nullptr) == CL_SUCCESS) {
        program = p;
        ++cache_loads_;
      } else {
        clReleaseProgram(p);
      }
    } else if (p) {
      clReleaseProgram(p);
    }
  }

  if (!program) {
    program = build_source(source, options, label);
    ++source_builds_;
    if (!dir.empty()) {
      size_t size = 0;
      if (clGetProgramInfo(program, CL_PROGRAM_BINARY_SIZES, sizeof(size), &size, nullptr) == CL_SUCCESS &&
          size > 0) {
        std::vector<unsigned char> payload(size);
        unsigned char* ptr = payload.data();
        if (clGetProgramInfo(program, CL_PROGRAM_BINARIES, sizeof(ptr), &ptr, nullptr) == CL_SUCCESS)
          write_cache_file(file, payload);
      }
    }
  }
  try {
    programs_.emplace(key, program);
  } catch (...) {
    clReleaseProgram(program);
    throw;
  }
  return program;
}

// ---- buffers ----------------------------------------------------------------------------------

Buffer::Buffer(Device& device, size_t bytes, cl_mem_flags flags) {
  // Refused here rather than left to the runtime: PoCL allocates past its stated limit, a GPU
  // driver may fail only at the first launch that touches the buffer.
  const unsigned long long limit = device.max_allocation();
  if (limit > 0 && bytes > limit)
    fail(VRC_ERROR_OUT_OF_MEMORY, "a device buffer of " + std::to_string(bytes) + " bytes exceeds " +
                                      device.name() + "'s largest allocation (CL_DEVICE_MAX_MEM_ALLOC_SIZE, " +
                                      std::to_string(limit) + " bytes)");
  cl_int err = CL_SUCCESS;
  // A zero-byte request still gets a small allocation so kernels always receive a valid pointer.
  mem_ = clCreateBuffer(device.context(), flags, std::max<size_t>(bytes, 16), nullptr, &err);
  // Above the device's largest allocation (CL_INVALID_BUFFER_SIZE) is out of memory too.
  if (err == CL_MEM_OBJECT_ALLOCATION_FAILURE || err == CL_OUT_OF_RESOURCES || err == CL_OUT_OF_HOST_MEMORY ||
      err == CL_INVALID_BUFFER_SIZE)
    fail(VRC_ERROR_OUT_OF_MEMORY, "clCreateBuffer (" + std::to_string(bytes) + " bytes): " + cl_error_name(err));
  check_cl(err, "clCreateBuffer");
  bytes_ = bytes;
}

Buffer::~Buffer() { release(); }

void Buffer::release() {
  if (!mem_) return;
  // A finished command may still hold the buffer (PoCL drops it on its worker thread, see
  // Device::wait); releasing ours before that would leave the free, and the release of the
  // buffer's last event with its queue reference, to that thread, after vrc returned.
  wait_until_settled([&](cl_uint& refs) {
    return clGetMemObjectInfo(mem_, CL_MEM_REFERENCE_COUNT, sizeof refs, &refs, nullptr) == CL_SUCCESS;
  }, 1);
  clReleaseMemObject(mem_);
  mem_ = nullptr;
}

Buffer::Buffer(Buffer&& o) noexcept : mem_(o.mem_), bytes_(o.bytes_) {
  o.mem_ = nullptr;
  o.bytes_ = 0;
}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    release();
    mem_ = o.mem_;
    bytes_ = o.bytes_;
    o.mem_ = nullptr;
    o.bytes_ = 0;
  }
  return *this;
}

void Buffer::write(Device& device, const void* data, size_t bytes, size_t offset) {
  require(mem_ != nullptr, "write to an empty buffer", VRC_ERROR_INVALID_OPERATION);
  require(offset <= bytes_ && bytes <= bytes_ - offset,
          "buffer write of " + std::to_string(bytes) + " bytes at offset " + std::to_string(offset) +
              " exceeds the buffer (" + std::to_string(bytes_) + " bytes)");
  if (bytes == 0) return;
  cl_event done = nullptr;
  check_cl(clEnqueueWriteBuffer(device.queue(), mem_, CL_TRUE, offset, bytes, data, 0, nullptr, &done),
           "clEnqueueWriteBuffer");
  device.wait(done, "clEnqueueWriteBuffer", 2);
}

void Buffer::read(Device& device, void* data, size_t bytes, size_t offset) const {
  require(mem_ != nullptr, "read from an empty buffer", VRC_ERROR_INVALID_OPERATION);
  require(offset <= bytes_ && bytes <= bytes_ - offset,
          "buffer read of " + std::to_string(bytes) + " bytes at offset " + std::to_string(offset) +
              " exceeds the buffer (" + std::to_string(bytes_) + " bytes)");
  if (bytes == 0) return;
  cl_event done = nullptr;
  check_cl(clEnqueueReadBuffer(device.queue(), mem_, CL_TRUE, offset, bytes, data, 0, nullptr, &done),
           "clEnqueueReadBuffer");
  device.wait(done, "clEnqueueReadBuffer", 2);
}

void Buffer::fill_zero(Device& device) {
  require(mem_ != nullptr, "fill of an empty buffer", VRC_ERROR_INVALID_OPERATION);
  if (bytes_ == 0) return;
  const cl_uchar zero = 0;
  cl_event done = nullptr;
  check_cl(clEnqueueFillBuffer(device.queue(), mem_, &zero, sizeof(zero), 0, bytes_, 0, nullptr, &done),
           "clEnqueueFillBuffer");
  device.wait(done, "clEnqueueFillBuffer", 2);
}

void copy_buffer(Device& device, cl_mem from, cl_mem to, size_t bytes) {
  cl_event done = nullptr;
  check_cl(clEnqueueCopyBuffer(device.queue(), from, to, 0, 0, bytes, 0, nullptr, &done), "clEnqueueCopyBuffer");
  device.wait(done, "clEnqueueCopyBuffer", 3);  // ours, and the two buffers'
}

}  // namespace vrc
