// The progress of an rc render (render/radiance_cache.cpp), counted in paths, the unit every stage
// costs about the same in (examples/scenes/fog.json: 2.8 us a surface-term path, 3.1 us a
// surface-record path): the surface term's pixels x surface_spp, then each cache's records x their
// samples. A cache's records are known only when its waves end: the records still to come are
// guessed at 1,024 (a first wave of 512 and a second of 1,024) less those made, or after each wave at
// twice it if it was full (waves double while misses abound), else at half of it (the gaps are
// closing), whichever is more; until the caches are known (after the camera pass) they are guessed
// to cost as much as the surface term. Never moves back; throws VRC_ERROR_CANCELLED when the
// caller's function asks to stop.
#pragma once
#include <cstddef>
#include <vector>
#include "render/renderer.h"

namespace vrc {

class RcProgress {
 public:
  RcProgress(const ProgressFn& report_to, double surface_paths);
  bool reporting() const { return bool(report_to_); }
  // The surface term has done this share of its paths.
  void surface(double share);
  // The caches that run, in order, by the samples each of their records takes.
  void caches(const std::vector<double>& samples_per_record);
  // Wave `launch` of the running cache made `records` records.
  void wave(size_t records, int launch);
  // The running cache is filled (what it made is its cost); the next one runs.
  void cache_filled();
  void report();
  void finish() const;

 private:
  const ProgressFn& report_to_;
  double surface_paths_, surface_done_ = 0.0, reported_ = 0.0;
  std::vector<double> per_record_, left_, done_;  // paths, per cache
  std::vector<char> filled_;
  size_t running_ = 0;
};

}  // namespace vrc
