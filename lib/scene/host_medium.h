// A committed medium as the host's estimators ask it (the model: pbrt-v4's Medium, Mitsuba's
// medium queries): its coefficients at a point, their largest value, and the optical depth along
// a segment. A homogeneous medium is the case of density 1 everywhere, so the camera pass, the
// world-space radii, the photon estimates and the planner ask the medium instead of branching on
// its kind (the kernels' counterpart: device/medium.h over the majorant tracker of device/grid.h).
#pragma once
#include <vector>
#include "math/vec3.h"
#include "shared/types.h"

namespace vrc {

class DeviceScene;
struct DensityGrid;
struct MajorantLevel;
struct Medium;

class HostMedium {
 public:
  HostMedium(const DeviceScene& scene, int medium);
  // The same from the medium's device description and the scene's medium it was made from (during
  // the commit, before the DeviceScene exists: the light volumes).
  HostMedium(const vrc_medium& device, const Medium& medium);

  const vrc_medium& coefficients() const { return m_; }  // sigma_t, sigma_s per unit density; g
  // The density grid of a heterogeneous medium; null for a homogeneous one.
  const DensityGrid* grid() const { return grid_; }
  bool homogeneous() const { return grid_ == nullptr; }
  // The density at x (1 in a homogeneous medium): sigma_t(x) = sigma_t * density(x).
  float density(const vec3& x) const;
  // The largest density anywhere in the medium (1 in a homogeneous medium).
  float density_max() const;
  vec3 sigma_t() const { return vec3(m_.sigma_t.s[0], m_.sigma_t.s[1], m_.sigma_t.s[2]); }
  vec3 sigma_s() const { return vec3(m_.sigma_s.s[0], m_.sigma_s.s[1], m_.sigma_s.s[2]); }
  // The density's integral D(s) = int_0^s density from o along d at the nodes s_i = i t / n: for a
  // grid the midpoint rule at half a voxel (density constant over each step, so D is piecewise
  // linear); for a homogeneous medium the one exact step {0, t}.
  std::vector<float> density_integral(const vec3& o, const vec3& d, float t) const;

 private:
  const vrc_medium& m_;
  const DensityGrid* grid_;
};

// How many of the scene's media are heterogeneous (density grids).
int heterogeneous_media(const DeviceScene& scene);

// Makes d, the device description of a medium (its coefficients set), the grid medium of g tracked
// against majorant level `level`: the NanoVDB grid at byte grid_at and the level's block maxima at
// majorants_at of the scene's grid buffer (device/grid.h reads them).
void describe_grid_medium(vrc_medium& d, const DensityGrid& g, const MajorantLevel& level, int grid_at,
                          int majorants_at);

}  // namespace vrc
