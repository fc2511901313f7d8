// An OpenCL device vrc runs on: its context and queue (owned or the caller's, retained),
// program builds from the embedded kernel sources with a binary cache, and buffers.
#pragma once
#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 120
#endif
#include <CL/cl.h>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace vrc {

// Work-group size of every 1D launch where the kernel allows it (Device::local_size). Fixed,
// because PoCL compiles a kernel per local size: a runtime-chosen size that follows the global size
// would recompile for every new batch size. 64 is a multiple of every GPU's SIMD width.
constexpr size_t kWorkGroupSize = 64;

// The work-group size of a 1D launch: kWorkGroupSize, or the largest power of two below it within
// the kernel's and the device's limits (CL_KERNEL_WORK_GROUP_SIZE, CL_DEVICE_MAX_WORK_ITEM_SIZES[0];
// 0: unknown). A GPU lowers the kernel's limit for kernels that use many registers, and a launch
// above it fails (CL_INVALID_WORK_GROUP_SIZE); CPU runtimes allow thousands.
size_t choose_work_group_size(size_t kernel_limit, size_t device_limit);

// Throws vrc::Error(VRC_ERROR_DEVICE, "<what>: <CL error name>") when err != CL_SUCCESS.
void check_cl(cl_int err, const char* what);
const char* cl_error_name(cl_int err);

// The line of a compiler's build log that says why the build failed: the first line containing
// "error" (else the first non-blank one), at most 200 characters ("..." ends a cut one).
std::string first_build_error(const std::string& log);

class Device {
 public:
  // spec: "" / "default" -> $VRC_DEVICE if set, else the first device; "cpu", "gpu", "P:D".
  static std::shared_ptr<Device> create(const std::string& spec);
  // Wraps the caller's objects (retained here, released in the destructor).
  static std::shared_ptr<Device> from_cl(cl_context context, cl_device_id device, cl_command_queue queue);
  // One line per device: "P:D <platform> / <device> (<type>)".
  static std::vector<std::string> list();
  ~Device();
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  cl_context context() const { return context_; }
  cl_device_id id() const { return device_; }
  cl_command_queue queue() const { return queue_; }
  const std::string& name() const { return name_; }
  const std::string& platform() const { return platform_; }
  const std::string& type() const { return type_; }  // "cpu", "gpu" or "other"
  const std::string& spec() const { return spec_; }  // "P:D", or "interop"
  // CL_DEVICE_GLOBAL_MEM_SIZE and CL_DEVICE_MAX_MEM_ALLOC_SIZE, bytes (0 if the query fails).
  unsigned long long global_memory() const;
  unsigned long long max_allocation() const;
  // choose_work_group_size for `kernel` on this device, and the global size of n items in such groups.
  size_t local_size(cl_kernel kernel) const;
  static size_t global_size(size_t n, size_t local) { return (n + local - 1) / local * local; }

  // The program built from kernels/<main_file> (its #include "..." lines expanded from the
  // embedded sources) with `options`. Built once per device, source hash and options; binaries are
  // cached on disk under $VRC_CACHE_DIR (default ~/.cache/vrc). Throws with the build log on failure.
  cl_program program(const std::string& main_file, const std::string& options = "");
  // The full preprocessed source text of kernels/<main_file> (includes expanded, each once).
  static std::string expand_source(const std::string& main_file);
  // What program() does once the source is expanded: in-memory map, disk cache, source build.
  // `label` names the source in build errors (program() passes "kernels/<main_file>").
  // The program belongs to the Device (released with it).
  cl_program program_from_source(const std::string& source, const std::string& options,
                                 const std::string& label);
  // One uncached build of `source` with `options` plus cl_std(); the caller owns the result.
  // Throws VRC_ERROR_DEVICE "building <label> for <device> failed: <first error>\n<build log>".
  cl_program build_source(const std::string& source, const std::string& options,
                          const std::string& label = "<source>");
  // The -cl-std option every build gets: "-cl-std=CL3.0" where the device compiles OpenCL C 3.0
  // (CL_DEVICE_OPENCL_C_ALL_VERSIONS), else "-cl-std=CL1.2". The kernels are OpenCL C 1.2; they use
  // 3.0's optional features only behind their __opencl_c_* macros. With $VRC_KERNEL_WERROR=1 (the
  // tests) it also carries -Werror.
  const std::string& cl_std() const { return cl_std_; }
  // Programs this Device loaded from the disk cache / compiled from source so far.
  int cache_loads() const { return cache_loads_; }
  int source_builds() const { return source_builds_; }
  // The binary cache folder now in effect ($VRC_CACHE_DIR, $XDG_CACHE_HOME/vrc, $HOME/.cache/vrc),
  // or "" when none can be determined.
  static std::string cache_dir();

 private:
  // The commands of the device layer wait through it: kernel launches (Kernel), buffer transfers
  // (Buffer, copy_buffer); nothing outside lib/device counts a command's buffers.
  friend class Kernel;
  friend class Buffer;
  friend void copy_buffer(Device& device, cl_mem from, cl_mem to, size_t bytes);
  // Waits for a command vrc enqueued, then until the runtime has let go of it, and releases the
  // event. PoCL wakes the waiting thread first and only then, on its worker thread, drops the
  // command's references to its buffers and its own reference to the event, which holds the queue:
  // without this wait, vrc's last command could still hold a caller's queue (interop) after the vrc
  // call returned. `settled_refs`: the event's reference count once the runtime is done with it
  // (1, ours, plus one for each buffer the command touched, as PoCL keeps a buffer's last event).
  void wait(cl_event event, const char* what, cl_uint settled_refs);

  Device() = default;
  // Reads the limits and the OpenCL C version of device_ (after name_ and the rest are set).
  void query_capabilities();
  std::string full_options(const std::string& options) const;
  cl_context context_ = nullptr;
  cl_device_id device_ = nullptr;
  cl_command_queue queue_ = nullptr;
  std::string name_, platform_, type_, spec_, driver_version_, cl_std_ = "-cl-std=CL1.2";
  size_t max_work_item_size_ = 0;
  unsigned long long max_allocation_ = 0;
  std::mutex mutex_;
  std::map<std::string, cl_program> programs_;
  std::atomic<int> cache_loads_{0}, source_builds_{0};
};

// A device buffer (RAII). Empty uploads allocate one element so kernels always get a valid pointer.
class Buffer {
 public:
  Buffer() = default;
  Buffer(Device& device, size_t bytes, cl_mem_flags flags = CL_MEM_READ_WRITE);
  template <class T>
  static Buffer upload(Device& device, const std::vector<T>& data, cl_mem_flags flags = CL_MEM_READ_ONLY) {
    Buffer b(device, data.empty() ? sizeof(T) : data.size() * sizeof(T), flags);
    if (!data.empty()) b.write(device, data.data(), data.size() * sizeof(T));
    return b;
  }
  ~Buffer();
  Buffer(Buffer&& o) noexcept;
  Buffer& operator=(Buffer&& o) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  void write(Device& device, const void* data, size_t bytes, size_t offset = 0);
  void read(Device& device, void* data, size_t bytes, size_t offset = 0) const;
  void fill_zero(Device& device);
  cl_mem mem() const { return mem_; }
  const cl_mem* arg() const { return &mem_; }
  size_t bytes() const { return bytes_; }

 private:
  void release();
  cl_mem mem_ = nullptr;
  size_t bytes_ = 0;
};

// Copies `bytes` from the start of one device buffer to the start of another (blocking).
void copy_buffer(Device& device, cl_mem from, cl_mem to, size_t bytes);

}  // namespace vrc
