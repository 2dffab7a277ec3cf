// The ghost copies' store kinds (ghost_stores.hpp): the same trajectory to the bit with
// plain, streaming and tuned stores, and the tuner's choice from the step times.

#include <gtest/gtest.h>

#include "producer/ghost_stores.hpp"
#include "producer_test_util.hpp"

using namespace jamlines;
using namespace jamlines::producer;
using namespace jamlines::producer::testing;

namespace {

/// N = 800 at phi = 0.6 on 2 threads (so that the domains read each other's ghosts),
/// compressed a little every step (list rebuilds, near-list builds), then its state.
Particles run(GhostStores stores, int steps, std::int64_t* trials = nullptr) {
  auto [p, box] = random_start(800, 0.41, 0.3, 0.6, 5, 0.3);
  DynamicsParams dp;
  dp.contact = make_contact_params(scene_of(800, 0.41, 0.3), {}, 50.0);
  dp.skin = 0.1;
  dp.near_shell = 0.02;
  dp.threads = 2;
  dp.ghost_stores = stores;
  Dynamics d(std::move(p), box, dp);
  double scale = 1.0;
  for (int k = 0; k < steps; ++k) {
    const double next = scale * (1.0 - 2e-6);
    d.step(next, 0.5 * (scale + next), -2e-6 / dp.contact.dt);
    scale = next;
  }
  if (trials) *trials = d.ghost_tuner().trials();
  return d.particles();
}

}  // namespace

TEST(GhostStores, PlainStreamingAndTunedGiveTheSameTrajectory) {
  // Enough steps for the tuner to finish a trial, which alternates the two kinds block by
  // block: the tuned run mixes them whatever it picks, and must give the same bits.
  const int steps = 2 * GhostStoreTuner::kBlockSteps * GhostStoreTuner::kTrialBlocks + 300;
  std::int64_t trials = 0;
  const Particles a = run(GhostStores::Plain, steps);
  const Particles b = run(GhostStores::Streaming, steps);
  const Particles c = run(GhostStores::Auto, steps, &trials);
  EXPECT_GE(trials, 1);  // the tuner did decide in this run
  for (const auto* q : {&b, &c}) {
    EXPECT_TRUE(same_bits(a.x, q->x) && same_bits(a.y, q->y) && same_bits(a.z, q->z));
    EXPECT_TRUE(same_bits(a.vx, q->vx) && same_bits(a.vy, q->vy) && same_bits(a.vz, q->vz));
    EXPECT_TRUE(same_bits(a.fx, q->fx) && same_bits(a.fy, q->fy) && same_bits(a.fz, q->fz));
  }
  // The run moved: the comparison is not of the start against itself.
  auto [p0, box0] = random_start(800, 0.41, 0.3, 0.6, 5, 0.3);
  (void)box0;
  EXPECT_FALSE(same_bits(a.vx, p0.vx));
}

namespace {
/// Feeds one trial to the tuner: `plain` and `streaming` seconds per step; in the plain
/// blocks every `rebuild_every`-th step a rebuild of 1 ms (0: none). Returns the kind chosen.
GhostStores trial(GhostStoreTuner& t, double plain, double streaming, int rebuild_every = 0) {
  const int steps = GhostStoreTuner::kBlockSteps * GhostStoreTuner::kTrialBlocks;
  for (int k = 1; k <= steps; ++k) {
    const bool is_plain = t.current() == GhostStores::Plain;
    const bool rebuilt = is_plain && rebuild_every > 0 && k % rebuild_every == 0;
    t.record(rebuilt ? 1e-3 : (is_plain ? plain : streaming), rebuilt);
  }
  return t.current();
}
}  // namespace

TEST(GhostStores, TunerPicksTheFasterKindAndRetries) {
  GhostStoreTuner t;
  EXPECT_EQ(t.current(), GhostStores::Streaming);  // the trial starts with streaming
  EXPECT_EQ(trial(t, 90e-6, 100e-6), GhostStores::Plain);
  EXPECT_EQ(t.trials(), 1);
  EXPECT_EQ(t.streaming_choices(), 0);
  // Held for kHoldSteps, whatever the times do meanwhile.
  for (std::int64_t k = 0; k + 1 < GhostStoreTuner::kHoldSteps; ++k) {
    t.record(1.0, false);
    ASSERT_EQ(t.current(), GhostStores::Plain) << k;
  }
  t.record(1.0, false);  // the last held step: a new trial begins
  EXPECT_EQ(t.current(), GhostStores::Streaming);
  // The host has moved the cores: streaming is now the faster.
  EXPECT_EQ(trial(t, 100e-6, 60e-6), GhostStores::Streaming);
  EXPECT_EQ(t.trials(), 2);
  EXPECT_EQ(t.streaming_choices(), 1);
}

TEST(GhostStores, TunerLeavesRebuildStepsOut) {
  // Rebuilds (1 ms) in the faster kind's blocks only: counted, they would swamp its 10 us
  // advantage and the tuner would pick the slower kind.
  for (int every : {3, 7, 15}) {
    GhostStoreTuner t;
    for (std::int64_t k = 0; k < 3; ++k) {
      const GhostStores chosen = trial(t, 90e-6, 100e-6, every);
      EXPECT_EQ(chosen, GhostStores::Plain) << "rebuild every " << every;
      for (std::int64_t h = 0; h < GhostStoreTuner::kHoldSteps; ++h) t.record(1.0, false);
    }
  }
}
