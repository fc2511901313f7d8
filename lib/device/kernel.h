// A kernel of one of vrc's programs and its launch. Its arguments are set through Args, which tells
// buffers from values, so a launch knows how many buffers it touched: Device::wait needs that count
// to wait until the runtime has let go of the command (PoCL's late release, device.h). No launcher
// counts buffers or names the workaround; they fill their kernel's typed argument struct
// (render/kernel_args.h) and run it. (A count typed by hand went stale when the grids joined the
// scene's buffers: vrc_pt waited for 1 + 9 of its 10, spun out the wait's second and vrc stopped
// waiting for the rest of the process, tests/test_cache_split.cpp KernelLaunch.)
#pragma once
#include <string>
#include <type_traits>
#include <vector>
#include "device/device.h"

namespace vrc {

class Kernel {
 public:
  Kernel(Device& device, const std::string& file, const char* name, const std::string& options = "");
  ~Kernel();
  Kernel(const Kernel&) = delete;
  Kernel& operator=(const Kernel&) = delete;

  // The arguments from index `first` on, in the kernel's order; setting one again (a value that
  // changes between launches) replaces it.
  class Args {
   public:
    Args& buffer(cl_mem m);
    Args& buffer(const Buffer& b) { return buffer(b.mem()); }
    template <class T>
    Args& value(T v) {
      static_assert(std::is_same_v<T, cl_int> || std::is_same_v<T, cl_uint> || std::is_same_v<T, cl_float>,
                    "kernel values are int, uint or float (OpenCL C)");
      return set(sizeof(T), &v, false);
    }
    cl_uint next() const { return index_; }  // the index the next argument gets

   private:
    friend class Kernel;
    Args(Kernel& kernel, cl_uint first) : kernel_(kernel), index_(first) {}
    Args& set(size_t size, const void* value, bool buffer);
    Kernel& kernel_;
    cl_uint index_;
  };
  Args args(cl_uint first = 0) { return Args(*this, first); }

  // One work item per index in groups of Device::local_size (choose_work_group_size), blocking.
  void run(size_t n);

 private:
  Device& device_;
  std::string name_;  // in error messages: "clEnqueueNDRangeKernel(vrc_pt): ..."
  cl_kernel kernel_ = nullptr;
  std::vector<bool> is_buffer_;  // per argument set so far
};

}  // namespace vrc
