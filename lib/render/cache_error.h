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
  uint32_t pixel_seed = 0;  // the pixels' order (the same in every pass: PooledCacheCheck pairs them)
  int skip = 0;             // cached pixels of that order passed over first (wrapping): a pass's
                            // check goes on where the last one's ended (PooledCacheCheck)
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

// The checks of passes that read the same records (rc's refining passes reuse pass 0's), pooled.
// A pass's own product d_1 d_2 at a pixel has mean e_k^2, where the pixel's error e_k = b + (the
// part that moves with the pass's camera points): b^2 plus a variance that the passes' spread
// already counts, and at 1 spp that variance can be larger than b^2. So each pixel is checked by
// two passes (render_passes: a pass checks again the pixels the pass before checked first, and
// new ones), and the product of the two passes' estimates (each its two sides' mean), independent
// camera points and fresh samples, has mean b^2: the error every pass shares, without the part
// that moves. The products are put in relMSE units with the passes' mean image for b (a 1-spp
// pass's own pixels are too noisy for b^2). Before any pixel has two passes' checks, the single
// passes' products stand in (an estimate high by that variance).
class PooledCacheCheck {
 public:
  // One pass's check (read_cache_check) of an image of `pixels` pixels.
  void add(const CacheError& pass, size_t pixels);
  size_t pixels_paired() const;  // pixels that two passes checked
  size_t pixels_checked() const { return single_pixel_.size(); }  // every pass's checks
  // The mean image's shared cache error in relMSE units (clamped at 0) and its standard error;
  // {-1, 0} before any check.
  struct Estimate {
    double estimate = -1.0, stderr_ = 0.0;
  };
  Estimate estimate(const std::vector<float>& mean) const;

 private:
  std::map<uint32_t, std::vector<vec3>> looks_;  // the passes' estimates of each pixel's error
  std::vector<uint32_t> single_pixel_;          // every pass's own products
  std::vector<vec3> single_product_;
  double share_sum_ = 0.0;  // the passes' shares of pixels that read a cache, summed
  int passes_ = 0;
};

// How many new pixels the next pass of a progressive rc render checks (it checks again the last
// pass's new ones as well), from the pooled check so far: enough for its standard error to fall
// to kPrecision of the render's current error estimate (the share of the estimate's error the
// check may make), but no more than keeps the checks within kTimeShare of the render's time,
// nor than the pixels that read a cache.
struct CheckSizing {
  static constexpr double kPrecision = 0.2;
  static constexpr double kTimeShare = 0.3;
  static constexpr int kLeast = 16;  // a smaller batch is mostly its launches' cost
  // `estimate`: the render's error estimate now (noise + bias); `pending`: pixels checked once
  // that the next pass pairs; `least`: new pixels wanted whatever the estimate (the first
  // batch, when pass 0's check alone says little); `seconds_per_pixel`: the last check's; `check_s`: the checks'
  // seconds so far; `elapsed`: the render's; `next_pass_s`: the predicted time of the pass to come.
  int new_pixels(const PooledCacheCheck& pooled, const PooledCacheCheck::Estimate& e, double estimate,
                 size_t pending, int least, double seconds_per_pixel, double check_s, double elapsed, double next_pass_s,
                 size_t cached_pixels) const;
};

// rc's cache check over a progressive render's passes (Renderer::render_passes): which pixels each
// pass checks (a refining pass the last pass's new batch again and a new batch of its own, one
// contiguous run of ranks; pass 0 none, its error not being the image's), the pooled estimate, and
// the next batch's size (CheckSizing) and time.
class PassCacheCheck {
 public:
  // first_batch: the first refining pass's pixels; pixels: the image's, until a check counts those
  // that read a cache.
  PassCacheCheck(size_t first_batch, size_t pixels) : first_batch_(first_batch), cached_pixels_(pixels) {}
  struct Batch {
    size_t pixels, skip;  // the pass's cache_check_pixels and cache_check_skip
  };
  Batch next_batch() const { return {batch_size_ + new_pixels_, batch_start_}; }
  // After a pass: its check as its stats keep it (read_cache_check) of an image of `pixels` pixels,
  // and the check's seconds; returns the pixels it checked.
  size_t add_pass(const std::map<std::string, std::vector<float>>& images, const std::map<std::string, double>& extra,
                  size_t pixels, double seconds);
  // The pooled estimate for the passes' mean image (kept for error()).
  const PooledCacheCheck::Estimate& estimate(const std::vector<float>& mean);
  const PooledCacheCheck::Estimate& error() const { return error_; }
  // Sizes the next pass's new batch from the render's error estimate now, its seconds so far and
  // the next pass's predicted seconds; returns the seconds the next pass's check is predicted to take.
  double plan_next(bool after_records_pass, double estimate, double elapsed, double next_pass_s);

 private:
  PooledCacheCheck pooled_;
  PooledCacheCheck::Estimate error_;
  size_t first_batch_, cached_pixels_;
  size_t batch_start_ = 0, batch_size_ = 0;  // the pixels checked once that the next pass checks again
  size_t new_pixels_ = 0;                    // the new pixels the next pass checks
  double seconds_ = 0.0, seconds_per_pixel_ = 0.0;
};

// What a render's stats keep of its check (rc: the images "cache_check.side1", ".side2",
// ".pixels" and cache.check.pixels_cached), for PooledCacheCheck over passes; false if it has none.
bool read_cache_check(const std::map<std::string, std::vector<float>>& images,
                      const std::map<std::string, double>& extra, CacheError& out);

}  // namespace vrc
