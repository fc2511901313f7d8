#include "cache/octree.h"

#include <algorithm>
#include <array>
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

void RecordOctree::fit_gradients(float reach) {
  std::vector<std::array<vec3, 3>> fitted(records_.size());
  std::vector<uint8_t> ok(records_.size(), 0);
  for (size_t i = 0; i < records_.size(); ++i) {
    const CacheRecord& ri = records_[i];
    const float R = reach * ri.radius;
    // Normal equations of sum_j w_j (L_j - a - g.d_j)^2 in the unknowns (a, g): A (4x4) shared by the
    // three channels, b per channel.
    double A[4][4] = {{0}}, b[3][4] = {{0}};
    int n = 0;
    visit(ri.position, reach, [&](const CacheRecord& rj) {
      if (rj.medium != ri.medium) return;
      const vec3 d = rj.position - ri.position;
      const float w = blend_weight(length(d), R);
      if (w <= 0.0f) return;
      const double phi[4] = {1.0, d.x, d.y, d.z};
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) A[r][c] += w * phi[r] * phi[c];
        for (int k = 0; k < 3; ++k) b[k][r] += w * phi[r] * rj.value[k];
      }
      ++n;
    });
    if (n < 6) continue;
    // Gaussian elimination with partial pivoting on [A | b0 b1 b2].
    double M[4][7];
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) M[r][c] = A[r][c];
      for (int k = 0; k < 3; ++k) M[r][4 + k] = b[k][r];
    }
    bool singular = false;
    for (int c = 0; c < 4 && !singular; ++c) {
      int p = c;
      for (int r = c + 1; r < 4; ++r)
        if (std::fabs(M[r][c]) > std::fabs(M[p][c])) p = r;
      // Relative to the scale of the column: a layout with no spread along some axis.
      const double scale = c == 0 ? A[0][0] : A[0][0] * double(R) * R;
      if (std::fabs(M[p][c]) < 1e-6 * scale) singular = true;
      if (singular) break;
      for (int k = 0; k < 7; ++k) std::swap(M[c][k], M[p][k]);
      for (int r = 0; r < 4; ++r) {
        if (r == c) continue;
        const double f = M[r][c] / M[c][c];
        for (int k = c; k < 7; ++k) M[r][k] -= f * M[c][k];
      }
    }
    if (singular) continue;
    for (int k = 0; k < 3; ++k)
      fitted[i][k] = vec3(float(M[1][4 + k] / M[1][1]), float(M[2][4 + k] / M[2][2]), float(M[3][4 + k] / M[3][3]));
    ok[i] = 1;
  }
  for (size_t i = 0; i < records_.size(); ++i) {
    if (!ok[i]) continue;
    records_[i].gradient = fitted[i];
    records_[i].constant = false;
    records_[i].linear = true;
  }
}

float RecordOctree::nearby_radius(const vec3& x, int medium, float fallback) const {
  float best = fallback;
  visit(x, 4.0f, [&](const CacheRecord& r) {
    if (r.medium == medium && length(x - r.position) < 4.0f * r.radius) best = std::min(best, r.radius);
  });
  return best;
}

}  // namespace vrc
