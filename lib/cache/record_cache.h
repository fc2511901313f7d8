// The records of one cached component and the queries on them (blend, coverage, neighbours), over
// two ball grids (cache/ball_grid.h): one finds the records covering a point, one the records
// within a few radii of it. Lookups only read; inserts happen between lookup phases (the wave
// scheduler), so many threads may look up at once without locks.
#pragma once
#include <cstdint>
#include <vector>
#include "cache/ball_grid.h"
#include "cache/record.h"

namespace vrc {

class RecordCache {
 public:
  RecordCache(const vec3& lo, const vec3& hi);
  void insert(const CacheRecord& record);
  // The blend of every record of `medium` covering x (|x - x_i| < R_i, and, for records flagged
  // near_surface, not hidden from x by a surface when `occlusion` is given); returns how many
  // records it blended, 0 (value untouched) when none covers.
  // On a surface, `normal` (unit, facing the query's side) selects the surface records that serve
  // it (serves_surface); null for points in media. Spherical-harmonic records are read toward the
  // direction whose convolved basis (its first sh_count coefficients) is sh_basis
  // (cache/sh_convolution.h); without one they give their direction average.
  int lookup(const vec3& x, int medium, vec3& value, const SegmentOcclusion* occlusion = nullptr,
             const vec3* normal = nullptr, const float* sh_basis = nullptr, int sh_count = 0) const;
  // Whether some record of `medium` covers x (as lookup would count it), stopping at the first.
  bool covers(const vec3& x, int medium, const SegmentOcclusion* occlusion = nullptr,
              const vec3* normal = nullptr) const;
  // The smallest radius among records near x (whose centre is within a few radii), or `fallback`.
  float nearby_radius(const vec3& x, int medium, float fallback) const;
  // Gives every record the gradient of the weighted least-squares plane (value and gradient, per
  // channel: RGB, or every spherical-harmonic coefficient of every channel) through the records of its medium within reach * R of it, weighted by blend_weight,
  // and lets it extrapolate (constant = false). For records whose own gradient is too noisy to use
  // (docs/rc.md): the fit reads the neighbours' independent estimates, so a record's error hardly
  // moves its gradient. With too few neighbours to fit (fewer than 6 or a degenerate layout), the
  // record stays constant.
  void fit_gradients(float reach);
  const std::vector<CacheRecord>& records() const { return records_; }
  // A record's value (and spherical-harmonic coefficients) replaced by a better estimate at the
  // same place: its position and radius, which the lookup structure files, stay.
  void set_value(size_t i, const vec3& value, const std::vector<float>& sh);
  size_t size() const { return records_.size(); }

 private:
  // Neighbour queries reach this many radii (nearby_radius; fit_gradients up to it).
  static constexpr float kNeighbourReach = 4.0f;
  // Whether record r serves the query (x, medium, normal) — as lookup and covers both count it —
  // and if so its blending weight.
  bool serves(const CacheRecord& r, const vec3& x, int medium, const SegmentOcclusion* occlusion, const vec3* normal,
              float& weight) const;
  BallGrid covering_, neighbours_;
  std::vector<CacheRecord> records_;
};

}  // namespace vrc
