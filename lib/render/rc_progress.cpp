#include "render/rc_progress.h"

#include <algorithm>
#include "core/error.h"
#include "render/wave_scheduler.h"

namespace vrc {

// Records a cache is guessed to make before its waves say more.
constexpr double kGuessedRecords = 1024.0;

RcProgress::RcProgress(const ProgressFn& report_to, double surface_paths)
    : report_to_(report_to), surface_paths_(surface_paths), left_(1, surface_paths), done_(1, 0.0), filled_(1, 0) {}

void RcProgress::surface(double share) {
  surface_done_ = share * surface_paths_;
  report();
}

void RcProgress::caches(const std::vector<double>& samples_per_record) {
  per_record_ = samples_per_record;
  left_.assign(per_record_.size(), 0.0);
  done_.assign(per_record_.size(), 0.0);
  filled_.assign(per_record_.size(), 0);
  for (size_t c = 0; c < per_record_.size(); ++c) left_[c] = kGuessedRecords * per_record_[c];
  running_ = 0;
  report();
}

void RcProgress::wave(size_t records, int launch) {
  const WaveOptions defaults;
  const size_t full = std::min(defaults.max_wave, defaults.first_wave << std::min(launch, 20));
  done_[running_] += double(records) * per_record_[running_];
  left_[running_] = std::max(kGuessedRecords * per_record_[running_] - done_[running_],
                             (records >= full ? 2.0 : 0.5) * double(records) * per_record_[running_]);
  report();
}

void RcProgress::cache_filled() {
  filled_[running_++] = 1;
  report();
}

void RcProgress::report() {
  double total = surface_paths_, done = surface_done_;
  for (size_t c = 0; c < left_.size(); ++c) {
    total += done_[c] + (filled_[c] ? 0.0 : left_[c]);
    done += done_[c];
  }
  reported_ = std::max(reported_, std::min(0.99, done / total));
  if (report_to_ && !report_to_(reported_)) fail(VRC_ERROR_CANCELLED, "render cancelled by the progress callback");
}

void RcProgress::finish() const {
  if (report_to_) report_to_(1.0);
}

}  // namespace vrc
