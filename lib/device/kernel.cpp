#include "device/kernel.h"

#include <algorithm>

namespace vrc {

Kernel::Kernel(Device& device, const std::string& file, const char* name, const std::string& options)
    : device_(device), name_(name) {
  cl_int err = CL_SUCCESS;
  kernel_ = clCreateKernel(device.program(file, options), name, &err);
  check_cl(err, name);
}

Kernel::~Kernel() { clReleaseKernel(kernel_); }

Kernel::Args& Kernel::Args::buffer(cl_mem m) { return set(sizeof(cl_mem), &m, true); }

Kernel::Args& Kernel::Args::set(size_t size, const void* value, bool buffer) {
  const cl_int err = clSetKernelArg(kernel_.kernel_, index_, size, value);
  if (err != CL_SUCCESS) check_cl(err, ("clSetKernelArg(" + kernel_.name_ + ")").c_str());
  if (kernel_.is_buffer_.size() <= index_) kernel_.is_buffer_.resize(index_ + 1, false);
  kernel_.is_buffer_[index_++] = buffer;
  return *this;
}

void Kernel::run(size_t n) {
  const size_t local = device_.local_size(kernel_), global = Device::global_size(n, local);
  cl_event done = nullptr;
  const std::string what = "clEnqueueNDRangeKernel(" + name_ + ")";
  check_cl(clEnqueueNDRangeKernel(device_.queue(), kernel_, 1, nullptr, &global, &local, 0, nullptr, &done),
           what.c_str());
  // Settled: our reference plus one per buffer the command touched (PoCL keeps a buffer's last event).
  const auto buffers = std::count(is_buffer_.begin(), is_buffer_.end(), true);
  device_.wait(done, what.c_str(), cl_uint(1 + buffers));
}

}  // namespace vrc
