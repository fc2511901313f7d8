// Lazy, view-driven, batched filling of a radiance cache (ARCHITECTURE.md section 2): query every
// point, pick a well-spread subset of the misses, evaluate it in one kernel launch, insert the new
// records, re-query the misses; repeat until every point is covered.
#pragma once
#include <functional>
#include <vector>
#include "cache/record_cache.h"
#include "cache/radius.h"
#include "cache/sh_convolution.h"

namespace vrc {

struct CacheQuery {
  vec3 position;
  vec3 direction;
  float depth;  // distance from the camera, for the screen-space radius limits
  int medium;
  int tri = -1;  // a point on a surface: its triangle (direction is then its normal)
};

struct WaveOptions {
  float tolerance = 0.05f;
  RadiusMetric metric = RadiusMetric::Second;
  RadiusLimits limits;
  size_t max_wave = 1 << 15;  // records per kernel launch at most
  size_t first_wave = 512;    // records in the first launch; each next may double
  bool constant = false;      // the records do not extrapolate (CacheRecord::constant)
  // After filling, fit each record's gradient to its neighbours (RecordCache::fit_gradients, this
  // reach in radii; 0: off) and look every query up again with those gradients.
  float fit_reach = 0.0f;
  // The queries lie on surfaces and CacheQuery::direction is their unit normal: records get it
  // (CacheRecord::normal) and serve only queries on surfaces facing the same way.
  bool on_surfaces = false;
  // Spherical-harmonic records (null: RGB): the evaluator returns sh->coefficients() coefficients
  // per record (value: 3 each, gradient: 9 each), and each query reads them toward its direction.
  const ShConvolution* sh = nullptr;
  // Few records carry the whole image and nothing averages their noise (a fog box seen from inside
  // rested on ~1 record of 256 walks: 0.89-1.07 of pt between seeds): when the records this fill
  // placed, with those the cache held already, hold fewer than min_total_samples samples in all
  // (samples_per_record each), those placed are
  // evaluated again with fresh samples, in pairs of passes averaged as two halves, until the
  // queries' mean read from either half agree within 2 kRecordRelativeError twice in a row (their
  // difference over 2 estimates the error of the whole average: a per-record standard error missed that the few
  // records nearest a camera inside the medium make the whole image), at most 15 more passes.
  // 0: off.
  double min_total_samples = 0.0;
  int samples_per_record = 0;
};

constexpr double kRecordRelativeError = 0.005;

struct WaveStats {
  int waves = 0;
  int extra_passes = 0;  // the passes of min_total_samples
  double records_error = -1.0;  // their estimate of the records' relative error (-1: none made)
  double lookup_s = 0, kernel_s = 0, insert_s = 0;
};

// Evaluates records at the given queries: for each, value (3), gradient (9) and metric inputs; for
// spherical-harmonic records value (3 K) and gradient (9 K) for the K coefficients in order, the
// channels of one coefficient together (WaveOptions::sh).
using RecordEvaluator = std::function<void(const std::vector<CacheQuery>& at, std::vector<float>& value,
                                           std::vector<float>& gradient, std::vector<float>& metric)>;

// Shrinks the radii of the records just evaluated at `at` where they would reach across a boundary
// the gradient cannot see (shadows, media); may be null.
// near_surface[k] = 1 marks a record that may only serve queries that see its centre.
using RadiusRefiner = std::function<void(const std::vector<CacheQuery>& at, std::vector<float>& radii,
                                         std::vector<uint8_t>& near_surface)>;

// Fills `cache` until every query is covered and returns the cached value at each query; adds the
// number of records blended at each query to `coverage` (debug views) when it is not null.
// Deterministic: the same queries and evaluator give the same records whatever the thread count.
std::vector<vec3> fill_and_lookup(RecordCache& cache, const std::vector<CacheQuery>& queries,
                                  const WaveOptions& options, const RecordEvaluator& evaluate,
                                  const RadiusRefiner& refine, const SegmentOcclusion* occlusion, WaveStats& stats,
                                  std::vector<int>* coverage = nullptr);

}  // namespace vrc
