#include "scene/light_tree.h"

#include <algorithm>
#include <array>
#include <cmath>
#include "math/fp64.h"

namespace vrc {
namespace {

using dvec = Vec3<double>;
constexpr double kPi = 3.14159265358979323846;

// The bounds of a set of lights: box, power, and the cone of emission directions (axis, theta_o)
// with the spread theta_e beyond it.
struct LightBounds {
  dvec lo{1e300}, hi{-1e300};
  double phi = 0;
  dvec axis{0, 0, 1};
  double theta_o = 0, theta_e = 0;
  bool empty = true;
};

double angle_between(const dvec& a, const dvec& b) { return std::acos(std::clamp(dot(a, b), -1.0, 1.0)); }

// The smallest cone (axis, angle) holding the cones a and b, both with unit axes.
void merge_cones(const dvec& a, double ta, const dvec& b, double tb, dvec& axis, double& theta) {
  const double td = angle_between(a, b);
  if (std::min(td + tb, kPi) <= ta) { axis = a; theta = ta; return; }
  if (std::min(td + ta, kPi) <= tb) { axis = b; theta = tb; return; }
  theta = 0.5 * (ta + td + tb);
  const dvec perp = b - a * std::cos(td);
  if (theta >= kPi || length(perp) < 1e-12) { axis = a; theta = kPi; return; }
  // a turned toward b by theta - ta in the plane of the two.
  const double turn = theta - ta;
  axis = normalize(a * std::cos(turn) + normalize(perp) * std::sin(turn));
}

LightBounds merge(const LightBounds& a, const LightBounds& b) {
  if (a.empty) return b;
  if (b.empty) return a;
  LightBounds m;
  m.empty = false;
  m.lo = min(a.lo, b.lo);
  m.hi = max(a.hi, b.hi);
  m.phi = a.phi + b.phi;
  merge_cones(a.axis, a.theta_o, b.axis, b.theta_o, m.axis, m.theta_o);
  m.theta_e = std::max(a.theta_e, b.theta_e);
  return m;
}

// The solid-angle measure of a cone of emission (Conty Estevez & Kulla 2018, eq. 1): the cone
// theta_o plus the band theta_e around it, weighted by the cosine within the band.
double cone_measure(double theta_o, double theta_e) {
  const double theta_w = std::min(theta_o + theta_e, kPi);
  return 2 * kPi * (1 - std::cos(theta_o)) +
         0.5 * kPi * (2 * theta_w * std::sin(theta_o) - std::cos(theta_o - 2 * theta_w) - 2 * theta_o * std::sin(theta_o) +
                      std::cos(theta_o));
}

// A size for the split cost that stays > 0 for the flat and linear boxes of point lights in a row.
double box_measure(const LightBounds& b) {
  const dvec e = b.hi - b.lo;
  return 2 * (e.x * e.y + e.y * e.z + e.z * e.x) + dot(e, e);
}

// The cost of a node in the split heuristic: power x cone measure x size.
double cost(const LightBounds& b) { return b.empty ? 0 : b.phi * cone_measure(b.theta_o, b.theta_e) * box_measure(b); }

dvec from_cl(const cl_float4& v) { return {v.s[0], v.s[1], v.s[2]}; }

LightBounds bounds_of(const vrc_light& l, const std::vector<vrc_triangle>& triangles, float power) {
  LightBounds b;
  b.empty = false;
  b.phi = std::max(double(power), 0.0);
  if (l.type == VRC_LIGHT_AREA) {
    const vrc_triangle& t = triangles[size_t(l.triangle)];
    const dvec v0 = from_cl(t.v0), v1 = v0 + from_cl(t.e1), v2 = v0 + from_cl(t.e2);
    b.lo = min(v0, min(v1, v2));
    b.hi = max(v0, max(v1, v2));
    b.axis = normalize(cross(from_cl(t.e1), from_cl(t.e2)));  // one-sided: emits about its normal
    b.theta_o = 0;
    b.theta_e = 0.5 * kPi;
    return b;
  }
  b.lo = b.hi = from_cl(l.position);
  b.axis = from_cl(l.direction);
  switch (l.type) {
    case VRC_LIGHT_COSINE: b.theta_o = 0; b.theta_e = 0.5 * kPi; break;
    case VRC_LIGHT_SPOT: b.theta_o = l.beam; b.theta_e = std::max(0.0, double(l.cutoff) - double(l.beam)); break;
    default: b.axis = {0, 0, 1}; b.theta_o = kPi; b.theta_e = 0.5 * kPi; break;  // point: every direction
  }
  return b;
}

struct Builder {
  const std::vector<LightBounds>& bounds;
  std::vector<int>& order;  // light indices, partitioned in place
  std::vector<vrc_light_node>& nodes;
  std::vector<vrc_light>& lights;

  static cl_float4 f4(const dvec& v, double w) { return {{float(v.x), float(v.y), float(v.z), float(w)}}; }

  static dvec centroid(const LightBounds& b) { return (b.lo + b.hi) * 0.5; }

  // Emits the node of order[begin, end) (and its subtree) under `parent`; returns its index.
  int build(size_t begin, size_t end, int parent) {
    LightBounds all;
    dvec clo(1e300), chi(-1e300);
    for (size_t i = begin; i < end; ++i) {
      const LightBounds& b = bounds[size_t(order[i])];
      all = merge(all, b);
      clo = min(clo, centroid(b));
      chi = max(chi, centroid(b));
    }
    const int index = int(nodes.size());
    vrc_light_node node{};
    node.lo = f4(all.lo, all.phi);
    node.hi = f4(all.hi, std::cos(all.theta_o));
    node.axis = f4(all.axis, std::cos(all.theta_e));
    node.parent = parent;
    node.second = -1;
    node.light = -1;
    nodes.push_back(node);
    if (end - begin == 1) {
      nodes[size_t(index)].light = order[begin];
      lights[size_t(order[begin])].leaf = index;
      return index;
    }
    const size_t mid = split(begin, end, all, clo, chi);
    build(begin, mid, index);
    const int second = build(mid, end, index);
    nodes[size_t(index)].second = second;
    return index;
  }

  // The split of order[begin, end) of least cost over 12 buckets of the centroids along each axis,
  // weighted by how thin the node is along it; the middle by index when the centroids coincide.
  size_t split(size_t begin, size_t end, const LightBounds& all, const dvec& clo, const dvec& chi) {
    constexpr int kBuckets = 12;
    const dvec extent = all.hi - all.lo;
    const double longest = max_component(extent);
    double best = std::numeric_limits<double>::infinity();
    int best_axis = -1, best_bucket = 0;
    auto bucket_of = [&](int axis, const LightBounds& b) {
      const double w = chi[axis] - clo[axis];
      return std::min(kBuckets - 1, int(kBuckets * (centroid(b)[axis] - clo[axis]) / w));
    };
    for (int axis = 0; axis < 3; ++axis) {
      if (!(chi[axis] > clo[axis])) continue;
      std::array<LightBounds, kBuckets> bucket;
      for (size_t i = begin; i < end; ++i) {
        const LightBounds& b = bounds[size_t(order[i])];
        LightBounds& k = bucket[size_t(bucket_of(axis, b))];
        k = merge(k, b);
      }
      const double thinness = extent[axis] > 0 ? longest / extent[axis] : 1.0;
      for (int s = 0; s + 1 < kBuckets; ++s) {
        LightBounds left, right;
        for (int k = 0; k <= s; ++k) left = merge(left, bucket[size_t(k)]);
        for (int k = s + 1; k < kBuckets; ++k) right = merge(right, bucket[size_t(k)]);
        if (left.empty || right.empty) continue;
        const double c = thinness * (cost(left) + cost(right));
        if (c < best) { best = c; best_axis = axis; best_bucket = s; }
      }
    }
    size_t mid = begin + (end - begin) / 2;
    if (best_axis >= 0) {
      auto first_right = std::partition(order.begin() + long(begin), order.begin() + long(end), [&](int l) {
        return bucket_of(best_axis, bounds[size_t(l)]) <= best_bucket;
      });
      mid = size_t(first_right - order.begin());
    }
    if (mid == begin || mid == end) mid = begin + (end - begin) / 2;
    return mid;
  }
};

// The finite lights are one flat emitter the user placed as one light: the two triangles of an
// emissive rectangle, of one material, in one plane (a lone light is a leaf: no walk). Its halves'
// importances differ only by where the query sits over the rectangle, so the tree's choice is nearly
// the power choice, at two importances per choice and per MIS weight: 25-36 % of pt's time on the
// Cornell boxes (docs/light-hierarchy.md). Such a tree chooses by power.
bool is_one_flat_emitter(const std::vector<vrc_light>& lights, const std::vector<vrc_triangle>& triangles,
                         const std::vector<int>& finite) {
  if (finite.size() != 2) return false;
  const vrc_light &a = lights[size_t(finite[0])], &b = lights[size_t(finite[1])];
  if (a.type != VRC_LIGHT_AREA || b.type != VRC_LIGHT_AREA) return false;
  const vrc_triangle &ta = triangles[size_t(a.triangle)], &tb = triangles[size_t(b.triangle)];
  if (ta.material != tb.material) return false;
  auto v = [](const cl_float4& x) { return Vec3<double>(x.s[0], x.s[1], x.s[2]); };
  const Vec3<double> na = normalize(cross(v(ta.e1), v(ta.e2))), nb = normalize(cross(v(tb.e1), v(tb.e2)));
  const double size = std::sqrt(length(cross(v(ta.e1), v(ta.e2))));
  return dot(na, nb) > 1 - 1e-6 && std::fabs(dot(na, v(tb.v0) - v(ta.v0))) <= 1e-5 * size;
}

}  // namespace

int build_light_tree(std::vector<vrc_light>& lights, const std::vector<vrc_triangle>& triangles,
                     const std::vector<float>& power, std::vector<vrc_light_node>& nodes) {
  nodes.clear();
  std::vector<LightBounds> bounds(lights.size());
  std::vector<int> finite;
  for (size_t i = 0; i < lights.size(); ++i) {
    if (lights[i].type == VRC_LIGHT_DIRECTIONAL || lights[i].type == VRC_LIGHT_CONSTANT) {  // infinite
      vrc_light_node leaf{};
      leaf.second = -1;
      leaf.parent = -1;
      leaf.light = int(i);
      lights[i].leaf = int(nodes.size());
      nodes.push_back(leaf);
      continue;
    }
    bounds[i] = bounds_of(lights[i], triangles, power[i]);
    finite.push_back(int(i));
  }
  const int infinite = int(nodes.size());
  if (!finite.empty()) {
    Builder b{bounds, finite, nodes, lights};
    b.build(0, finite.size(), -1);
    if (is_one_flat_emitter(lights, triangles, finite)) nodes[size_t(infinite)].parent = VRC_LIGHT_TREE_BY_POWER;
  }
  if (nodes.empty()) nodes.push_back(vrc_light_node{});  // OpenCL has no empty buffers
  return infinite;
}

double light_tree_pmf(const std::vector<vrc_light_node>& nodes, int infinite_count, const std::vector<vrc_light>& lights,
                      const LightQuery& q, int light) {
  int node = lights[size_t(light)].leaf;
  // Infinite lights by their power pmf, the tree the rest (device/light_choice.h); a tree of one
  // flat emitter by power too.
  const bool by_power = int(lights.size()) > infinite_count && nodes[size_t(infinite_count)].parent == VRC_LIGHT_TREE_BY_POWER;
  if (node < infinite_count || by_power)
    return lights[size_t(light)].pmf;
  double tree_share = 1;
  for (int k = 0; k < infinite_count; ++k) tree_share -= lights[size_t(nodes[size_t(k)].light)].pmf;
  auto importance = [&](int k) {
    const vrc_light_node& n = nodes[size_t(k)];
    using fp64::from_cl;
    return fp64::vrc_light_bounds_importance(from_cl(n.lo), from_cl(n.hi), n.lo.s[3], from_cl(n.axis), n.hi.s[3],
                                             n.axis.s[3], {q.p.x, q.p.y, q.p.z}, {q.d.x, q.d.y, q.d.z}, q.tmax,
                                             {q.n.x, q.n.y, q.n.z});
  };
  double p = std::max(tree_share, 0.0);
  for (int parent = nodes[size_t(node)].parent; parent >= 0; node = parent, parent = nodes[size_t(node)].parent) {
    const int a = parent + 1, b = nodes[size_t(parent)].second;
    const double ia = importance(a), ib = importance(b);
    if (!(ia + ib > 0)) return 0;
    p *= (node == a ? ia : ib) / (ia + ib);
  }
  return p;
}

}  // namespace vrc
