#include "cache/sh_convolution.h"

#include <algorithm>
#include <cmath>
#include "math/fp64.h"

namespace vrc {

static_assert(ShConvolution::kMaxOrder == VRC_SH_MAX_ORDER && ShConvolution::kMaxCoefficients == VRC_SH_MAX_COEFFS,
              "the host's and the kernels' SH limits agree");

ShConvolution::ShConvolution(int order, const std::vector<float>& medium_g) : order_(order) {
  for (float g : medium_g) {
    const bool isotropic = fp64::vrc_hg_is_isotropic(g) != 0;
    const double s = isotropic ? 0.0 : fp64::vrc_sh_window_strength(order, g);
    std::vector<float> band(isotropic ? 1 : order + 1);
    for (size_t l = 0; l < band.size(); ++l) band[l] = float(fp64::vrc_sh_hg_band(int(l), order, g, s));
    strength_.push_back(float(s));
    band_.push_back(std::move(band));
  }
}

int ShConvolution::used(int medium) const {
  const int bands = int(band_[medium].size());
  return bands * bands;
}

void ShConvolution::basis(int medium, const vec3& w, float* out) const {
  const std::vector<float>& band = band_[medium];
  const int order = int(band.size()) - 1;
  double Y[VRC_SH_MAX_COEFFS];
  fp64::vrc_sh_eval(order, w.x, w.y, w.z, Y);
  for (int l = 0; l <= order; ++l)
    for (int m = -l; m <= l; ++m) out[l * (l + 1) + m] = float(band[l] * Y[l * (l + 1) + m]);
}

int default_sh_order(float max_abs_g, float tolerance) {
  const double bound = std::pow(double(tolerance), 2.0 / 3.0);
  int order = kMinDefaultShOrder;
  while (order < ShConvolution::kMaxOrder && std::pow(double(max_abs_g), order + 1) > bound) ++order;
  return order;
}

double cacheable_max_g(double cache_max_g, int sh_option, double tolerance) {
  if (sh_option < 0) return cache_max_g;
  const int order = sh_option > 0 ? sh_option : ShConvolution::kMaxOrder;
  const double resolved = std::pow(std::pow(tolerance, 2.0 / 3.0), 1.0 / double(order + 1));
  return std::min(cache_max_g, resolved);
}

float max_cached_anisotropy(const std::vector<float>& g, float cache_max_g) {
  float best = 0.0f;
  for (float gi : g)
    if (!fp64::vrc_hg_is_isotropic(gi) && std::fabs(gi) <= cache_max_g) best = std::max(best, std::fabs(gi));
  return best;
}

int rc_sh_order(float max_cached_anisotropy, int sh_option, float tolerance) {
  if (max_cached_anisotropy <= 0.0f || sh_option < 0) return 0;
  return sh_option > 0 ? sh_option : default_sh_order(max_cached_anisotropy, tolerance);
}

}  // namespace vrc
