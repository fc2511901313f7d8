// Checks of a caller's OpenCL buffers before vrc enqueues anything on them (vrcQueryInScatteringCL):
// a live memory object of the device's context, large enough, with the access vrc needs, and no
// output overlapping another buffer. Each throws VRC_ERROR_INVALID_ARGUMENT naming the argument.
#pragma once
#include <cstddef>
#include "device/device.h"

namespace vrc::api {

enum class Access { Read, Write };

void check_cl_buffer(cl_mem buffer, const Device& device, size_t bytes, Access access, const char* arg);
// The byte ranges of two checked buffers (sub-buffers resolved to their parent) do not overlap.
void check_cl_disjoint(cl_mem a, const char* arg_a, cl_mem b, const char* arg_b);

}  // namespace vrc::api
