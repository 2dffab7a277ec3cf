// Hard cases of the protocol run without NaN or lost particles: delta = 0.15 to phi =
// 0.95, one species only (X_S = 0, X_S = 1), a single small particle, and the random start
// at phi_ini = 0.3 for many seeds (whose overlaps are as large as the particles).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "producer/protocol.hpp"
#include "producer/run.hpp"
#include "producer_test_util.hpp"

using namespace jamlines::producer;
using namespace jamlines::producer::testing;
using jamlines::Box;
using jamlines::Phase;
using jamlines::Vec3;

namespace {

struct Outcome {
  double max_disp_over_skin = 0.0;  // largest single-step displacement / skin
  double phi_end = 0.0;
  double pressure_max = 0.0;
  std::int64_t steps = 0;
};

/// Runs `scene` through the protocol (random start, compression, relaxation, cosine
/// cycle) with durations times `time_scale`, checking after every step that every
/// coordinate is finite and inside the box. Stops after `max_steps` if > 0.
Outcome run_protocol(const Scene& scene, ProtocolParams pp, std::uint64_t seed, std::int64_t max_steps = 0) {
  const ContactModel::Params cp = make_contact_params(scene, {}, 50.0);
  const Protocol pr(pp, scene, cp.dt);
  Particles p = Particles::of_scene(scene);
  Random rng(seed);
  PlacementParams pl;
  pl.phi_ini = pr.params().phi_ini;
  const Box box = place_randomly(p, pl, rng);
  DynamicsParams dp;
  dp.contact = cp;
  dp.gamma_b = 0.0136;
  // jamlines-produce's defaults: the skin and the near list's shell (RunOptions).
  const double unit = scene.n_small > 0 ? 2.0 * scene.r_small : 1.0;
  dp.skin = RunOptions{}.skin * unit;
  dp.near_shell = RunOptions{}.near_shell * unit;
  Dynamics d(std::move(p), box, dp);
  Outcome o;
  const std::int64_t total = max_steps > 0 ? std::min(max_steps, pr.total_steps()) : pr.total_steps();
  for (std::int64_t k = 1; k <= total; ++k) {
    const double kd = static_cast<double>(k);
    const StepReport r = d.step(pr.scale(kd), pr.scale(kd - 0.5), pr.rate(kd));
    EXPECT_TRUE(std::isfinite(r.max_step_displacement)) << "step " << k;
    if (!std::isfinite(r.max_step_displacement)) return o;
    o.max_disp_over_skin = std::max(o.max_disp_over_skin, r.max_step_displacement / dp.skin);
    if (k % 200 == 0 || k == total) {
      const auto& q = d.particles();
      const Vec3& e = d.box().edges();
      for (std::size_t i = 0; i < q.size(); ++i)
        if (!(q.x[i] >= 0.0 && q.x[i] < e[0] && q.y[i] >= 0.0 && q.y[i] < e[1] && q.z[i] >= 0.0 && q.z[i] < e[2] &&
              std::isfinite(q.vx[i] + q.vy[i] + q.vz[i]))) {
          ADD_FAILURE() << "particle " << i << " lost at step " << k;
          return o;
        }
    }
  }
  o.steps = total;
  o.phi_end = pr.phi_at(static_cast<double>(total));
  return o;
}

ProtocolParams quick(double time_scale) {
  ProtocolParams pp;
  pp.time_scale = time_scale;
  return pp;
}

}  // namespace

TEST(HardCases, SmallSizeRatioCompressedTo095) {
  // delta = 0.15: defaults (0.70, 0.95). At X_S = 0.1, 800 particles hold 24 large ones,
  // enough for a box edge at phi = 0.95 (2.45) above twice the large-large cutoff.
  const Scene scene = scene_of(800, 0.15, 0.1);
  ProtocolParams pp = quick(0.002);
  pp.period = 12000.0;
  const Protocol pr(pp, scene, make_contact_params(scene, {}, 50.0).dt);
  // Stop at the turning point phimax = 0.95.
  const Outcome o = run_protocol(scene, pp, 1, pr.end(Phase::Loading));
  EXPECT_NEAR(o.phi_end, 0.95, 1e-9);
  EXPECT_LT(o.max_disp_over_skin, 1.0);
}

TEST(HardCases, OneSpeciesOnly) {
  for (double xs : {0.0, 1.0}) {
    const Scene scene = scene_of(xs == 0.0 ? 300 : 400, 0.41, xs);
    const Outcome o = run_protocol(scene, quick(0.002), 2);
    EXPECT_GT(o.steps, 0) << "X_S = " << xs;
    EXPECT_NEAR(o.phi_end, 0.60, 1e-6) << "X_S = " << xs;
    EXPECT_LT(o.max_disp_over_skin, 1.0) << "X_S = " << xs;
  }
}

TEST(HardCases, SingleSmallParticleAndSingleLargeParticle) {
  // One small particle among large ones (dt from LS contacts), one large among small.
  Scene one_small = scene_of(300, 0.41, 0.0);
  one_small.n_large = 299;
  one_small.n_small = 1;
  EXPECT_EQ(make_contact_params(one_small, {}, 50.0).fastest, PairType::LS);
  Outcome o = run_protocol(one_small, quick(0.002), 3);
  EXPECT_GT(o.steps, 0);
  EXPECT_LT(o.max_disp_over_skin, 1.0);
  Scene one_large = scene_of(800, 0.41, 1.0);
  one_large.n_large = 1;
  one_large.n_small = 799;
  o = run_protocol(one_large, quick(0.001), 4);
  EXPECT_GT(o.steps, 0);
  EXPECT_LT(o.max_disp_over_skin, 1.0);
}

class RandomStart : public ::testing::TestWithParam<double> {};

TEST_P(RandomStart, ManySeedsStayFiniteAndInTheBox) {
  // The first 800 steps after the random placement at phi_ini = 0.3: overlaps up to whole
  // diameters (a small particle may sit inside a large one) are pushed apart and damped.
  const double delta = GetParam();
  const Scene scene = scene_of(delta < 0.3 ? 700 : 300, delta, 0.3);
  double worst = 0.0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const Outcome o = run_protocol(scene, ProtocolParams{}, seed, 800);
    EXPECT_EQ(o.steps, 800) << "seed " << seed;
    worst = std::max(worst, o.max_disp_over_skin);
  }
  // The instability test of the driver (a step longer than the skin) must not fire.
  EXPECT_LT(worst, 1.0);
  RecordProperty("worst_step_over_skin", std::to_string(worst));
}

INSTANTIATE_TEST_SUITE_P(SizeRatios, RandomStart, ::testing::Values(0.15, 0.41, 0.73, 1.0));
