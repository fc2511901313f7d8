// The error type of every layer (lib/core: includes nothing of vrc but the C header): everything below
// lib/api throws vrc::Error; lib/api turns it into a code + message.
#pragma once
#include <stdexcept>
#include <string>
#include "vrc.h"

namespace vrc {

struct Error : std::runtime_error {
  VRCError code;
  Error(VRCError c, const std::string& message) : std::runtime_error(message), code(c) {}
};

[[noreturn]] inline void fail(VRCError code, const std::string& message) { throw Error(code, message); }
inline void require(bool ok, const std::string& message, VRCError code = VRC_ERROR_INVALID_ARGUMENT) {
  if (!ok) fail(code, message);
}

}  // namespace vrc
