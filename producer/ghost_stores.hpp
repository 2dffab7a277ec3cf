// ghost_stores: how the ghost copies are stored (plain or streaming), and the tuner that
// picks the faster of the two from the step's own timing.
#pragma once

#include <cstdint>

namespace jamlines::producer {

/// How copy_ghosts() (pair_forces.hpp) writes a thread's ghost records for the other
/// threads. Both write the same bits, so the choice never changes a result. Which is faster
/// depends on how far apart the host has put the two cores, and on this VM that changes
/// within minutes: in a window with a 450-590 ns ping-pong a streamed block handed to the
/// other core cost 1/3 of plain stores; in one with a 170-260 ns ping-pong streaming made a
/// 2-thread step at a fixed box 1.1x slower (bench/step_from_checkpoint: 95-102 against
/// 87-92 us at (0.41, 0.3), 120-122 against 106 us at (0.73, 0.3), 66 against 58 us at
/// (0.15, 0.1)).
enum class GhostStores {
  Auto,       ///< GhostStoreTuner's choice, retried every few thousand steps
  Plain,      ///< ordinary stores: the lines stay in the writer's cache until read
  Streaming,  ///< non-temporal stores and a fence: the lines go past the writer's cache
};

/// Picks plain or streaming ghost stores from the times of the steps themselves: a trial
/// of kTrialBlocks blocks of kBlockSteps steps, the two kinds alternating block by block
/// (so that a drift of the host's speed falls on both), then the kind with the smaller mean
/// step time for kHoldSteps steps, then a new trial. Steps that rebuild the Verlet list are
/// left out of the means (their cost has nothing to do with the stores). The cost: half of
/// each trial's 128 steps run with the slower kind, 0.8 % of all steps.
class GhostStoreTuner {
 public:
  static constexpr int kBlockSteps = 16;
  static constexpr int kTrialBlocks = 8;  // even: as many blocks of each kind
  static constexpr std::int64_t kHoldSteps = 8192;

  /// The kind for the next step.
  GhostStores current() const { return current_; }
  /// After a step with the kind current() gave: its wall time (seconds) and whether it
  /// rebuilt the Verlet list.
  void record(double seconds, bool rebuilt);
  /// Trials completed, and how many of them chose streaming (for tests and diagnostics).
  std::int64_t trials() const { return trials_; }
  std::int64_t streaming_choices() const { return streaming_choices_; }

 private:
  GhostStores current_ = GhostStores::Streaming;
  bool trial_ = true;
  int block_ = 0;         // trial block in progress
  int block_step_ = 0;    // steps of it done
  std::int64_t held_ = 0;  // steps since the last choice
  double sum_[2] = {0.0, 0.0};  // [0] plain, [1] streaming: seconds of the counted steps
  std::int64_t count_[2] = {0, 0};
  std::int64_t trials_ = 0, streaming_choices_ = 0;
};

}  // namespace jamlines::producer
