// protocol: phase schedule, the cosine law L(t) (paper eq. 1), frame targets, defaults and
// the errors naming each flag.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "producer/protocol.hpp"
#include "producer_test_util.hpp"

using namespace jamlines::producer;
using namespace jamlines::producer::testing;
using jamlines::Phase;

namespace {
const double kDt = 0.01;
}

TEST(Protocol, PhasesInOrderWithTheirDurations) {
  ProtocolParams pp;
  pp.time_scale = 0.01;  // 1, 10, 10, 120 time units
  const Protocol pr(pp, scene_of(500, 0.41, 0.3), kDt);
  EXPECT_EQ(pr.end(Phase::Initial), 100);
  EXPECT_EQ(pr.end(Phase::Compression), 1100);
  EXPECT_EQ(pr.end(Phase::Relaxation), 2100);
  EXPECT_EQ(pr.end(Phase::Loading), 8100);
  EXPECT_EQ(pr.end(Phase::Unloading), 14100);
  EXPECT_EQ(pr.total_steps(), 14100);
  EXPECT_EQ(pr.phase_of(0), Phase::Initial);
  EXPECT_EQ(pr.phase_of(100), Phase::Initial);
  EXPECT_EQ(pr.phase_of(101), Phase::Compression);
  EXPECT_EQ(pr.phase_of(8100), Phase::Loading);
  EXPECT_EQ(pr.phase_of(8101), Phase::Unloading);
  EXPECT_EQ(pr.trace_every(), 2);  // 2 time units * 0.01 / dt
}

TEST(Protocol, VolumeFractionFollowsTheCosineLaw) {
  ProtocolParams pp;
  pp.time_scale = 0.01;
  const Protocol pr(pp, scene_of(500, 0.41, 0.3), kDt);
  const double phi0 = 0.60, phim = 0.82;
  EXPECT_DOUBLE_EQ(pr.phi_at(0), 0.3);
  EXPECT_NEAR(pr.phi_at(1100), phi0, 1e-14);
  EXPECT_NEAR(pr.phi_at(1600), phi0, 1e-14);
  EXPECT_NEAR(pr.phi_at(8100), phim, 1e-14);
  EXPECT_NEAR(pr.phi_at(14100), phi0, 1e-14);
  // eq. (1): L(t) = L_f + (L_0 - L_f)/2 (1 + cos(2 pi (t - t0) / T)), at a quarter period.
  const double l0 = std::cbrt(0.3 / phi0), lf = std::cbrt(0.3 / phim);
  const double t0 = 2100, T = 12000;
  for (double k : {2100.0 + T / 8, 2100.0 + T / 4, 2100.0 + 0.7 * T})
    EXPECT_NEAR(pr.scale(k), lf + 0.5 * (l0 - lf) * (1.0 + std::cos(2.0 * std::numbers::pi * (k - t0) / T)), 1e-15);
  // The scale is continuous and smooth at the phase boundaries; the rate is L'/L.
  for (double k : {100.0, 1100.0, 2100.0, 8100.0, 14100.0}) {
    EXPECT_NEAR(pr.scale(k - 1e-6), pr.scale(k + 1e-6), 1e-9) << k;
    EXPECT_NEAR(pr.rate(k), 0.0, 1e-12) << k;
  }
  for (double k : {600.0, 3000.0, 9000.0}) {
    const double h = 0.5;
    const double numeric = (pr.scale(k + h) - pr.scale(k - h)) / (2 * h * kDt) / pr.scale(k);
    EXPECT_NEAR(pr.rate(k), numeric, 1e-6 * std::abs(numeric)) << k;
  }
  EXPECT_LT(pr.rate(3000), 0.0);  // loading compresses
  EXPECT_GT(pr.rate(9000), 0.0);
}

TEST(Protocol, AFastLoadingKeepsTheUnloadingHalfCycle) {
  ProtocolParams pp;
  pp.time_scale = 0.01;
  pp.loading_fraction = 0.25;
  const Protocol pr(pp, scene_of(500, 0.41, 0.3), kDt);
  ProtocolParams sym = pp;
  sym.loading_fraction = 1.0;
  const Protocol ps(sym, scene_of(500, 0.41, 0.3), kDt);
  EXPECT_EQ(pr.end(Phase::Loading) - pr.begin(Phase::Loading), 1500);  // a quarter of T/2 = 6000 steps
  EXPECT_EQ(pr.end(Phase::Unloading) - pr.begin(Phase::Unloading), 6000);
  EXPECT_NEAR(pr.phi_at(static_cast<double>(pr.end(Phase::Loading))), 0.82, 1e-14);
  EXPECT_NEAR(pr.phi_at(static_cast<double>(pr.total_steps())), 0.60, 1e-14);
  // Each half is the paper's half cosine on its own clock: loading 4x faster, unloading
  // as in the symmetric cycle, step for step from its start.
  const double l0 = pr.begin(Phase::Loading), s0 = ps.begin(Phase::Loading);
  for (double u : {0.1, 0.5, 0.9}) {
    EXPECT_NEAR(pr.scale(l0 + u * 1500), ps.scale(s0 + u * 6000), 1e-14) << u;
    EXPECT_NEAR(pr.rate(l0 + u * 1500), 4.0 * ps.rate(s0 + u * 6000), 1e-12) << u;
    EXPECT_NEAR(pr.scale(l0 + 1500 + u * 6000), ps.scale(s0 + 6000 + u * 6000), 1e-14) << u;
    EXPECT_NEAR(pr.rate(l0 + 1500 + u * 6000), ps.rate(s0 + 6000 + u * 6000), 1e-12) << u;
  }
  // Continuous and at rest at the turning point; the frames of both branches are there.
  const double turn = static_cast<double>(pr.end(Phase::Loading));
  EXPECT_NEAR(pr.scale(turn - 1e-6), pr.scale(turn + 1e-6), 1e-9);
  EXPECT_NEAR(pr.rate(turn), 0.0, 1e-12);
  EXPECT_EQ(pr.frame_targets(), ps.frame_targets());
}

TEST(Protocol, FramesEveryDphiOnBothBranchesAndAtPhaseEnds) {
  ProtocolParams pp;
  pp.time_scale = 0.01;
  pp.dphi = 0.01;
  const Protocol pr(pp, scene_of(500, 0.41, 0.3), kDt);
  EXPECT_EQ(pr.frame_targets(), 21);  // 0.61 .. 0.81
  int loading = 0, unloading = 0, ends = 0;
  for (std::int64_t k = 0; k <= pr.total_steps(); ++k) {
    if (!pr.writes_frame(k)) continue;
    const Phase ph = pr.phase_of(k);
    const bool end = k == pr.end(ph);
    ends += end ? 1 : 0;
    if (end) continue;
    ASSERT_TRUE(ph == Phase::Loading || ph == Phase::Unloading) << k;
    const double phi = pr.phi_at(static_cast<double>(k)), before = pr.phi_at(static_cast<double>(k - 1));
    // The frame is the first step at or past its target.
    if (ph == Phase::Loading) {
      const double target = 0.60 + 0.01 * static_cast<double>(++loading);
      EXPECT_GE(phi, target - 1e-15);
      EXPECT_LT(before, target);
    } else {
      const double target = 0.82 - 0.01 * static_cast<double>(++unloading);
      EXPECT_LE(phi, target + 1e-15);
      EXPECT_GT(before, target);
    }
  }
  EXPECT_EQ(loading, 21);
  EXPECT_EQ(unloading, 21);
  EXPECT_EQ(ends, 5);
}

TEST(Protocol, TimeScaleShortensEveryPhase) {
  ProtocolParams a, b;
  a.time_scale = 0.02;
  b.time_scale = 0.01;
  const Scene s = scene_of(500, 0.41, 0.3);
  const Protocol pa(a, s, kDt), pb(b, s, kDt);
  for (Phase ph : {Phase::Initial, Phase::Compression, Phase::Relaxation, Phase::Loading, Phase::Unloading})
    EXPECT_EQ(pa.end(ph), 2 * pb.end(ph));
  EXPECT_EQ(pa.trace_every(), 2 * pb.trace_every());
}

TEST(Protocol, PaperDefaultsByDelta) {
  double p0 = 0, pm = 0;
  default_phi_range(scene_of(6000, 0.15, 0.2), p0, pm);
  EXPECT_EQ(p0, 0.70);
  EXPECT_EQ(pm, 0.95);
  default_phi_range(scene_of(6000, 0.41, 0.3), p0, pm);
  EXPECT_EQ(p0, 0.60);
  EXPECT_EQ(pm, 0.82);
  default_phi_range(scene_of(6000, 0.73, 0.3), p0, pm);
  EXPECT_EQ(p0, 0.60);
  default_phi_range(scene_of(6000, 0.15, 0.0), p0, pm);  // monodisperse
  EXPECT_EQ(p0, 0.60);
  EXPECT_EQ(pm, 0.82);
}

class ProtocolErrors : public ::testing::TestWithParam<std::tuple<std::string, double>> {};

TEST_P(ProtocolErrors, NameTheFlag) {
  const auto [flag, value] = GetParam();
  ProtocolParams pp;
  if (flag == "--phi-ini") pp.phi_ini = value;
  if (flag == "--phi0") pp.phi0 = value;
  if (flag == "--phimax") pp.phimax = value;
  if (flag == "--period") pp.period = value;
  if (flag == "--time-scale") pp.time_scale = value;
  if (flag == "--dphi") pp.dphi = value;
  if (flag == "--t-compression") pp.t_compression = value;
  if (flag == "--t-relaxation") pp.t_relaxation = value;
  if (flag == "--trace-interval") pp.trace_interval = value;
  if (flag == "--loading-fraction") pp.loading_fraction = value;
  try {
    pp.validate(scene_of(500, 0.41, 0.3));
    FAIL() << flag << " = " << value << " accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(flag), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    OutOfRange, ProtocolErrors,
    ::testing::Values(std::make_tuple("--loading-fraction", 0.0), std::make_tuple("--loading-fraction", 1.5),
                      std::make_tuple("--phi-ini", 0.0), std::make_tuple("--phi-ini", 1.0),
                      std::make_tuple("--phi0", 0.3), std::make_tuple("--phi0", 0.2), std::make_tuple("--phi0", 1.0),
                      std::make_tuple("--phimax", 1.0), std::make_tuple("--phimax", 0.25),
                      std::make_tuple("--phimax", 0.55), std::make_tuple("--period", 0.0),
                      std::make_tuple("--time-scale", 0.0), std::make_tuple("--time-scale", -1.0),
                      std::make_tuple("--dphi", 0.0), std::make_tuple("--dphi", 0.5),
                      std::make_tuple("--t-compression", 0.0), std::make_tuple("--t-relaxation", -1.0),
                      std::make_tuple("--trace-interval", 0.0)));
