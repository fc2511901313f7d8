#include "scene/device_scene.h"

#include <embree3/rtcore.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include "core/error.h"
#include "geometry/device_bvh.h"
#include "geometry/host_ray.h"
#include "scene/environment.h"
#include "scene/host_medium.h"
#include "scene/light_tree.h"
#include "scene/light_volumes.h"
#include "geometry/point_in_mesh.h"

namespace vrc {
namespace {

cl_float4 f4(const vec3& v, float w = 0.0f) {
  cl_float4 r;
  r.s[0] = v.x;
  r.s[1] = v.y;
  r.s[2] = v.z;
  r.s[3] = w;
  return r;
}

float luminance(const vec3& c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }

constexpr float kDegrees = 3.14159265358979323846f / 180.0f;

}  // namespace

DeviceScene::DeviceScene(std::shared_ptr<Device> device, const Scene& scene) : device_(std::move(device)), scene_(scene) {
  scene_.validate();
  rtc_device_ = rtcNewDevice("threads=0");
  if (!rtc_device_) fail(VRC_ERROR_UNKNOWN, "Embree device creation failed");
  try {
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    auto stage = [&, last = start](double& seconds) mutable {
      const auto now = clock::now();
      seconds = std::chrono::duration<double>(now - last).count();
      last = now;
    };
    CommitStats& cs = commit_stats_;
    build_triangles();
    stage(cs.triangles_s);
    build_bvh();
    stage(cs.bvh_s);
    build_lights();
    stage(cs.lights_s);
    build_media();
    stage(cs.media_s);
    build_light_volumes();
    stage(cs.light_volumes_s);
    build_embree();
    stage(cs.embree_s);
    Device& d = *device_;
    triangles_buf = Buffer::upload(d, triangles);
    bvh_buf = Buffer::upload(d, bvh_nodes);
    materials_buf = Buffer::upload(d, materials);
    media_buf = Buffer::upload(d, media);
    lights_buf = Buffer::upload(d, lights);
    grids_buf = Buffer::upload(d, grids);
    light_nodes_buf = Buffer::upload(d, light_nodes);
    stage(cs.upload_s);
    cs.total_s = std::chrono::duration<double>(clock::now() - start).count();
    cs.triangle_bytes = triangles.size() * sizeof(vrc_triangle);
    cs.bvh_bytes = bvh_nodes.size() * sizeof(vrc_bvh_node);
    cs.light_bytes = lights.size() * sizeof(vrc_light);
    cs.light_tree_bytes = light_nodes.size() * sizeof(vrc_light_node);
    cs.grid_bytes = grids.size();
    // FNV-1a over the uploaded content (not the camera fields of info_).
    uint64_t h = 1469598103934665603ull;
    auto mix = [&](const void* data, size_t bytes) {
      const auto* p = static_cast<const uint8_t*>(data);
      for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
    };
    mix(triangles.data(), triangles.size() * sizeof(vrc_triangle));
    mix(materials.data(), materials.size() * sizeof(vrc_material));
    mix(media.data(), media.size() * sizeof(vrc_medium));
    mix(lights.data(), lights.size() * sizeof(vrc_light));
    mix(grids.data(), grids.size());
    content_hash_ = h;
  } catch (...) {
    if (rtc_scene_) rtcReleaseScene(rtc_scene_);
    if (rtc_surfaces_) rtcReleaseScene(rtc_surfaces_);
    rtcReleaseDevice(rtc_device_);
    throw;
  }
}

DeviceScene::~DeviceScene() {
  if (rtc_scene_) rtcReleaseScene(rtc_scene_);
  if (rtc_surfaces_) rtcReleaseScene(rtc_surfaces_);
  if (rtc_device_) rtcReleaseDevice(rtc_device_);
}

void DeviceScene::build_triangles() {
  triangles.clear();
  vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (const Mesh& m : scene_.meshes) {
    for (size_t t = 0; t < m.triangle_count(); ++t) {
      const vec3& a = m.positions[m.indices[3 * t]];
      const vec3& b = m.positions[m.indices[3 * t + 1]];
      const vec3& c = m.positions[m.indices[3 * t + 2]];
      vrc_triangle tri{};
      tri.v0 = f4(a);
      tri.e1 = f4(b - a);
      tri.e2 = f4(c - a);
      tri.material = m.medium >= 0 ? -1 : m.material;
      tri.medium = m.medium;
      tri.light = -1;
      triangles.push_back(tri);
      lo = min(lo, min(a, min(b, c)));
      hi = max(hi, max(a, max(b, c)));
    }
  }
  const Camera& cam = scene_.camera;
  lo = min(lo, cam.origin);
  hi = max(hi, cam.origin);
  for (const Light& l : scene_.lights)
    if (l.type != LightType::Directional && l.type != LightType::Constant) {
      lo = min(lo, l.position);
      hi = max(hi, l.position);
    }
  float extent = max_component(hi - lo);
  float magnitude = std::max(max_component(max(-lo, hi)), 1.0f);
  vrc_scene_info& info = info_;
  info.bounds_lo = f4(lo);
  info.bounds_hi = f4(hi);
  // Secondary rays start this far from surfaces: large enough for float32 at the scene's coordinate
  // magnitude, small against its extent.
  info.ray_epsilon = std::max(1e-4f * std::max(extent, 1e-3f), 4e-6f * magnitude);

  vec3 forward = normalize(cam.target - cam.origin);
  vec3 right = normalize(cross(forward, cam.up));
  vec3 up = cross(right, forward);
  float tan_half = std::tan(0.5f * cam.fov_degrees * kDegrees);
  info.cam_origin = f4(cam.origin);
  info.cam_forward = f4(forward);
  info.cam_right = f4(right * tan_half);
  info.cam_up = f4(up * (tan_half * float(cam.height) / float(cam.width)));
  info.width = cam.width;
  info.height = cam.height;
}

void DeviceScene::build_bvh() {
  std::vector<int> order;
  build_device_bvh(rtc_device_, triangles, bvh_nodes, order);
  info_.triangle_count = static_cast<int>(triangles.size());
  info_.node_count = static_cast<int>(bvh_nodes.size());
}

void DeviceScene::build_lights() {
  lights.clear();
  materials.clear();
  for (const Material& m : scene_.materials) materials.push_back({f4(m.albedo), f4(m.emission)});

  // Selection probability proportional to emitted power, so bright lights get the samples.
  std::vector<float> power;
  vec3 lo(info_.bounds_lo.s[0], info_.bounds_lo.s[1], info_.bounds_lo.s[2]);
  vec3 hi(info_.bounds_hi.s[0], info_.bounds_hi.s[1], info_.bounds_hi.s[2]);
  float scene_radius = 0.5f * length(hi - lo);
  info_.environment = -1;
  for (const Light& l : scene_.lights) {
    vrc_light d{};
    d.position = f4(l.position);
    d.direction = f4(normalize(l.direction));
    d.intensity = f4(l.intensity);
    d.triangle = -1;
    float solid_angle = 4.0f * 3.14159265f;
    switch (l.type) {
      case LightType::Point: d.type = VRC_LIGHT_POINT; break;
      case LightType::Cosine: d.type = VRC_LIGHT_COSINE; solid_angle = 3.14159265f; break;
      case LightType::Spot: {
        d.type = VRC_LIGHT_SPOT;
        d.cutoff = l.cutoff_angle * kDegrees;
        float beam = std::min(l.beam_width, l.cutoff_angle) * kDegrees;
        d.beam = beam;
        d.inv_transition = d.cutoff > beam ? 1.0f / (d.cutoff - beam) : 0.0f;
        // 2 pi (1 - cos a) written as 4 pi sin^2(a / 2): no cancellation for narrow cones.
        const float half = 0.25f * (d.cutoff + beam), sin_half = std::sin(half);
        solid_angle = 4.0f * 3.14159265f * sin_half * sin_half;
        break;
      }
      case LightType::Directional:
        d.type = VRC_LIGHT_DIRECTIONAL;
        solid_angle = 3.14159265f * std::max(scene_radius * scene_radius, 1e-6f);
        break;
      case LightType::Constant:
        d.type = VRC_LIGHT_CONSTANT;
        info_.environment = static_cast<int>(lights.size());
        solid_angle = environment_power_factor(scene_radius);
        break;
    }
    lights.push_back(d);
    power.push_back(luminance(l.intensity) * solid_angle);
  }
  for (size_t i = 0; i < triangles.size(); ++i) {
    vrc_triangle& t = triangles[i];
    if (t.material < 0) continue;
    const Material& m = scene_.materials[t.material];
    if (max_component(m.emission) <= 0.0f) continue;
    vec3 e1(t.e1.s[0], t.e1.s[1], t.e1.s[2]), e2(t.e2.s[0], t.e2.s[1], t.e2.s[2]);
    float area = 0.5f * length(cross(e1, e2));
    vrc_light d{};
    d.type = VRC_LIGHT_AREA;
    d.triangle = static_cast<int>(i);
    d.intensity = f4(m.emission);
    t.light = static_cast<int>(lights.size());
    lights.push_back(d);
    power.push_back(luminance(m.emission) * area * 3.14159265f);
  }
  double total = 0;
  for (float p : power) total += std::max(p, 0.0f);
  double cdf = 0;
  for (size_t i = 0; i < lights.size(); ++i) {
    // A light of zero power is never chosen; if all are zero, choose uniformly (an all-black image).
    double p = total > 0 ? std::max(power[i], 0.0f) / total : 1.0 / double(lights.size());
    cdf += p;
    lights[i].pmf = static_cast<float>(p);
    lights[i].cdf = i + 1 == lights.size() ? 1.0f : static_cast<float>(cdf);
  }
  info_.light_count = static_cast<int>(lights.size());
  const auto tree_start = std::chrono::steady_clock::now();
  info_.light_sampler = VRC_LIGHT_SAMPLER_TREE;
  info_.light_infinite_count = build_light_tree(lights, triangles, power, light_nodes);
  commit_stats_.light_tree_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tree_start).count();
}

void DeviceScene::build_light_volumes() {
  std::vector<vec3> lo, hi;
  for (const Medium& m : scene_.media) {
    const BoundingBox b = mesh_bounds(scene_.meshes[m.boundary]);
    lo.push_back(vec3(float(b.lo.x), float(b.lo.y), float(b.lo.z)));
    hi.push_back(vec3(float(b.hi.x), float(b.hi.y), float(b.hi.z)));
  }
  append_light_volumes(scene_, media, lights, lo, hi, grids, info_);
}

// Appends grid g to the grid buffer and points medium d at it.
void DeviceScene::add_grid(vrc_medium& d, const DensityGrid& g, const std::string& label) {
  auto append = [&](const void* data, size_t bytes) {
    const size_t at = (grids.size() + 31) / 32 * 32;  // NanoVDB's alignment
    if (at + bytes > size_t(std::numeric_limits<int>::max()))
      fail(VRC_ERROR_OUT_OF_MEMORY, g.label + ": the scene's density grids exceed 2 GiB");
    grids.resize(at + bytes);
    std::memcpy(grids.data() + at, data, bytes);
    return int(at);
  };
  const int grid_at = append(g.nanovdb.data(), g.nanovdb.size());
  // The majorant level of least expected tracking cost for this medium's extinction.
  const float sigma_t_max = std::max({d.sigma_t.s[0], d.sigma_t.s[1], d.sigma_t.s[2]});
  const MajorantLevel& level = g.majorants[choose_majorant_level(g.majorants, sigma_t_max, g.min_voxel_world)];
  describe_grid_medium(d, g, level, grid_at, append(level.max.data(), level.max.size() * sizeof(float)));
  const std::string warning =
      majorant_warning(level, sigma_t_max, g.min_voxel_world, g.max_value, label + " (" + g.label + ")");
  if (!warning.empty()) warnings.push_back(warning);
}

void DeviceScene::build_media() {
  media.clear();
  grids.clear();
  const size_t n = scene_.media.size();
  std::vector<double> volume(n);
  std::vector<BoundingBox> bounds(n);  // each boundary's box
  for (size_t i = 0; i < n; ++i) {
    const Medium& m = scene_.media[i];
    vrc_medium d{};
    d.sigma_t = f4(m.sigma_t);
    d.sigma_s = f4(m.sigma_t * m.albedo);
    d.g = m.g;
    d.kind = VRC_MEDIUM_HOMOGENEOUS;
    d.parent = -1;
    d.grid = d.majorants = -1;
    if (m.density) add_grid(d, *m.density, "media[" + std::to_string(i) + "]");
    media.push_back(d);
    bounds[i] = mesh_bounds(scene_.meshes[m.boundary]);
    const dvec3 e = bounds[i].hi - bounds[i].lo;
    volume[i] = e.x * e.y * e.z;
  }
  // The innermost medium containing a point: the smallest (by bounding volume) whose boundary holds
  // it. The rays of point_in_mesh are cast only for the boxes that hold the point (64 lights away
  // from a 1M-triangle medium took 12 s of probes without that test).
  auto innermost = [&](const vec3& p, int exclude) {
    int best = -1;
    for (size_t i = 0; i < n; ++i) {
      if (int(i) == exclude) continue;
      if (!point_in_mesh(scene_.meshes[scene_.media[i].boundary], bounds[i], p)) continue;
      if (best < 0 || volume[i] < volume[best]) best = int(i);
    }
    return best;
  };
  for (size_t i = 0; i < n; ++i) {
    const Mesh& b = scene_.meshes[scene_.media[i].boundary];
    // A point just inside the boundary's first triangle stands for the whole medium.
    vec3 a = b.positions[b.indices[0]], c1 = b.positions[b.indices[1]], c2 = b.positions[b.indices[2]];
    vec3 centroid = (a + c1 + c2) / 3.0f;
    vec3 normal = normalize(cross(c1 - a, c2 - a));
    media[i].parent = innermost(centroid - normal * (VRC_SIDE_PROBE_EPSILONS * info_.ray_epsilon), int(i));
  }
  if (grids.empty()) grids.resize(32);
  info_.medium_count = static_cast<int>(n);
  info_.camera_medium = innermost(scene_.camera.origin, -1);
  // Photon paths start at a point-like light in its medium: found once here, not per photon. A light
  // on a boundary (within a few ray epsilons) is in one medium for some directions and in another
  // for the rest, and a first ray from it can miss the crossing at t ~ 0: its photons find their
  // medium per direction (pm.cl).
  for (vrc_light& l : lights) {
    if (l.type == VRC_LIGHT_AREA || l.type == VRC_LIGHT_DIRECTIONAL || l.type == VRC_LIGHT_CONSTANT) {
      l.medium = -1;
      continue;
    }
    const vec3 p(l.position.s[0], l.position.s[1], l.position.s[2]);
    l.medium = innermost(p, -1);
    const float e = VRC_SIDE_PROBE_EPSILONS * info_.ray_epsilon;
    for (const vec3& step : {vec3(e, 0, 0), vec3(-e, 0, 0), vec3(0, e, 0), vec3(0, -e, 0), vec3(0, 0, e), vec3(0, 0, -e)})
      if (innermost(p + step, -1) != l.medium) {
        l.medium = VRC_LIGHT_ON_BOUNDARY;
        break;
      }
  }
}

namespace {

// One Embree triangle geometry holding the triangles for which keep(i) is true, in their order.
template <class Keep>
RTCScene embree_scene_of(RTCDevice device, const std::vector<vrc_triangle>& triangles, Keep keep) {
  RTCScene scene = rtcNewScene(device);
  size_t n = 0;
  for (size_t i = 0; i < triangles.size(); ++i) n += keep(i) ? 1 : 0;
  if (n > 0) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * n));
    auto* idx = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), n));
    if (!v || !idx) {
      rtcReleaseGeometry(g);
      rtcReleaseScene(scene);
      fail(VRC_ERROR_OUT_OF_MEMORY, "Embree geometry allocation failed");
    }
    size_t j = 0;
    for (size_t i = 0; i < triangles.size(); ++i) {
      if (!keep(i)) continue;
      const vrc_triangle& t = triangles[i];
      for (int k = 0; k < 3; ++k) {
        v[9 * j + k] = t.v0.s[k];
        v[9 * j + 3 + k] = t.v0.s[k] + t.e1.s[k];
        v[9 * j + 6 + k] = t.v0.s[k] + t.e2.s[k];
      }
      idx[3 * j] = unsigned(3 * j);
      idx[3 * j + 1] = unsigned(3 * j + 1);
      idx[3 * j + 2] = unsigned(3 * j + 2);
      ++j;
    }
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(scene);
  return scene;
}

}  // namespace

void DeviceScene::build_embree() {
  // The same (reordered) triangle order as the device, so primID indexes `triangles` directly.
  rtc_scene_ = embree_scene_of(rtc_device_, triangles, [](size_t) { return true; });
  rtc_surfaces_ = embree_scene_of(rtc_device_, triangles, [&](size_t i) { return triangles[i].medium < 0; });
  surface_triangles_.clear();
  for (size_t i = 0; i < triangles.size(); ++i)
    if (triangles[i].medium < 0) surface_triangles_.push_back(int(i));
}

int DeviceScene::closest_hit(const vec3& o, const vec3& d, float tmin, float& t, float tmax) const {
  const int tri = vrc::closest_hit(rtc_scene_, o, d, tmin, t, tmax);
  if (tri < 0 || triangles[size_t(tri)].medium < 0) return tri;
  // A boundary: does a surface lie within the rounding of the two distances behind it?
  const float o_mag = std::max(std::fabs(o.x), std::max(std::fabs(o.y), std::fabs(o.z)));
  const float window = leave_tmin(triangles[size_t(tri)], d) + 32.0f * 1.1920929e-7f * (o_mag + t);
  float ts = 0.0f;
  const int surface = vrc::closest_hit(rtc_surfaces_, o, d, tmin, ts, std::min(t + window, tmax));
  if (surface < 0) return tri;
  t = ts;
  return surface_triangles_[size_t(surface)];
}

}  // namespace vrc
