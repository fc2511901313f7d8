// pm's kernel-radius bias, estimated in the render that has it (issue 29). A fixed-radius density
// estimate L_r blurs the radiance over its ball and loses the light past a boundary: its error has
// a part every pass shares, E[L_r] - L, that the passes' spread cannot see.
//
// The gather reads each estimate on a ladder of radii a_j r (kLadder: sqrt 2, 1, 1/sqrt 2) from
// the same candidates, per photon half (even and odd photon paths) and per share of each pixel's
// camera rays (even and odd). Per pixel channel, the ladder's steps D1 = P(sqrt2 r) - P(r) and
// D2 = P(r) - P(r/sqrt2) of the pixel values P of each (rays, photons) quarter: the product of two
// quarters that share neither rays nor photons, (even, even) with (odd, odd) and (even, odd) with
// (odd, even), has the squared step's mean without its noise, E[D_A D_B] = E[D]^2. With the rays
// shared the product's mean would hold the rays' own spread of the step as well (at 32^2 on the
// bench scenes that term was below the estimates' scatter: cloud 7.5e-4 shared, 7.1e-4 split);
// with one ray per pixel they cannot be split, the photon halves pair on the same rays and that
// term stays.
//
// The bias at r is then a multiple of the outer step. If it grew as c r^p everywhere the multiple
// would be (rho / (1 - rho))^2 with rho = E[D2] / E[D1] = 2^(-p/2): 1 for smooth radiance (p = 2),
// 5.8 for p = 1. What pm's images show is the fringe: the ball reaching past a medium's boundary,
// the disc past a shadow's edge, a bias that is a profile of (distance / r), and the squared bias
// summed over it grows as r; for a ball across a plane and a disc across a straight edge the
// multiple is 10.0 and 9.4. kStepToBias = 7.5 lies between the pointwise 5.8 and the sharp
// boundary's 9.4-10 (within 1.35x of both); it reads smooth-radiance bias, small wherever the
// fringe is not, up to 7.5x high. rho itself is measured (the ratio of D1_A D2_B to D1_A D1_B) and
// reported, but one pass's rho swings from 0.35 to 0.8 with the photon noise (factor 0.1 to 16): a
// diagnostic, not the factor; a progressive render pools the steps over its passes and takes the
// factor from the pooled rho (render/pass_kernel_bias.h).
#pragma once
#include <cstddef>
#include <vector>
#include "math/vec3.h"

namespace vrc {

// Radii of the ladder over the estimate's radius r: the estimate's own is kLadder[kOwnRung].
constexpr int kRungs = 3;
constexpr float kLadder[kRungs] = {1.41421356f, 1.0f, 0.70710678f};
constexpr int kOwnRung = 1;

// One query's photon sums (phase-weighted power) per photon half and rung; rungs are nested balls.
struct LadderSums {
  vec3 sum[2][kRungs];
  // The estimate at the own radius from every photon.
  vec3 own() const { return sum[0][kOwnRung] + sum[1][kOwnRung]; }
};

// Per-pixel ladder steps of each half, summed over a pixel's queries, and the image's bias from them.
class KernelBias {
 public:
  // `spp`: camera rays per pixel.
  KernelBias(size_t pixels, int spp);
  // A query of `pixel` from its camera ray `sample`, with weight w (per channel, over the pixel's
  // rays already), whose sums at rung j are divided by volume[j] (the ball's or disc's measure).
  void add(size_t pixel, int sample, const vec3& w, const LadderSums& s, const double volume[kRungs]);

  struct Estimate {
    double bias = 0;        // relMSE units, >= 0: mean over pixel channels of B^2 / (b^2 + 1e-2)
    double stderr_ = 0;     // its standard error, from the spread of kBands bands of pixel rows
    double outer_step = 0;  // mean of D1_A D1_B / (b^2 + 1e-2) (may be < 0: noise)
    double cross_step = 0;  // mean of D1_A D2_B (both pairings) / (b^2 + 1e-2)
    double inner_step = 0;  // mean of D2_A D2_B / (b^2 + 1e-2)
    double rho = 0;         // cross_step / outer_step (0 where outer_step <= 0): the measured slope
  };
  // The estimate for the image `rgb` (the b of the weights).
  Estimate estimate(const std::vector<float>& rgb) const;
  // Per pixel channel, for pooling over passes (render/pass_kernel_bias.h): the pass's outer step D1
  // from all its rays and photons, and the mean product of its independent quarters' D1 (E[D1]^2
  // without the noise, before the b weight).
  std::vector<float> outer_step() const { return step(0); }
  std::vector<float> inner_step() const { return step(1); }  // D2, the same way
  std::vector<float> outer_step_product() const;

  static constexpr double kStepToBias = 7.5;
  // The standard error comes from contiguous bands of pixels (row-major): neighbouring pixels share
  // photons, so single pixels' spread would understate it (4x on camera_in_fog at 32^2).
  static constexpr int kBands = 16;
  // The standard error of the mean of `values` (per pixel channel, row-major) from the spread of
  // kBands bands' means, each weighed by its share of the channels; 0 with fewer than 2 bands.
  static double band_standard_error(const std::vector<double>& values);

 private:
  // A quarter's estimate from its share of the rays and photons: scale_[ray share] times its sums
  // (2 for the photon half, spp over the share's rays).
  struct Pair {
    int ray_a, photon_a, ray_b, photon_b;
  };
  // The independent pairs of quarters: with the rays split, (even rays, even photons) with (odd
  // rays, odd photons) and (even, odd) with (odd, even); else the two photon halves on all rays.
  static constexpr Pair kSplit[2] = {{0, 0, 1, 1}, {0, 1, 1, 0}};
  static constexpr Pair kShared[1] = {{0, 0, 0, 1}};
  std::vector<float> step(int s) const;  // the pass's step s (0: D1, 1: D2) per pixel channel
  const Pair* pairs() const { return rays_ == 2 ? kSplit : kShared; }
  int pair_count() const { return rays_ == 2 ? 2 : 1; }
  int rays_;  // ray shares: 2, or 1 with one ray per pixel
  double scale_[2];
  // step_[ray share][photon half][s]: the quarter's pixel step s (0: D1, 1: D2), 3 channels per
  // pixel (float: 96 bytes a pixel in all).
  std::vector<float> step_[2][2][2];
};

}  // namespace vrc
