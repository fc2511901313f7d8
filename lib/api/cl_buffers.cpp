#include "api/cl_buffers.h"

#include <string>
#include "core/error.h"

namespace vrc::api {
namespace {

template <class T>
T mem_info(cl_mem buffer, cl_mem_info what, const char* arg) {
  T value{};
  const cl_int err = clGetMemObjectInfo(buffer, what, sizeof value, &value, nullptr);
  require(err == CL_SUCCESS, std::string(arg) + " is not a valid cl_mem (clGetMemObjectInfo: " + cl_error_name(err) + ")");
  return value;
}

// The allocation a buffer lives in and where in it: a sub-buffer's parent and offset.
struct Extent {
  cl_mem base;
  size_t begin, end;
};

Extent extent(cl_mem buffer, const char* arg) {
  const size_t size = mem_info<size_t>(buffer, CL_MEM_SIZE, arg);
  const cl_mem parent = mem_info<cl_mem>(buffer, CL_MEM_ASSOCIATED_MEMOBJECT, arg);
  if (!parent) return {buffer, 0, size};
  const size_t offset = mem_info<size_t>(buffer, CL_MEM_OFFSET, arg);
  return {parent, offset, offset + size};
}

}  // namespace

void check_cl_buffer(cl_mem buffer, const Device& device, size_t bytes, Access access, const char* arg) {
  require(buffer != nullptr, std::string(arg) + " is NULL");
  require(mem_info<cl_mem_object_type>(buffer, CL_MEM_TYPE, arg) == CL_MEM_OBJECT_BUFFER,
          std::string(arg) + " is an image or pipe, not a buffer");
  require(mem_info<cl_context>(buffer, CL_MEM_CONTEXT, arg) == device.context(),
          std::string(arg) + " belongs to another OpenCL context than the scene's device");
  const size_t size = mem_info<size_t>(buffer, CL_MEM_SIZE, arg);
  require(size >= bytes, std::string(arg) + " holds " + std::to_string(size) + " bytes, the query needs " +
                             std::to_string(bytes));
  const cl_mem_flags flags = mem_info<cl_mem_flags>(buffer, CL_MEM_FLAGS, arg);
  if (access == Access::Write)
    require(!(flags & CL_MEM_READ_ONLY), std::string(arg) + " is CL_MEM_READ_ONLY, but the query writes it");
  else
    require(!(flags & CL_MEM_WRITE_ONLY), std::string(arg) + " is CL_MEM_WRITE_ONLY, but the query reads it");
}

void check_cl_disjoint(cl_mem a, const char* arg_a, cl_mem b, const char* arg_b) {
  const Extent x = extent(a, arg_a), y = extent(b, arg_b);
  require(x.base != y.base || x.end <= y.begin || y.end <= x.begin,
          std::string(arg_a) + " and " + std::string(arg_b) + " overlap (an output must not share memory with another buffer)");
}

}  // namespace vrc::api
