// checkpoint_timer: the wall clock between a driver's checkpoints (--checkpoint-interval)
// and of its session (the run time a checkpoint records).
#pragma once

#include <chrono>

namespace jamlines::producer {

class CheckpointTimer {
 public:
  using clock = std::chrono::steady_clock;
  /// `interval`: wall-clock seconds between checkpoints; `seconds_before`: the run time of
  /// the sessions before this one.
  explicit CheckpointTimer(double interval, double seconds_before = 0.0)
      : interval_(interval), before_(seconds_before) {}
  /// The interval has passed since the last checkpoint (or the session's start).
  bool due() const { return std::chrono::duration<double>(clock::now() - last_).count() >= interval_; }
  /// A checkpoint was written: the next interval starts now.
  void written() { last_ = clock::now(); }
  /// Run time of all sessions so far, this one included.
  double run_seconds() const { return before_ + std::chrono::duration<double>(clock::now() - start_).count(); }

 private:
  double interval_, before_;
  clock::time_point start_ = clock::now(), last_ = start_;
};

}  // namespace jamlines::producer
