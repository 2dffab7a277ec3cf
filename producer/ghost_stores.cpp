// ghost_stores: the tuner of the ghost copies' store kind (ghost_stores.hpp).
#include "producer/ghost_stores.hpp"

namespace jamlines::producer {

void GhostStoreTuner::record(double seconds, bool rebuilt) {
  if (!trial_) {
    if (++held_ >= kHoldSteps) {  // a new trial: the host may have moved the cores
      trial_ = true;
      block_ = block_step_ = 0;
      sum_[0] = sum_[1] = 0.0;
      count_[0] = count_[1] = 0;
      current_ = GhostStores::Streaming;
    }
    return;
  }
  const int k = current_ == GhostStores::Streaming ? 1 : 0;
  if (!rebuilt && seconds >= 0.0) sum_[k] += seconds, ++count_[k];
  if (++block_step_ < kBlockSteps) return;
  block_step_ = 0;
  if (++block_ < kTrialBlocks) {  // alternate: streaming, plain, streaming, ...
    current_ = block_ % 2 == 0 ? GhostStores::Streaming : GhostStores::Plain;
    return;
  }
  // The smaller mean; streaming (the kind used before the tuner) when either kind had no
  // counted step (every one of its steps rebuilt).
  const bool both = count_[0] > 0 && count_[1] > 0;
  const bool streaming = !both || sum_[1] / static_cast<double>(count_[1]) <= sum_[0] / static_cast<double>(count_[0]);
  current_ = streaming ? GhostStores::Streaming : GhostStores::Plain;
  ++trials_;
  streaming_choices_ += streaming ? 1 : 0;
  trial_ = false;
  held_ = 0;
}

}  // namespace jamlines::producer
