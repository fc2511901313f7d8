// Mitsuba's binary grid-volume format (.vol): the dense grid of a `gridvolume` texture.
#pragma once
#include <string>
#include <vector>
#include "math/vec3.h"

namespace vrc {

struct VolGrid {
  int nx = 0, ny = 0, nz = 0, channels = 0;
  vec3 box_lo{0.0f}, box_hi{1.0f};  // the box the file stores (Mitsuba 3 places the grid by to_world instead)
  std::vector<float> values;        // values[((z * ny + y) * nx + x) * channels + c]
  float at(int x, int y, int z, int c) const {
    return values[((size_t(z) * size_t(ny) + size_t(y)) * size_t(nx) + size_t(x)) * size_t(channels) + size_t(c)];
  }
};

// "VOL", version 3, encoding 1 (float32; the other encodings are refused), x/y/z resolution and
// channel count (int32), the box (6 float32), then the values, x fastest. Throws vrc::Error naming
// the file: VRC_ERROR_IO when it cannot be read, VRC_ERROR_PARSE for a malformed or truncated file,
// VRC_ERROR_INVALID_ARGUMENT for NaN, infinite or negative values.
VolGrid load_mitsuba_vol(const std::string& path);

}  // namespace vrc
