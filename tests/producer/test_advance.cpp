// Dynamics::advance: many steps in one call (the next step's drift in each kick's pass)
// give the bits of as many calls of step().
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

DynamicsParams params() {
  DynamicsParams dp;
  dp.contact = make_contact_params(scene_of(800, 0.41, 0.3), {}, 50.0);
  dp.skin = 0.1;
  dp.near_shell = 0.02;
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
  const DynamicsParams dp = params();
  const int steps = 2300;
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

TEST(Advance, StopsAfterTheStepThatMovesAParticleTooFar) {
  const DynamicsParams dp = params();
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

TEST(Advance, ParticlesFlyFreelyAcrossRebuilds) {
  // No contacts and no background damping: every particle moves on x0 + v t (minimum
  // image, to round-off), keeping its velocity, through the list rebuilds. It fails if a
  // drift moves one particle's record with another's velocity, or if the state's
  // positions fall behind the records the drift writes.
  DynamicsParams dp = params();
  dp.gamma_b = 0.0;
  auto [p, box] = random_start(800, 0.41, 0.3, 0.004, 7, 0.1);
  // A lattice of 10^3 sites, far apart against the cutoff, and velocities so small that
  // no two particles come within it over the run.
  const int m = 10, steps = 2300;
  const double a = box.edge(0) / m;
  ASSERT_GT(0.5 * a, 2.0 * p.radius[0] + dp.skin);  // two particles close in by at most a / 2
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = a * (0.5 + static_cast<double>(i % m));
    p.y[i] = a * (0.5 + static_cast<double>((i / m) % m));
    p.z[i] = a * (0.5 + static_cast<double>(i / (m * m)));
    // Moves of up to ~a/4 over the run (the lists are rebuilt several times).
    const double v = 0.25 * a / (steps * dp.contact.dt);
    p.vx[i] = v * std::sin(1.0 + 0.7 * static_cast<double>(i));
    p.vy[i] = v * std::cos(2.0 + 1.3 * static_cast<double>(i));
    p.vz[i] = v * std::sin(3.0 + 0.9 * static_cast<double>(i));
  }
  Dynamics dyn(p, box, dp);
  const Dynamics::StepBox fixed{1.0, 1.0, 0.0};
  const std::vector<Dynamics::StepBox> boxes(64, fixed);
  for (int done = 0; done < steps;) {
    const int len = std::min(64, steps - done);
    StepReport rep;
    ASSERT_EQ(dyn.advance(boxes.data(), static_cast<std::size_t>(len), true, 1.0, rep),
              static_cast<std::size_t>(len));
    ASSERT_EQ(dyn.last_sums().contacts, 0u);
    done += len;
  }
  EXPECT_GE(dyn.list().builds(), 3);
  const double t = steps * dp.contact.dt;
  const Particles& q = dyn.particles();
  double worst = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_EQ(q.vx[i], p.vx[i]);
    ASSERT_EQ(q.vy[i], p.vy[i]);
    ASSERT_EQ(q.vz[i], p.vz[i]);
    const Vec3 d = box.minimum_image(
        {q.x[i] - (p.x[i] + p.vx[i] * t), q.y[i] - (p.y[i] + p.vy[i] * t), q.z[i] - (p.z[i] + p.vz[i] * t)});
    worst = std::max({worst, std::abs(d[0]), std::abs(d[1]), std::abs(d[2])});
  }
  EXPECT_LT(worst, 1e-9 * box.edge(0));
  // The state's positions are the pair loop's records.
  for (std::size_t k = 0; k < p.size(); ++k) ASSERT_EQ(dyn.particles().x[k], dyn.position_records()[k].v[0]);
}
