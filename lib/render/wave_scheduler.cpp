#include "render/wave_scheduler.h"

#include <tbb/parallel_for.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include "render/single_scatter.h"

namespace vrc {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// 30-bit Morton code of p in the box [lo, lo + extent]^3.
uint32_t morton(const vec3& p, const vec3& lo, float extent) {
  auto spread = [](uint32_t v) {
    v = (v | (v << 16)) & 0x030000FFu;
    v = (v | (v << 8)) & 0x0300F00Fu;
    v = (v | (v << 4)) & 0x030C30C3u;
    v = (v | (v << 2)) & 0x09249249u;
    return v;
  };
  auto q = [&](float x, float l) {
    float u = (x - l) / extent;
    return uint32_t(std::clamp(u, 0.0f, 1.0f) * 1023.0f);
  };
  return spread(q(p.x, lo.x)) | (spread(q(p.y, lo.y)) << 1) | (spread(q(p.z, lo.z)) << 2);
}

// The spacing a wave keeps between the misses it accepts: half the radius a record there is likely
// to get — the smallest of the records already nearby, or the largest allowed where there are none —
// so one wave does not place records that the next would have found covered.
float predicted_spacing(const RecordCache& cache, const CacheQuery& q, const WaveOptions& o) {
  float largest = clamp_radius(std::numeric_limits<float>::infinity(), o.limits, q.depth);
  return cache.nearby_radius(q.position, q.medium, largest);
}

// A query's lookup in the cache being filled: spherical-harmonic records are read toward its
// direction; a query on a surface carries its normal in `direction` (WaveOptions::on_surfaces).
struct Lookup {
  const RecordCache& cache;
  const WaveOptions& opt;
  const SegmentOcclusion* occlusion;

  const vec3* normal_of(const CacheQuery& q) const { return opt.on_surfaces ? &q.direction : nullptr; }
  int operator()(const CacheQuery& q, vec3& value) const {
    if (!opt.sh) return cache.lookup(q.position, q.medium, value, occlusion, normal_of(q));
    float basis[ShConvolution::kMaxCoefficients];
    opt.sh->basis(q.medium, q.direction, basis);
    return cache.lookup(q.position, q.medium, value, occlusion, normal_of(q), basis, opt.sh->used(q.medium));
  }
  bool covers(const CacheQuery& q) const { return cache.covers(q.position, q.medium, occlusion, normal_of(q)); }
};

// The queries in (medium, Morton code, index) order, sorted once: the order in which a wave
// accepts misses.
std::vector<uint32_t> morton_order(const std::vector<CacheQuery>& queries, const vec3& lo, float extent) {
  std::vector<std::pair<uint64_t, uint32_t>> order(queries.size());
  tbb::parallel_for(size_t(0), queries.size(), [&](size_t i) {
    const CacheQuery& q = queries[i];
    order[i] = {(uint64_t(uint32_t(q.medium + 1)) << 32) | morton(q.position, lo, extent), uint32_t(i)};
  });
  std::sort(order.begin(), order.end());
  std::vector<uint32_t> ids(order.size());
  for (size_t i = 0; i < order.size(); ++i) ids[i] = order[i].second;
  return ids;
}

// A well-spread subset of the misses: in Morton order, accept a miss only if no accepted one of
// this wave lies within its predicted spacing (a hash grid with the median spacing as cell size).
// Waves grow geometrically: before any record exists the predicted spacing is only the largest
// radius the limits allow, which in pixels shrinks with the resolution, so a first wave of every
// miss would place far more records than their world-space radii need.
std::vector<CacheQuery> pick_wave(const RecordCache& cache, const std::vector<CacheQuery>& queries,
                                  const std::vector<uint32_t>& misses, const std::vector<uint32_t>& morton_ids,
                                  const WaveOptions& opt, int wave_index, const vec3& lo, float extent) {
  std::vector<uint8_t> is_miss(queries.size(), 0);
  for (uint32_t id : misses) is_miss[id] = 1;
  std::vector<uint32_t> order;
  order.reserve(misses.size());
  for (uint32_t id : morton_ids)
    if (is_miss[id]) order.push_back(id);
  // Predicted spacing of each miss, in Morton order.
  std::vector<float> spacing(order.size());
  tbb::parallel_for(size_t(0), order.size(),
                    [&](size_t k) { spacing[k] = predicted_spacing(cache, queries[order[k]], opt); });
  std::vector<float> sorted_spacing = spacing;
  std::nth_element(sorted_spacing.begin(), sorted_spacing.begin() + sorted_spacing.size() / 2, sorted_spacing.end());
  const float cell = std::max(sorted_spacing[sorted_spacing.size() / 2], 1e-6f * extent);
  auto key = [&](int x, int y, int z) {
    return (uint64_t(uint32_t(x) & 0x1FFFFF) << 42) | (uint64_t(uint32_t(y) & 0x1FFFFF) << 21) |
           uint64_t(uint32_t(z) & 0x1FFFFF);
  };
  std::unordered_multimap<uint64_t, uint32_t> grid;
  std::vector<CacheQuery> wave;
  const size_t most = std::min(opt.max_wave, size_t(opt.first_wave) << std::min(wave_index, 20));
  for (size_t k = 0; k < order.size() && wave.size() < most; ++k) {
    const uint32_t id = order[k];
    const CacheQuery& q = queries[id];
    const float s = spacing[k];
    int cx = int(std::floor((q.position.x - lo.x) / cell)), cy = int(std::floor((q.position.y - lo.y) / cell)),
        cz = int(std::floor((q.position.z - lo.z) / cell));
    bool free = true;
    // The query's own cell first: most rejections are found there, after one hash lookup.
    static constexpr int kOffsets[3] = {0, -1, 1};
    for (int ix = 0; ix < 3 && free; ++ix)
      for (int iy = 0; iy < 3 && free; ++iy)
        for (int iz = 0; iz < 3 && free; ++iz) {
          auto range = grid.equal_range(key(cx + kOffsets[ix], cy + kOffsets[iy], cz + kOffsets[iz]));
          for (auto it = range.first; it != range.second; ++it) {
            const CacheQuery& a = queries[it->second];
            if (a.medium == q.medium && length(a.position - q.position) < s) {
              free = false;
              break;
            }
          }
        }
    if (!free) continue;
    grid.emplace(key(cx, cy, cz), id);
    wave.push_back(q);
  }
  return wave;
}

// The records of an evaluated wave, with the metric's radii clamped to the limits (before the
// refiner shrinks them at boundaries).
std::vector<CacheRecord> wave_records(const std::vector<CacheQuery>& wave, const std::vector<float>& value,
                                      const std::vector<float>& gradient, const std::vector<float>& metric,
                                      const WaveOptions& opt, std::vector<float>& radii) {
  const float lum[3] = {0.2126f, 0.7152f, 0.0722f};
  const size_t K = opt.sh ? size_t(opt.sh->coefficients()) : 1;
  std::vector<CacheRecord> records(wave.size());
  radii.assign(wave.size(), 0.0f);
  auto gradient_of = [&](size_t j, int c) {
    const float* g = &gradient[9 * j + 3 * c];
    return vec3(g[0], g[1], g[2]);
  };
  for (size_t k = 0; k < wave.size(); ++k) {
    CacheRecord& r = records[k];
    r.position = wave[k].position;
    r.medium = wave[k].medium;
    RadiusInput in;
    if (opt.sh) {
      r.sh.assign(value.begin() + 3 * K * k, value.begin() + 3 * K * (k + 1));
      r.sh_gradient.resize(3 * K);
      for (size_t j = 0; j < K; ++j)
        for (int c = 0; c < 3; ++c) r.sh_gradient[3 * j + c] = gradient_of(K * k + j, c);
    }
    for (int c = 0; c < 3; ++c) {
      // A spherical-harmonic record's value is its direction average (kShY00 c_00).
      const float scale = opt.sh ? kShY00 : 1.0f;
      r.value[c] = scale * value[3 * K * k + c];
      r.gradient[c] = gradient_of(K * k, c) * scale;
      in.L += lum[c] * r.value[c];
      in.gradient += r.gradient[c] * lum[c];
    }
    in.gradient_abs = metric[kMetricFloats * k];
    for (int j = 0; j < 6; ++j) in.hessian[j] = metric[kMetricFloats * k + 1 + j];
    radii[k] = clamp_radius(metric_radius(opt.metric, in, opt.tolerance), opt.limits, wave[k].depth);
  }
  return records;
}

// Few records carry the image (WaveOptions::min_total_samples): the records this fill placed (from
// index `first` on, at the queries `placed`) evaluated again, in pairs of passes averaged as two
// halves, until the two halves' images agree. Returns whether it ran.
bool average_few_records(RecordCache& cache, size_t first, const std::vector<CacheQuery>& placed,
                         const std::vector<CacheQuery>& queries, const WaveOptions& opt, const RecordEvaluator& evaluate,
                         const Lookup& look_up, WaveStats& stats) {
  if (!(opt.min_total_samples > 0.0 && opt.samples_per_record > 0 && !placed.empty())) return false;
  // The cache's records in all: records kept from an earlier render (a camera move, or the passes
  // of a progressive render) carry the image beside those placed now.
  const double have = double(cache.size()) * double(opt.samples_per_record);
  if (have >= opt.min_total_samples) return false;
  auto t0 = Clock::now();
  const size_t K = opt.sh ? size_t(opt.sh->coefficients()) : 1, N = placed.size(), F = 3 * K;
  // Two halves of the passes, each averaged on its own: half 0 holds the first evaluation.
  std::vector<double> half[2] = {std::vector<double>(F * N, 0.0), std::vector<double>(F * N, 0.0)};
  for (size_t k = 0; k < N; ++k) {
    const CacheRecord& r = cache.records()[first + k];
    for (size_t j = 0; j < F; ++j) half[0][F * k + j] = opt.sh ? r.sh[j] : r.value[int(j)];
  }
  auto set_records = [&](const std::vector<double>& a, const std::vector<double>* b, double count) {
    for (size_t k = 0; k < N; ++k) {
      std::vector<float> sh(opt.sh ? F : 0);
      vec3 v;
      for (size_t j = 0; j < F; ++j) {
        const float mean = float((a[F * k + j] + (b ? (*b)[F * k + j] : 0.0)) / count);
        if (opt.sh) sh[j] = mean;
        if (j < 3) v[int(j)] = opt.sh ? kShY00 * mean : mean;
      }
      cache.set_value(first + k, v, sh);
    }
  };
  // The queries' mean luminance as the cache now stands: the image's proxy.
  auto query_mean = [&]() {
    std::vector<double> lum(queries.size(), 0.0);
    tbb::parallel_for(size_t(0), queries.size(), [&](size_t q) {
      vec3 v(0.0f);
      if (look_up(queries[q], v) > 0) lum[q] = 0.2126 * v.x + 0.7152 * v.y + 0.0722 * v.z;
    });
    double m = 0.0;
    for (double l : lum) m += l;
    return m / double(std::max<size_t>(queries.size(), 1));
  };
  // Pairs of passes until the two halves' images agree to kRecordRelativeError (their
  // difference over 2 estimates the error of the whole average), at most 15 more passes.
  int passes = 0, below = 0;
  while (passes < 15) {
    std::vector<float> value, gradient, metric;
    evaluate(placed, value, gradient, metric);
    ++passes;
    std::vector<double>& h = half[passes % 2];
    for (size_t j = 0; j < h.size(); ++j) h[j] += value[j];
    if (passes % 2 == 0) continue;
    const double n = double(passes + 1) / 2.0;
    set_records(half[0], nullptr, n);
    const double m0 = query_mean();
    set_records(half[1], nullptr, n);
    const double m1 = query_mean();
    stats.records_error = m0 + m1 > 0.0 ? std::fabs(m0 - m1) / (m0 + m1) : 0.0;
    // One difference is a single draw of the error (seed 9 of a fog box stopped at 0.35 % and
    // read 0.94 of pt): two checks in a row must agree.
    below = stats.records_error < kRecordRelativeError ? below + 1 : 0;
    if (below >= 2) break;
  }
  set_records(half[0], &half[1], double(passes + 1));
  stats.extra_passes = passes;
  stats.kernel_s += seconds_since(t0);
  return true;
}

}  // namespace

std::vector<vec3> fill_and_lookup(RecordCache& cache, const std::vector<CacheQuery>& queries,
                                  const WaveOptions& opt, const RecordEvaluator& evaluate,
                                  const RadiusRefiner& refine, const SegmentOcclusion* occlusion, WaveStats& stats,
                                  std::vector<int>* coverage) {
  std::vector<vec3> result(queries.size());
  const bool refit = opt.fit_reach > 0.0f;
  const Lookup look_up{cache, opt, occlusion};
  vec3 lo(1e30f), hi(-1e30f);
  for (const CacheQuery& q : queries) {
    lo = min(lo, q.position);
    hi = max(hi, q.position);
  }
  const float extent = std::max(max_component(hi - lo), 1e-6f);
  // Lookups run in the queries' own order (camera rays: coherent in memory and space).
  std::vector<uint32_t> pending(queries.size());
  for (size_t i = 0; i < pending.size(); ++i) pending[i] = uint32_t(i);
  const std::vector<uint32_t> morton_ids = morton_order(queries, lo, extent);

  const size_t first_placed = cache.size();
  std::vector<CacheQuery> placed;  // the queries of the records this fill inserts, in order
  while (!pending.empty()) {
    // 1. Look every pending query up; keep the misses (in their order: deterministic).
    auto t0 = Clock::now();
    std::vector<uint8_t> hit(pending.size(), 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, pending.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t k = r.begin(); k != r.end(); ++k) {
        const CacheQuery& q = queries[pending[k]];
        if (refit) {  // the values come after the fit: here only whether some record covers
          hit[k] = look_up.covers(q) ? 1 : 0;
          continue;
        }
        int n = look_up(q, result[pending[k]]);
        hit[k] = n > 0 ? 1 : 0;
        if (coverage) (*coverage)[pending[k]] += n;  // each query is a hit once: no race
      }
    });
    std::vector<uint32_t> misses;
    for (size_t k = 0; k < pending.size(); ++k)
      if (!hit[k]) misses.push_back(pending[k]);
    stats.lookup_s += seconds_since(t0);
    if (misses.empty()) break;

    // 2. A well-spread subset of the misses.
    t0 = Clock::now();
    const std::vector<CacheQuery> wave = pick_wave(cache, queries, misses, morton_ids, opt, stats.waves, lo, extent);
    stats.insert_s += seconds_since(t0);

    // 3. Evaluate the wave in one launch.
    t0 = Clock::now();
    std::vector<float> value, gradient, metric;
    evaluate(wave, value, gradient, metric);
    stats.kernel_s += seconds_since(t0);

    // 4. Radii from the metric, shrunk at boundaries, then insertion.
    std::vector<float> radii;
    std::vector<CacheRecord> records = wave_records(wave, value, gradient, metric, opt, radii);
    std::vector<uint8_t> near_surface(wave.size(), 0);
    if (refine) {
      auto tr = Clock::now();
      refine(wave, radii, near_surface);
      stats.kernel_s += seconds_since(tr);
    }
    t0 = Clock::now();
    std::vector<float> clearance(wave.size(), 0.0f);
    if (occlusion)
      tbb::parallel_for(size_t(0), wave.size(), [&](size_t k) {
        if (near_surface[k]) clearance[k] = occlusion->clearance(wave[k].position, radii[k]);
      });
    for (size_t k = 0; k < wave.size(); ++k) {
      // Shrinking at boundaries may go below the lower limits (a record straddling a cone edge or a
      // shadow would extrapolate across it); the record must still cover its own query, or the wave
      // would never end.
      records[k].radius = std::max(radii[k], 1e-6f * extent);
      records[k].near_surface = near_surface[k] != 0;
      records[k].clearance = clearance[k];
      if (opt.on_surfaces) records[k].normal = wave[k].direction;
      records[k].constant = opt.constant;
      cache.insert(records[k]);
      placed.push_back(wave[k]);
    }
    stats.insert_s += seconds_since(t0);
    ++stats.waves;
    pending.swap(misses);
  }
  // 5. Few records: more samples for each (WaveOptions::min_total_samples), averaged.
  const bool averaged = average_few_records(cache, first_placed, placed, queries, opt, evaluate, look_up, stats);
  if ((refit || averaged) && cache.size() > 0) {
    auto t0 = Clock::now();
    if (refit) cache.fit_gradients(opt.fit_reach);
    stats.insert_s += seconds_since(t0);
    t0 = Clock::now();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, queries.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t k = r.begin(); k != r.end(); ++k) {
        int n = look_up(queries[k], result[k]);
        if (coverage && refit) (*coverage)[k] += n;
      }
    });
    stats.lookup_s += seconds_since(t0);
  }
  return result;
}

}  // namespace vrc
