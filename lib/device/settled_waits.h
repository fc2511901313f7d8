// Whether Device::wait has given up waiting for the runtime to let go of vrc's commands: set for
// the whole process the first time a command's references outlived the wait's second (a runtime
// that keeps them, or a launch that told the wait fewer buffers than it touched); after that vrc
// no longer waits, and a caller's queue may still be held when a vrc call returns (interop).
#pragma once

namespace vrc {

bool device_waits_gave_up();

}  // namespace vrc
