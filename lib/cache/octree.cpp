#include "cache/octree.h"

#include <algorithm>
#include <cmath>

namespace vrc {

namespace {
constexpr int kMaxDepth = 24;
}

RecordOctree::RecordOctree(const vec3& lo, const vec3& hi) {
  Node root;
  root.center = (lo + hi) * 0.5f;
  root.half = std::max(0.5f * max_component(hi - lo), 1e-3f) * 1.001f;
  std::fill(root.child, root.child + 8, -1);
  nodes_.push_back(root);
}

void RecordOctree::insert(const CacheRecord& record) {
  const uint32_t id = uint32_t(records_.size());
  records_.push_back(record);
  int node = 0;
  for (int depth = 0; depth < kMaxDepth; ++depth) {
    const Node& n = nodes_[node];
    float child_half = 0.5f * n.half;
    if (child_half < record.radius) break;
    const vec3& p = record.position;
    int octant = (p.x > n.center.x ? 1 : 0) | (p.y > n.center.y ? 2 : 0) | (p.z > n.center.z ? 4 : 0);
    // A centre outside the root stays at the root, whose loose bounds are checked like any other.
    if (std::fabs(p.x - n.center.x) > n.half || std::fabs(p.y - n.center.y) > n.half ||
        std::fabs(p.z - n.center.z) > n.half)
      break;
    if (n.child[octant] < 0) {
      Node c;
      c.half = child_half;
      c.center = n.center + vec3((octant & 1) ? child_half : -child_half, (octant & 2) ? child_half : -child_half,
                                 (octant & 4) ? child_half : -child_half);
      std::fill(c.child, c.child + 8, -1);
      nodes_.push_back(c);  // may reallocate: index, don't hold references across it
      nodes_[node].child[octant] = int32_t(nodes_.size() - 1);
    }
    node = nodes_[node].child[octant];
  }
  nodes_[node].items.push_back(id);
  nodes_[node].max_radius = std::max(nodes_[node].max_radius, record.radius);
}

template <class F>
void RecordOctree::visit(const vec3& x, float radius_scale, F&& f) const {
  int stack[8 * kMaxDepth + 8];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node& n = nodes_[stack[--sp]];
    // Loose bounds: the node grown by its half-size holds every ball stored in it or below it
    // (R <= half) as long as its centre is inside the node; the root may hold any ball, so it is
    // always visited. f wants the records within radius_scale R of x: a node's own reach no
    // farther than half + radius_scale max_radius.
    const vec3 a(std::fabs(x.x - n.center.x), std::fabs(x.y - n.center.y), std::fabs(x.z - n.center.z));
    float reach = 2.0f * n.half;
    if (&n != &nodes_[0] && (a.x > reach || a.y > reach || a.z > reach)) continue;
    const float own = n.half + radius_scale * n.max_radius;
    if (&n == &nodes_[0] || (a.x <= own && a.y <= own && a.z <= own))
      for (uint32_t id : n.items) f(records_[id]);
    for (int c = 0; c < 8; ++c)
      if (n.child[c] >= 0) stack[sp++] = n.child[c];
  }
}

int RecordOctree::lookup(const vec3& x, int medium, vec3& value, const SegmentOcclusion* occlusion) const {
  vec3 sum(0.0f);
  float weight = 0.0f;
  int count = 0;
  visit(x, 1.0f, [&](const CacheRecord& r) {
    const vec3 v = x - r.position;
    const float d2 = dot(v, v);
    if (r.medium != medium || d2 >= r.radius * r.radius) return;
    float w = blend_weight(std::sqrt(d2), r.radius);
    if (w <= 0.0f) return;
    if (r.near_surface && occlusion && occlusion->blocked(x, r.position)) return;
    sum += extrapolate(r, x) * w;
    weight += w;
    ++count;
  });
  if (weight <= 0.0f) return 0;
  value = sum / weight;
  return count;
}

float RecordOctree::nearby_radius(const vec3& x, int medium, float fallback) const {
  float best = fallback;
  visit(x, 4.0f, [&](const CacheRecord& r) {
    if (r.medium == medium && length(x - r.position) < 4.0f * r.radius) best = std::min(best, r.radius);
  });
  return best;
}

}  // namespace vrc
