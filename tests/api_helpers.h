// Test helpers for the C API as a user sees it (only vrc.h and the OpenCL API): the thread's
// pending error checked against a code and a part of its message, and OpenCL objects of a caller.
#pragma once
#include <gtest/gtest.h>

#include <CL/cl.h>

#include <string>

#include "vrc.h"

namespace {

// Clears whatever error an earlier test left on this thread.
inline void clear_error() { vrcGetError(nullptr, nullptr); }

// Expects the thread's pending error to be `want` with a message that contains `part`, and
// querying it to clear it.
inline ::testing::AssertionResult pending_error(VRCError want, const std::string& part) {
  const char* message = nullptr;
  VRCError pending = vrcGetError(nullptr, &message);
  std::string m = message ? message : "(null)";
  if (pending != want)
    return ::testing::AssertionFailure() << "vrcGetError gave " << pending << ", expected " << want << ": " << m;
  if (m.empty() || m.find(part) == std::string::npos)
    return ::testing::AssertionFailure() << "message \"" << m << "\" lacks \"" << part << "\"";
  const char* after = nullptr;
  if (vrcGetError(nullptr, &after) != VRC_ERROR_NONE || !after || *after)
    return ::testing::AssertionFailure() << "the error was not cleared by vrcGetError";
  return ::testing::AssertionSuccess();
}

// Expects a call to have returned `want`, with the matching pending error (see pending_error).
inline ::testing::AssertionResult is_error(VRCError got, VRCError want, const std::string& part) {
  ::testing::AssertionResult pending = pending_error(want, part);
  if (got != want) return ::testing::AssertionFailure() << "returned " << got << ", expected " << want;
  return pending;
}

// The pending error's message (clearing it), for failure output.
inline std::string last_message() {
  const char* message = nullptr;
  VRCError code = vrcGetError(nullptr, &message);
  return "pending error " + std::to_string(code) + ": " + (message ? message : "");
}

inline ::testing::AssertionResult no_error() {
  const char* message = nullptr;
  VRCError pending = vrcGetError(nullptr, &message);
  if (pending == VRC_ERROR_NONE) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "unexpected error " << pending << ": " << message;
}

// A context, device and in-order queue of the first platform's first device, as a caller makes them.
struct ClObjects {
  cl_platform_id platform = nullptr;
  cl_device_id device = nullptr;
  cl_context context = nullptr;
  cl_command_queue queue = nullptr;
  ClObjects() {
    cl_uint n = 0;
    if (clGetPlatformIDs(1, &platform, &n) != CL_SUCCESS || n == 0) return;
    if (clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 1, &device, nullptr) != CL_SUCCESS) return;
    cl_int err = CL_SUCCESS;
    context = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &err);
    if (err != CL_SUCCESS) return;
    queue = clCreateCommandQueue(context, device, 0, &err);
  }
  ~ClObjects() {
    if (queue) clReleaseCommandQueue(queue);
    if (context) clReleaseContext(context);
  }
};

}  // namespace
