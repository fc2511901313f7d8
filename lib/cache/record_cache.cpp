#include "cache/record_cache.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace vrc {

RecordCache::RecordCache(const vec3& lo, const vec3& hi)
    : covering_(1.0f, lo, max_component(hi - lo)), neighbours_(kNeighbourReach, lo, max_component(hi - lo)) {}

void RecordCache::set_value(size_t i, const vec3& value, const std::vector<float>& sh) {
  records_[i].value = value;
  if (!sh.empty()) records_[i].sh = sh;
}

void RecordCache::insert(const CacheRecord& record) {
  const uint32_t id = uint32_t(records_.size());
  records_.push_back(record);
  covering_.insert(id, record.position, record.radius);
  neighbours_.insert(id, record.position, record.radius);
}

bool RecordCache::serves(const CacheRecord& r, const vec3& x, int medium, const SegmentOcclusion* occlusion,
                         const vec3* normal, float& weight) const {
  const vec3 v = x - r.position;
  const float d2 = dot(v, v);
  if (r.medium != medium || d2 >= r.radius * r.radius || !serves_surface(r, x, normal)) return false;
  weight = blend_weight(std::sqrt(d2), r.radius);
  if (weight <= 0.0f) return false;
  return !(r.near_surface && occlusion && d2 > r.clearance * r.clearance && occlusion->blocked(x, r.position));
}

int RecordCache::lookup(const vec3& x, int medium, vec3& value, const SegmentOcclusion* occlusion,
                        const vec3* normal, const float* sh_basis, int sh_count) const {
  vec3 sum(0.0f);
  float weight = 0.0f;
  int count = 0;
  covering_.query(x, [&](uint32_t id) {
    const CacheRecord& r = records_[id];
    float w;
    if (!serves(r, x, medium, occlusion, normal, w)) return true;
    sum += (sh_basis && !r.sh.empty() ? extrapolate_sh(r, x, sh_basis, sh_count) : extrapolate(r, x)) * w;
    weight += w;
    ++count;
    return true;
  });
  if (weight <= 0.0f) return 0;
  value = sum / weight;
  return count;
}

void RecordCache::fit_gradients(float reach) {
  // The fitted channels of a record: its RGB value, or all its spherical-harmonic coefficients.
  auto channels = [](const CacheRecord& r) { return r.sh.empty() ? 3 : int(r.sh.size()); };
  auto channel = [](const CacheRecord& r, int k) { return r.sh.empty() ? r.value[k] : r.sh[k]; };
  std::vector<std::vector<vec3>> fitted(records_.size());
  for (size_t i = 0; i < records_.size(); ++i) {
    const CacheRecord& ri = records_[i];
    const float R = reach * ri.radius;
    const int nch = channels(ri);
    // Normal equations of sum_j w_j (L_j - a - g.d_j)^2 in the unknowns (a, g): A (4x4) shared by
    // every channel, b per channel.
    double A[4][4] = {{0}};
    std::vector<double> b(4 * size_t(nch), 0.0);
    int n = 0;
    // Every record within reach R_i of x_i with R_j >= R_i reach / kNeighbourReach is found; the
    // neighbours a record fits to have radii like its own (the wave spacing sees to that).
    neighbours_.query(ri.position, [&](uint32_t j) {
      const CacheRecord& rj = records_[j];
      if (rj.medium != ri.medium || channels(rj) != nch || !serves_surface(rj, ri.position, surface_normal(ri)))
        return true;
      const vec3 d = rj.position - ri.position;
      const float w = blend_weight(length(d), R);
      if (w <= 0.0f) return true;
      const double phi[4] = {1.0, d.x, d.y, d.z};
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) A[r][c] += w * phi[r] * phi[c];
        for (int k = 0; k < nch; ++k) b[4 * size_t(k) + r] += w * phi[r] * channel(rj, k);
      }
      ++n;
      return true;
    });
    if (n < 6) continue;
    // Records on a surface have no spread along its normal: a small ridge on the gradient's
    // diagonal keeps that component at 0 instead of making the system singular.
    if (surface_normal(ri))
      for (int r = 1; r < 4; ++r) A[r][r] += 1e-3 * A[0][0] * double(R) * R;
    // Gaussian elimination with partial pivoting on [A | b_0 ... b_nch-1].
    const int cols = 4 + nch;
    std::vector<double> M(4 * size_t(cols));
    auto at = [&](int r, int c) -> double& { return M[size_t(r) * cols + c]; };
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) at(r, c) = A[r][c];
      for (int k = 0; k < nch; ++k) at(r, 4 + k) = b[4 * size_t(k) + r];
    }
    bool singular = false;
    for (int c = 0; c < 4 && !singular; ++c) {
      int p = c;
      for (int r = c + 1; r < 4; ++r)
        if (std::fabs(at(r, c)) > std::fabs(at(p, c))) p = r;
      // Relative to the scale of the column: a layout with no spread along some axis.
      const double scale = c == 0 ? A[0][0] : A[0][0] * double(R) * R;
      if (std::fabs(at(p, c)) < 1e-6 * scale) singular = true;
      if (singular) break;
      for (int k = 0; k < cols; ++k) std::swap(at(c, k), at(p, k));
      for (int r = 0; r < 4; ++r) {
        if (r == c) continue;
        const double f = at(r, c) / at(c, c);
        for (int k = c; k < cols; ++k) at(r, k) -= f * at(c, k);
      }
    }
    if (singular) continue;
    fitted[i].resize(nch);
    for (int k = 0; k < nch; ++k)
      fitted[i][k] = vec3(float(at(1, 4 + k) / at(1, 1)), float(at(2, 4 + k) / at(2, 2)), float(at(3, 4 + k) / at(3, 3)));
  }
  for (size_t i = 0; i < records_.size(); ++i) {
    if (fitted[i].empty()) continue;
    CacheRecord& r = records_[i];
    if (r.sh.empty()) {
      for (int c = 0; c < 3; ++c) r.gradient[c] = fitted[i][c];
    } else {
      r.sh_gradient = fitted[i];
      for (int c = 0; c < 3; ++c) r.gradient[c] = fitted[i][c] * kShY00;
    }
    r.constant = false;
    r.linear = true;
  }
}

bool RecordCache::covers(const vec3& x, int medium, const SegmentOcclusion* occlusion, const vec3* normal) const {
  bool found = false;
  covering_.query(x, [&](uint32_t id) -> bool {
    float w;
    found = serves(records_[id], x, medium, occlusion, normal, w);
    return !found;
  });
  return found;
}

float RecordCache::nearby_radius(const vec3& x, int medium, float fallback) const {
  float best = fallback;
  neighbours_.query(x, [&](uint32_t id) {
    const CacheRecord& r = records_[id];
    if (r.medium == medium && length(x - r.position) < kNeighbourReach * r.radius) best = std::min(best, r.radius);
    return true;
  });
  return best;
}

}  // namespace vrc
