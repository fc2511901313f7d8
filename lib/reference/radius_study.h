// The 1D valid-radius study of the seed's Figure 1f: along a line through point lights of different
// power in a homogeneous medium, the numerically optimal radius of a record against the radii of the
// two metrics (cache/radius.h). One implementation, used by tests/test_radius_1d.cpp and
// bench/radius_1d.cpp.
//
// Setup: the lights lie on the x axis; the medium (isotropic phase) fills a box far larger than the
// line, so the exact in-scattered radiance is the closed form sum_k I_k exp(-sigma_t r_k) / (4 pi r_k^2)
// (no sigma_s factor: the cached quantity is what kernels/ss.cl returns). At each position x the record
// (value, gradient, metric inputs) comes from the single-scattering kernel (or its FP64 reference),
// queried direction-free.
//
// Optimal radius: with E(R) the relative L2 error sqrt(int (L_ext - L)^2 / int L^2) over [x - R, x + R]
// on the line of vrc::extrapolate(record) against the exact L, the largest R such that E(r) <= eps for
// every r <= R (the first crossing: a record is valid on its whole ball). An interval that reaches a
// light counts as exceeding eps (L is not integrable there); R is capped at the line length.
#pragma once
#include <memory>
#include <vector>
#include "cache/record.h"

namespace vrc {

class Device;

struct RadiusStudyLight {
  double x = 0;          // position on the x axis
  double intensity = 1;  // W/sr, all channels
};

struct RadiusStudyConfig {
  std::vector<RadiusStudyLight> lights{{-2.0, 10.0}, {2.5, 3.0}};
  double sigma_t = 0.3;         // 1/m, all channels
  double x_min = -5.0, x_max = 5.5;
  int positions = 241;          // uniform positions on [x_min, x_max]; plus the extra ones below
  double light_exclusion = 0.05;  // positions closer than this to a light are skipped
  // Extra positions on both sides of each light (distances), and each saddle exactly.
  std::vector<double> near_light{0.06, 0.1, 0.2};
  float eps = 0.05f;            // the rc integrator's default "tolerance"
  int samples = 32;             // light samples per record (the rc integrator's default "samples")
  bool fp64 = false;            // the FP64 host reference instead of the kernel
  int quadrature_intervals = 1000;  // composite Simpson on [x - R, x + R]
};

struct RadiusStudyRow {
  double x = 0;
  double optimal = 0, metric1 = 0, metric2 = 0;  // "first", "second" (unclamped)
  bool saddle = false;
  CacheRecord record;  // what the kernel returned at x
};

struct RadiusStudy {
  std::vector<RadiusStudyRow> rows;  // sorted by x
  std::vector<double> saddles;       // minima of L between adjacent lights (dL/dx = 0), as float x
};

// Exact L and dL/dx on the line (double).
double radius_study_exact(const RadiusStudyConfig& config, double x);
double radius_study_exact_derivative(const RadiusStudyConfig& config, double x);
// The relative L2 error E(R) of the record's extrapolation over [x - R, x + R] (+inf if it reaches a light).
double radius_study_error(const RadiusStudyConfig& config, const CacheRecord& record, double R);
// The optimal radius of the record (see above).
double radius_study_optimal(const RadiusStudyConfig& config, const CacheRecord& record);
// Builds the scene, evaluates the records on `device` and computes every row.
RadiusStudy run_radius_study(const RadiusStudyConfig& config, std::shared_ptr<Device> device);

}  // namespace vrc
