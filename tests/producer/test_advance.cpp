// Dynamics::advance: many steps in one call (with threads > 1, one parallel region between
// list builds, the threads meeting once a step) give the bits of as many calls of step().
#include <algorithm>
#include <cstring>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "producer_test_util.hpp"

using namespace jamlines;
using namespace jamlines::producer;
using namespace jamlines::producer::testing;

namespace {

DynamicsParams params(int threads) {
  DynamicsParams dp;
  dp.contact = make_contact_params(scene_of(800, 0.41, 0.3), {}, 50.0);
  dp.skin = 0.1;
  dp.near_shell = 0.02;
  dp.threads = threads;
  return dp;
}

/// The boxes of a compression by 2e-6 in scale per step from scale 1.
std::vector<Dynamics::StepBox> compression(int steps, double dt) {
  std::vector<Dynamics::StepBox> b;
  double scale = 1.0;
  for (int k = 0; k < steps; ++k) {
    const double next = scale * (1.0 - 2e-6);
    b.push_back({next, 0.5 * (scale + next), -2e-6 / dt});
    scale = next;
  }
  return b;
}

}  // namespace

TEST(Advance, ManyStepsInOneCallGiveTheBitsOfOneCallEach) {
  for (int threads : {1, 2, 3}) {
    SCOPED_TRACE(::testing::Message() << threads << " threads");
    const DynamicsParams dp = params(threads);
    const int steps = 2300;  // past the repartition at step 2000
    const std::vector<Dynamics::StepBox> boxes = compression(steps, dp.contact.dt);
    auto [p0, box] = random_start(800, 0.41, 0.3, 0.6, 5, 0.3);
    Dynamics a(p0, box, dp), b(p0, box, dp);
    for (int k = 0; k < steps; ++k) a.step(boxes[k].scale_new, boxes[k].scale_mid, boxes[k].rate_new, k + 1 == steps);
    // Calls of uneven lengths (1 to 150 steps), each observing its last step.
    std::size_t done = 0, call = 0, calls = 0;
    while (done < boxes.size()) {
      const std::size_t len = std::min<std::size_t>(boxes.size() - done, 1 + (call++ * 37) % 150);
      StepReport rep;
      const std::size_t made = b.advance(boxes.data() + done, len, true, std::numeric_limits<double>::infinity(), rep);
      ASSERT_EQ(made, len);
      ASSERT_TRUE(rep.max_step_displacement >= 0.0);
      done += made;
      ++calls;
    }
    EXPECT_GT(a.list().builds(), 5);
    EXPECT_EQ(a.list().builds(), b.list().builds());
    EXPECT_EQ(a.near_builds(), b.near_builds());
    EXPECT_EQ(a.steps(), b.steps());
    const Particles& pa = a.particles();
    const Particles& pb = b.particles();
    EXPECT_TRUE(same_bits(pa.x, pb.x) && same_bits(pa.y, pb.y) && same_bits(pa.z, pb.z));
    EXPECT_TRUE(same_bits(pa.vx, pb.vx) && same_bits(pa.vy, pb.vy) && same_bits(pa.vz, pb.vz));
    EXPECT_TRUE(same_bits(pa.fx, pb.fx) && same_bits(pa.fy, pb.fy) && same_bits(pa.fz, pb.fz));
    EXPECT_EQ(std::memcmp(&a.last_sums(), &b.last_sums(), sizeof(ContactSums)), 0);
    EXPECT_EQ(a.last_kinetic_energy(), b.last_kinetic_energy());
    EXPECT_GT(calls, 20u);
  }
}

TEST(Advance, StopsAfterTheStepThatMovesAParticleTooFar) {
  for (int threads : {1, 2}) {
    SCOPED_TRACE(::testing::Message() << threads << " threads");
    const DynamicsParams dp = params(threads);
    const std::vector<Dynamics::StepBox> boxes = compression(50, dp.contact.dt);
    auto [p0, box] = random_start(800, 0.41, 0.3, 0.6, 5, 0.3);
    Dynamics a(p0, box, dp), b(p0, box, dp);
    StepReport ra, rb;
    ASSERT_EQ(a.advance(boxes.data(), boxes.size(), false, std::numeric_limits<double>::infinity(), ra), 50u);
    // Every step moves some particle by more than 0: the call stops after the first one,
    // which equals step()'s.
    ASSERT_EQ(b.advance(boxes.data(), boxes.size(), false, 0.0, rb), 1u);
    Dynamics c(p0, box, dp);
    const StepReport rc = c.step(boxes[0].scale_new, boxes[0].scale_mid, boxes[0].rate_new);
    EXPECT_EQ(rb.max_step_displacement, rc.max_step_displacement);
    EXPECT_GT(rb.max_step_displacement, 0.0);
    EXPECT_EQ(b.steps(), 1);
    EXPECT_TRUE(same_bits(b.particles().x, c.particles().x) && same_bits(b.particles().vx, c.particles().vx));
  }
}
