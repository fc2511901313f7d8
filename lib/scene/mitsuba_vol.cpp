// Reading Mitsuba's .vol grids (the format of Mitsuba 0.6 and 3: mitsuba_vol.h).
#include "scene/mitsuba_vol.h"
#include <cmath>
#include <cstdint>
#include <cstring>
#include "core/error.h"
#include "scene/checks.h"

namespace vrc {

VolGrid load_mitsuba_vol(const std::string& path) {
  const std::string where = "grid volume " + scene_detail::squote(path);
  const std::string data = scene_detail::read_text_file(path, "grid volume", scene_detail::kMaxObjFileBytes);
  constexpr size_t kHeader = 48;
  if (data.size() < kHeader || data.compare(0, 3, "VOL") != 0)
    fail(VRC_ERROR_PARSE, where + ": not a Mitsuba .vol file (no 'VOL' header)");
  if (uint8_t(data[3]) != 3)
    fail(VRC_ERROR_PARSE, where + ": .vol version " + std::to_string(int(uint8_t(data[3]))) + " (only 3 is read)");
  int32_t h[5];
  std::memcpy(h, data.data() + 4, sizeof h);
  if (h[0] != 1)
    fail(VRC_ERROR_PARSE, where + ": encoding " + std::to_string(h[0]) + " (only 1, float32, is read)");
  VolGrid g;
  g.nx = h[1], g.ny = h[2], g.nz = h[3], g.channels = h[4];
  if (g.nx < 1 || g.ny < 1 || g.nz < 1 || g.channels < 1 || g.channels > 4)
    fail(VRC_ERROR_PARSE, where + ": resolution " + std::to_string(g.nx) + " x " + std::to_string(g.ny) + " x " +
                              std::to_string(g.nz) + " with " + std::to_string(g.channels) + " channels");
  float box[6];
  std::memcpy(box, data.data() + 24, sizeof box);
  g.box_lo = {box[0], box[1], box[2]};
  g.box_hi = {box[3], box[4], box[5]};
  const double count = double(g.nx) * g.ny * g.nz * g.channels;
  if (double(data.size() - kHeader) != count * 4.0)
    fail(VRC_ERROR_PARSE, where + ": holds " + std::to_string(data.size() - kHeader) + " bytes of values, " +
                              std::to_string(size_t(count) * 4) + " expected for its resolution");
  g.values.resize(size_t(count));
  std::memcpy(g.values.data(), data.data() + kHeader, g.values.size() * sizeof(float));
  for (size_t i = 0; i < g.values.size(); ++i)
    if (!(std::isfinite(g.values[i]) && g.values[i] >= 0.0f))
      fail(VRC_ERROR_INVALID_ARGUMENT, where + ": value " + std::to_string(i) + " is " +
                                           scene_detail::fmt(g.values[i]) + " (densities are finite and >= 0)");
  return g;
}

}  // namespace vrc
