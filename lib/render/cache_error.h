// rc's own cache error (issue 29): how far the image is from what exact in-scattered radiance at
// the same march and surface points would give, from records checked against fresh evaluations at
// held-out pixels. The error a cache makes (its records' noise and their interpolation and
// extrapolation bias) is common to every pixel that reads the same records, so the spread of
// independent passes does not see all of it; this estimate does.
//
// The estimator: a random subset of the pixels that read a cache; at each, per side s = 1, 2, one
// of its points i drawn with probability p_i in proportion to its weight, and every cache C that
// reads it evaluated there afresh (F_s, the kernels that make the records, independent seeds), so
// that d_s = w_i (C_i - F_s,i) / (p_i spp) is an unbiased estimate of the pixel's cache error
// e = sum_i w_i (C_i - T_i) / spp (T = E[F]). The two sides are independent given the records, so
// E[d_1 d_2] = e^2 with no term from the fresh evaluations' own noise; d_1 d_2 / (b^2 + 0.01)
// averaged over the checked pixels and channels (b: the render's pixel) and scaled by the share of
// pixels that read a cache is the image's cache error in the units of relMSE
// (reference/image_metrics.h), its standard error from the products' spread.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>
#include "math/vec3.h"

namespace vrc {

// The points of one kind that caches serve (march points, or first surface points), each with its
// pixel and the gather's weight (the pixel adds weight * value / spp), and the caches that read them.
struct CheckedPoints {
  std::vector<uint32_t> pixel;
  std::vector<vec3> weight;
  struct Cache {
    std::string name;
    const std::vector<vec3>* cached;  // the cache's value at every point
    // Fresh values at the points `at` (indices into the points), from independent samples of the
    // record's kernel under `seed`: unbiased for what an exact record there would hold.
    std::function<std::vector<vec3>(const std::vector<size_t>& at, uint32_t seed)> fresh;
  };
  std::vector<Cache> caches;
};

struct CacheErrorOptions {
  int pixels = 256;   // pixels checked at most (all of those that read a cache when fewer)
  uint32_t pixel_seed = 0;  // the pixels' order (the same in every pass: shared_cache_error pairs them)
  uint32_t seed = 0;        // which points, and the fresh evaluations' seeds
  int spp = 1;        // camera rays per pixel: the gather divides by it
  int points = 1;     // points drawn per pixel and side (their mean is the side's estimate)
};

struct CacheError {
  double estimate = 0.0;  // mean over pixels and channels of e^2 / (b^2 + 0.01); clamped at 0
  double stderr_ = 0.0;   // its standard error
  double raw = 0.0;       // the unclamped mean (it may come out negative when the error is small)
  size_t pixels_checked = 0;
  size_t pixels_cached = 0;  // pixels that read at least one cache
  size_t evaluations = 0;    // fresh point evaluations, every cache and side
  struct PerCache {
    std::string name;
    double estimate, stderr_;
  };
  std::vector<PerCache> per_cache;  // each cache's own error alone (its sides' product)
  // The checked pixels and both sides' estimates of each one's error (every cache summed).
  std::vector<uint32_t> pixels;
  std::vector<vec3> side[2];
};

// image: the render (3 floats per pixel), whose pixels are the b of relMSE.
CacheError estimate_cache_error(const std::vector<CheckedPoints>& kinds, const std::vector<float>& image,
                                const CacheErrorOptions& options);

// The part of the cache error that independent renders share. Each render makes its own records
// (rc's passes: seed + k, reuse_cache off), so their noise and placement differ between renders
// and the renders' spread sees them; what it misses is the records' bias b_p = E[e_p], the same in
// all. Renders j != k that checked the same pixels give E[d^j d^k] = b_p^2 (their sides
// independent): the pairs' mean over the pixels every render checked and the channels, over
// (mean^2 + 0.01) with `mean` the renders' mean image, scaled by the share of pixels that read a
// cache, is the error the spread misses in relMSE units. Fewer than two renders, or no pixel that
// all of them checked: -1.
struct SharedCacheError {
  double estimate = -1.0, stderr_ = 0.0;
};
SharedCacheError shared_cache_error(const std::vector<CacheError>& renders, const std::vector<float>& mean);

// What a render's stats keep of its check (rc: the images "cache_check.side1", ".side2",
// ".pixels" and cache.check.pixels_cached), for shared_cache_error over passes; false if it has none.
bool read_cache_check(const std::map<std::string, std::vector<float>>& images,
                      const std::map<std::string, double>& extra, CacheError& out);

}  // namespace vrc
