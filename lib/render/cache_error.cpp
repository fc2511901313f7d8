#include "render/cache_error.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace vrc {
namespace {

// The importance of a point for its pixel: what its weight passes on, summed over channels.
double importance(const vec3& w) { return std::max(double(w.x), 0.0) + std::max(double(w.y), 0.0) + std::max(double(w.z), 0.0); }

// A kind's points by pixel (only those that pass light on), as offsets into one array.
struct PointsByPixel {
  std::vector<size_t> begin, index;
  PointsByPixel(const CheckedPoints& k, size_t pixels) : begin(pixels + 1, 0) {
    for (size_t i = 0; i < k.pixel.size(); ++i)
      if (importance(k.weight[i]) > 0.0) ++begin[k.pixel[i] + 1];
    for (size_t p = 0; p < pixels; ++p) begin[p + 1] += begin[p];
    index.resize(begin[pixels]);
    std::vector<size_t> next(begin.begin(), begin.end() - 1);
    for (size_t i = 0; i < k.pixel.size(); ++i)
      if (importance(k.weight[i]) > 0.0) index[next[k.pixel[i]]++] = i;
  }
  bool empty(size_t p) const { return begin[p] == begin[p + 1]; }
};

// One point drawn for a checked pixel: which, and 1 / its probability.
struct Drawn {
  size_t slot, point;
  double inv_p;
};

Drawn draw(const CheckedPoints& k, const PointsByPixel& by, size_t pixel, size_t slot, std::mt19937_64& rng) {
  double total = 0.0;
  for (size_t j = by.begin[pixel]; j < by.begin[pixel + 1]; ++j) total += importance(k.weight[by.index[j]]);
  double u = std::uniform_real_distribution<double>(0.0, total)(rng);
  size_t j = by.begin[pixel];
  for (; j + 1 < by.begin[pixel + 1]; ++j) {
    u -= importance(k.weight[by.index[j]]);
    if (u < 0.0) break;
  }
  const size_t i = by.index[j];
  return {slot, i, total / importance(k.weight[i])};
}

uint32_t side_seed(uint32_t seed, size_t kind, size_t cache, int side) {
  uint64_t h = (uint64_t(seed) + 0x9E3779B97F4A7C15ull) * 0xBF58476D1CE4E5B9ull;
  h ^= (uint64_t(kind) << 40) ^ (uint64_t(cache) << 20) ^ uint64_t(side + 1);
  h *= 0x94D049BB133111EBull;
  return uint32_t(h ^ (h >> 31));
}

struct MeanAndError {
  double mean, stderr_;
};

// The image's share of pixels that read a cache times the mean of q and its standard error.
MeanAndError scaled_mean(const std::vector<double>& q, double share) {
  const size_t m = q.size();
  if (m == 0) return {0.0, 0.0};
  double sum = 0.0;
  for (double v : q) sum += v;
  const double mean = sum / double(m);
  double ss = 0.0;
  for (double v : q) ss += (v - mean) * (v - mean);
  const double sd = m > 1 ? std::sqrt(ss / double(m - 1)) : std::abs(mean);
  return {share * mean, share * sd / std::sqrt(double(m))};
}

}  // namespace

CacheError estimate_cache_error(const std::vector<CheckedPoints>& kinds, const std::vector<float>& image,
                                const CacheErrorOptions& options) {
  CacheError out;
  const size_t pixels = image.size() / 3;
  std::vector<PointsByPixel> by;
  std::vector<uint8_t> cached(pixels, 0);
  for (const CheckedPoints& k : kinds) {
    by.emplace_back(k, pixels);
    if (k.caches.empty()) continue;
    for (size_t p = 0; p < pixels; ++p) cached[p] |= by.back().empty(p) ? 0 : 1;
  }
  std::vector<size_t> candidates;
  for (size_t p = 0; p < pixels; ++p)
    if (cached[p]) candidates.push_back(p);
  out.pixels_cached = candidates.size();
  for (const CheckedPoints& k : kinds)
    for (const auto& c : k.caches) out.per_cache.push_back({c.name, 0.0, 0.0});
  if (candidates.empty() || options.pixels <= 0) return out;

  // The checked pixels: those that read a cache, in an order of all pixels drawn from pixel_seed
  // alone, from rank `skip` on (wrapping), so that passes whose caches cover nearly the same
  // pixels check nearly the same ones, or with skip the ones after the last pass's (a uniform
  // subset of those that read a cache either way).
  std::mt19937_64 pick(uint64_t(options.pixel_seed) * 0x9E3779B97F4A7C15ull + 0x29);
  std::vector<size_t> order(pixels);
  for (size_t p = 0; p < pixels; ++p) order[p] = p;
  const size_t n_cached = candidates.size(), m = std::min(n_cached, size_t(options.pixels));
  const size_t first = size_t(std::max(options.skip, 0)) % n_cached, wanted = std::min(first + m, n_cached);
  std::vector<size_t> ranked;  // the cached pixels in the order, as far as rank first + m (or all)
  for (size_t j = 0; j < pixels && ranked.size() < wanted; ++j) {
    std::swap(order[j], order[j + std::uniform_int_distribution<size_t>(0, pixels - 1 - j)(pick)]);
    if (cached[order[j]]) ranked.push_back(order[j]);
  }
  candidates.clear();
  for (size_t j = 0; j < m; ++j) candidates.push_back(ranked[(first + j) % n_cached]);
  std::sort(candidates.begin(), candidates.end());
  out.pixels_checked = m;
  std::mt19937_64 rng(uint64_t(options.seed) * 0xD1B54A32D192ED03ull + 0x29);

  // d[side][cache][slot]: each cache's one-point estimate of the checked pixel's error, per side.
  const size_t n_caches = out.per_cache.size();
  std::vector<std::vector<std::vector<vec3>>> d(2, std::vector<std::vector<vec3>>(n_caches, std::vector<vec3>(m, vec3(0.0f))));
  const double inv_spp = 1.0 / double(std::max(options.spp, 1));
  size_t first_cache = 0;
  for (size_t ki = 0; ki < kinds.size(); ++ki) {
    const CheckedPoints& k = kinds[ki];
    if (k.caches.empty()) continue;
    for (int side = 0; side < 2; ++side) {
      std::vector<Drawn> drawn;
      const int per_side = std::max(options.points, 1);
      for (size_t slot = 0; slot < m; ++slot)
        if (!by[ki].empty(candidates[slot]))
          for (int t = 0; t < per_side; ++t) {
            drawn.push_back(draw(k, by[ki], candidates[slot], slot, rng));
            drawn.back().inv_p /= double(per_side);
          }
      std::vector<size_t> at(drawn.size());
      for (size_t j = 0; j < drawn.size(); ++j) at[j] = drawn[j].point;
      for (size_t ci = 0; ci < k.caches.size(); ++ci) {
        if (at.empty()) continue;
        const std::vector<vec3> fresh = k.caches[ci].fresh(at, side_seed(options.seed, ki, ci, side));
        out.evaluations += at.size();
        const std::vector<vec3>& cached_value = *k.caches[ci].cached;
        for (size_t j = 0; j < drawn.size(); ++j) {
          const Drawn& x = drawn[j];
          const vec3 diff = cached_value[x.point] - fresh[j];
          d[side][first_cache + ci][x.slot] += k.weight[x.point] * diff * float(x.inv_p * inv_spp);
        }
      }
    }
    first_cache += k.caches.size();
  }

  // The products per checked pixel, in relMSE units, for every cache's sum and each alone.
  const double share = double(out.pixels_cached) / double(pixels);
  auto products = [&](size_t c0, size_t c1) {
    std::vector<double> q(m, 0.0);
    for (size_t slot = 0; slot < m; ++slot) {
      vec3 a(0.0f), b(0.0f);
      for (size_t c = c0; c < c1; ++c) {
        a += d[0][c][slot];
        b += d[1][c][slot];
      }
      const size_t p = candidates[slot];
      for (int ch = 0; ch < 3; ++ch) {
        const double v = image[3 * p + ch];
        q[slot] += double(a[ch]) * double(b[ch]) / (v * v + 1e-2) / 3.0;
      }
    }
    return scaled_mean(q, share);
  };
  out.pixels = std::vector<uint32_t>(candidates.begin(), candidates.end());
  for (int side = 0; side < 2; ++side) {
    out.side[side].assign(m, vec3(0.0f));
    for (size_t c = 0; c < n_caches; ++c)
      for (size_t slot = 0; slot < m; ++slot) out.side[side][slot] += d[side][c][slot];
  }
  const MeanAndError all = products(0, n_caches);
  out.raw = all.mean;
  out.estimate = std::max(all.mean, 0.0);
  out.stderr_ = all.stderr_;
  for (size_t c = 0; c < n_caches; ++c) {
    const MeanAndError one = products(c, c + 1);
    out.per_cache[c].estimate = std::max(one.mean, 0.0);
    out.per_cache[c].stderr_ = one.stderr_;
  }
  return out;
}

bool read_cache_check(const std::map<std::string, std::vector<float>>& images,
                      const std::map<std::string, double>& extra, CacheError& out) {
  const auto s1 = images.find("cache_check.side1"), s2 = images.find("cache_check.side2"),
             px = images.find("cache_check.pixels");
  const auto cached = extra.find("cache.check.pixels_cached");
  if (s1 == images.end() || s2 == images.end() || px == images.end() || cached == extra.end()) return false;
  out = CacheError();
  out.pixels_cached = size_t(cached->second);
  for (size_t p = 0; 3 * p + 2 < px->second.size(); ++p) {
    if (px->second[3 * p] == 0.0f) continue;
    out.pixels.push_back(uint32_t(p));
    out.side[0].push_back(vec3(s1->second[3 * p], s1->second[3 * p + 1], s1->second[3 * p + 2]));
    out.side[1].push_back(vec3(s2->second[3 * p], s2->second[3 * p + 1], s2->second[3 * p + 2]));
  }
  out.pixels_checked = out.pixels.size();
  return true;
}

void PooledCacheCheck::add(const CacheError& pass, size_t pixels) {
  if (pixels == 0) return;
  for (size_t j = 0; j < pass.pixels.size(); ++j) {
    single_pixel_.push_back(pass.pixels[j]);
    single_product_.push_back(pass.side[0][j] * pass.side[1][j]);
    looks_[pass.pixels[j]].push_back(0.5f * (pass.side[0][j] + pass.side[1][j]));
  }
  share_sum_ += double(pass.pixels_cached) / double(pixels);
  ++passes_;
}

size_t PooledCacheCheck::pixels_paired() const {
  size_t n = 0;
  for (const auto& [pixel, looks] : looks_) n += looks.size() >= 2 ? 1 : 0;
  return n;
}

PooledCacheCheck::Estimate PooledCacheCheck::estimate(const std::vector<float>& mean) const {
  Estimate out;
  if (passes_ == 0) return out;
  auto relative = [&mean](uint32_t pixel, const vec3& product) {
    double q = 0.0;
    for (int ch = 0; ch < 3; ++ch) {
      const double b = mean[3 * size_t(pixel) + ch];
      q += double(product[ch]) / (b * b + 1e-2) / 3.0;
    }
    return q;
  };
  std::vector<double> q;
  for (const auto& [pixel, looks] : looks_) {
    const size_t n = looks.size();
    if (n < 2) continue;
    // The mean over ordered pairs of passes j != l of e_j e_l: ((sum e)^2 - sum e^2) / (n (n - 1)).
    vec3 sum(0.0f), sum2(0.0f);
    for (const vec3& e : looks) {
      sum += e;
      sum2 += e * e;
    }
    q.push_back(relative(pixel, (sum * sum - sum2) * float(1.0 / double(n * (n - 1)))));
  }
  if (q.empty())
    for (size_t j = 0; j < single_pixel_.size(); ++j) q.push_back(relative(single_pixel_[j], single_product_[j]));
  const MeanAndError e = scaled_mean(q, share_sum_ / double(passes_));
  out.estimate = std::max(e.mean, 0.0);
  out.stderr_ = e.stderr_;
  return out;
}

int CheckSizing::new_pixels(const PooledCacheCheck& pooled, const PooledCacheCheck::Estimate& e, double estimate,
                            size_t pending, int least, double seconds_per_pixel, double check_s, double elapsed,
                            double next_pass_s, size_t cached_pixels) const {
  const double scale = kPrecision * estimate;
  // The standard error falls as 1 / sqrt(pixels paired), the pending ones counted as they will
  // be; before any pixel is paired, the stand-in's pixels say how it falls.
  const size_t paired = pooled.pixels_paired() > 0 ? pooled.pixels_paired() : pooled.pixels_checked();
  double want = least;
  if (scale > 0.0 && e.stderr_ > scale && paired > 0) {
    const double ratio = e.stderr_ / scale;
    want = std::max(want, std::max(double(paired) * ratio * ratio - double(paired) - double(pending), double(kLeast)));
  }
  if (want <= 0.0) return 0;
  // Each new pixel is checked twice: in the next pass and the one after.
  if (seconds_per_pixel > 0.0)
    want = std::min(want, ((kTimeShare * (elapsed + next_pass_s) - check_s) / seconds_per_pixel - double(pending)) / 2.0);
  want = std::min(want, double(cached_pixels));
  return want < kLeast ? 0 : int(want);
}

size_t PassCacheCheck::add_pass(const std::map<std::string, std::vector<float>>& images,
                                const std::map<std::string, double>& extra, size_t pixels, double seconds) {
  CacheError check;
  if (read_cache_check(images, extra, check)) {
    pooled_.add(check, pixels);
    seconds_ += seconds;
    cached_pixels_ = check.pixels_cached;
    if (check.pixels_checked > 0) seconds_per_pixel_ = seconds / double(check.pixels_checked);
  }
  batch_start_ += batch_size_;
  batch_size_ = new_pixels_;
  new_pixels_ = 0;
  return check.pixels_checked;
}

const PooledCacheCheck::Estimate& PassCacheCheck::estimate(const std::vector<float>& mean) {
  error_ = pooled_.estimate(mean);
  return error_;
}

double PassCacheCheck::plan_next(bool after_records_pass, double estimate, double elapsed, double next_pass_s) {
  const int least = after_records_pass ? int(std::min(first_batch_, size_t(1) << 24)) : 0;
  new_pixels_ = size_t(CheckSizing().new_pixels(pooled_, error_, estimate, batch_size_, least, seconds_per_pixel_,
                                                seconds_, elapsed, next_pass_s, cached_pixels_));
  return double(batch_size_ + new_pixels_) * seconds_per_pixel_;
}

}  // namespace vrc
