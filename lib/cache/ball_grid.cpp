#include "cache/ball_grid.h"

#include <algorithm>
#include <cmath>

namespace vrc {

BallGrid::BallGrid(float reach, const vec3& lo, float extent)
    : reach_(reach), lo_(lo), c0_(std::max(extent, 1e-6f) * std::ldexp(1.0f, -24)) {
  cells_.reserve(4096);
}

BallGrid::Cell BallGrid::cell(const vec3& p, int level) const {
  const double size = double(c0_) * std::ldexp(1.0, level);
  return {int64_t(std::floor((double(p.x) - lo_.x) / size)), int64_t(std::floor((double(p.y) - lo_.y) / size)),
          int64_t(std::floor((double(p.z) - lo_.z) / size))};
}

uint64_t BallGrid::key(int level, const Cell& c) {
  // 6 bits of level and 19 of each coordinate; coordinates that wrap only make cells share a list.
  const uint64_t m = (uint64_t(1) << 19) - 1;
  return (uint64_t(level) << 57) | ((uint64_t(c.x) & m) << 38) | ((uint64_t(c.y) & m) << 19) | (uint64_t(c.z) & m);
}

void BallGrid::insert(uint32_t id, const vec3& center, float radius) {
  const float r = std::max(radius, 0.0f) * reach_;
  int level = 0;
  if (2.0f * r > c0_) level = std::min(kLevels - 1, int(std::ceil(std::log2(2.0f * r / c0_))));
  const Cell a = cell(center - vec3(r), level), b = cell(center + vec3(r), level);
  for (int64_t x = a.x; x <= b.x; ++x)
    for (int64_t y = a.y; y <= b.y; ++y)
      for (int64_t z = a.z; z <= b.z; ++z) cells_[key(level, {x, y, z})].push_back(id);
  used_ |= uint64_t(1) << level;
}

}  // namespace vrc
