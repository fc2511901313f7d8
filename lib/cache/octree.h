// A loose octree of cache records: a record of radius R lives in the deepest node (containing its
// centre) whose half-size is >= R, so it lies inside that node's bounds grown by the half-size.
// Lookups only read; inserts happen between lookup phases (the wave scheduler), so many threads may
// look up at once without locks.
#pragma once
#include <cstdint>
#include <vector>
#include "cache/record.h"

namespace vrc {

class RecordOctree {
 public:
  RecordOctree(const vec3& lo, const vec3& hi);
  void insert(const CacheRecord& record);
  // The blend of every record of `medium` covering x (|x - x_i| < R_i, and, for records flagged
  // near_surface, not hidden from x by a surface when `occlusion` is given); returns how many
  // records it blended, 0 (value untouched) when none covers.
  int lookup(const vec3& x, int medium, vec3& value, const SegmentOcclusion* occlusion = nullptr) const;
  // The smallest radius among records near x (whose centre is within a few radii), or `fallback`.
  float nearby_radius(const vec3& x, int medium, float fallback) const;
  // Gives every record the gradient of the weighted least-squares plane (value and gradient, per
  // channel) through the records of its medium within reach * R of it, weighted by blend_weight,
  // and lets it extrapolate (constant = false). For records whose own gradient is too noisy to use
  // (docs/rc.md): the fit reads the neighbours' independent estimates, so a record's error hardly
  // moves its gradient. With too few neighbours to fit (fewer than 6 or a degenerate layout), the
  // record stays constant.
  void fit_gradients(float reach);
  const std::vector<CacheRecord>& records() const { return records_; }
  size_t size() const { return records_.size(); }

 private:
  struct Node {
    vec3 center;
    float half;
    float max_radius = 0.0f;  // of the records in `items` (<= half below the root)
    int32_t child[8];
    std::vector<uint32_t> items;
  };
  template <class F>
  void visit(const vec3& x, float radius_scale, F&& f) const;
  std::vector<Node> nodes_;
  std::vector<CacheRecord> records_;
};

}  // namespace vrc
