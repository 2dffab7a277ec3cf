// fit_range_scan: the scan of Appendix C on synthetic pressures, clean, noisy and hard,
// the forced ranges, the lower-edge cleaning and the plateau choice.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/fit_range_scan.hpp"
#include "power_law_fixtures.hpp"

using namespace jamlines::analysis;
using namespace jamlines::analysis::testing;

// ------------------------------------------------------------------------------------
// Range scan.

TEST(RangeScan, RowsFollowAppendixC) {
  const auto x = grid(0.6460, 0.6800, 1e-3);
  const auto scan = scan_fit_range(x, pressures(x, kTrue));
  ASSERT_EQ(scan.rows.size(), x.size() - 2);
  EXPECT_EQ(scan.rows.front().n, 3u);
  EXPECT_DOUBLE_EQ(scan.rows.front().phi_max, x[2]);
  for (std::size_t k = 0; k < scan.rows.size(); ++k) {
    EXPECT_EQ(scan.rows[k].n, k + 3);
    EXPECT_EQ(scan.rows[k].fit.status, FitStatus::converged) << k << ": " << scan.rows[k].fit.message;
    EXPECT_NEAR(scan.rows[k].fit.params->a, kTrue.a, 1e-6) << k;
  }
  ASSERT_TRUE(scan.chosen);
  EXPECT_NE(scan.choice.find("plateau"), std::string::npos) << scan.choice;
}

TEST(RangeScan, ForcedRange) {
  const auto x = grid(0.6460, 0.6800, 1e-3);
  RangeScanOptions opt;
  opt.forced_n = 7;
  auto scan = scan_fit_range(x, pressures(x, kTrue), opt);
  ASSERT_TRUE(scan.chosen);
  EXPECT_EQ(scan.rows[*scan.chosen].n, 7u);
  opt.forced_n.reset();
  opt.forced_phi_max = 0.6605;
  scan = scan_fit_range(x, pressures(x, kTrue), opt);
  ASSERT_TRUE(scan.chosen);
  EXPECT_NEAR(scan.rows[*scan.chosen].phi_max, 0.660, 1e-9);
  opt.forced_phi_max = 0.5;  // below every fit: reported, not chosen
  scan = scan_fit_range(x, pressures(x, kTrue), opt);
  EXPECT_FALSE(scan.chosen);
  EXPECT_NE(scan.choice.find("below"), std::string::npos);
}

TEST(RangeScan, LowerEdgeSkipsFramesBelowJamming) {
  // Two frames above the transition's phi_J carry only rattler pressure (1e-9, above the
  // pressure floor here), then the power law starts: they are skipped, and the first fit
  // of the scan is the first 3 jammed points.
  auto x = grid(0.6440, 0.7000, 1e-3);
  auto p = pressures(x, kTrue);  // zero at 0.644 and 0.645 (phi_J = 0.645)
  p[0] = 2e-9;
  p[1] = 1e-9;
  RangeScanOptions opt;
  opt.phi_start = 0.6435;
  opt.p_floor = 1e-12;
  const auto scan = scan_fit_range(x, p, opt);
  ASSERT_EQ(scan.skipped.size(), 2u) << scan.choice;
  EXPECT_NEAR(scan.phi_first, 0.646, 1e-9);
  EXPECT_NE(scan.choice.find("skipped as below jamming"), std::string::npos);
  ASSERT_TRUE(scan.chosen);
  EXPECT_NEAR(scan.rows[*scan.chosen].fit.params->phi_j, kTrue.phi_j, 1e-8);
  // With the default floor (1e-6 of the largest P) the same frames count as unjammed.
  opt.p_floor = 1e-6;
  const auto floored = scan_fit_range(x, p, opt);
  EXPECT_TRUE(floored.skipped.empty());
  EXPECT_NEAR(floored.phi_first, 0.646, 1e-9);
}

TEST(RangeScan, PlateauPrefersTheRangeWhereParametersAreStable) {
  // A pure power law (a = 1.25) near phi_J that stiffens far above it (a crossover at
  // phi - phi_J ~ 0.03), with noise: small ranges are noisy, long ranges are biased;
  // the plateau must land in between, with a near 1.25.
  std::mt19937 rng(21);
  std::normal_distribution<double> noise(0.0, 5e-6);
  const auto x = grid(0.6460, 0.7450, 1e-3);
  std::vector<double> p;
  for (double t : x) {
    const double d = t - kTrue.phi_j;
    p.push_back(kTrue.p0 * std::pow(d, kTrue.a) * std::pow(1 + std::pow(d / 0.03, 2), 0.5) + noise(rng));
  }
  const auto scan = scan_fit_range(x, p);
  ASSERT_TRUE(scan.chosen) << scan.choice;
  const auto& c = scan.rows[*scan.chosen];
  EXPECT_NEAR(c.fit.params->a, kTrue.a, 0.05) << scan.choice;
  EXPECT_LT(c.phi_max, kTrue.phi_j + 0.04);
  // ... while the longest fit is biased well away from it.
  EXPECT_GT(scan.rows.back().fit.params->a, kTrue.a + 0.2);
}

TEST(RangeScan, ExtremeOverlapsAtSmallDelta) {
  // delta = 0.15, X_S = 0.1 (Fig. 16 left): P_S rises from phi_J ~ 0.87 to phi_max = 0.95
  // with overlaps of several per cent, so its exponent drifts with the fit range; a small
  // noise floor and rattler pressures below jamming. Nothing may be NaN or inf, every
  // status must be a real verdict, and the scan must show the drift.
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 2e-6);
  std::vector<double> x, p;
  for (double t = 0.8600; t <= 0.9500 + 1e-12; t += 1e-3) {
    x.push_back(t);
    const double d = t - 0.8712;
    const double v = d > 0 ? 0.05 * std::pow(d, 1.1) * std::pow(1 + d / 0.004, 0.9) : 0.0;
    p.push_back(v + (d > 0 ? noise(rng) : std::abs(noise(rng)) * 1e-3));
  }
  RangeScanOptions opt;
  opt.phi_start = 0.8705;
  const auto scan = scan_fit_range(x, p, opt);
  ASSERT_GT(scan.rows.size(), 50u);
  double amin = 1e9, amax = -1e9;
  for (const auto& r : scan.rows) {
    expect_all_finite(r.fit);
    if (r.fit.status == FitStatus::converged) {
      amin = std::min(amin, r.fit.params->a);
      amax = std::max(amax, r.fit.params->a);
    }
    if (r.sensitivity) {
      EXPECT_TRUE(std::isfinite(*r.sensitivity));
    }
  }
  EXPECT_GT(amax - amin, 0.2) << "a should be sensitive to the range here";
  ASSERT_TRUE(scan.chosen) << scan.choice;
}

// ------------------------------------------------------------------------------------
// Honest errors: the fit-range systematic next to the covariance.

namespace {
// A power law that stiffens away from phi_J (as in the plateau test), with noise.
std::vector<double> stiffening(const std::vector<double>& x, unsigned seed, double sigma) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<double> p;
  for (double t : x) {
    const double d = t - kTrue.phi_j;
    p.push_back(kTrue.p0 * std::pow(d, kTrue.a) * std::pow(1 + std::pow(d / 0.03, 2), 0.5) + noise(rng));
  }
  return p;
}
}  // namespace

TEST(RangeScan, SystematicIsHalfTheSpreadOverThePlateauWindow) {
  const auto x = grid(0.6460, 0.7450, 1e-3);
  const auto scan = scan_fit_range(x, stiffening(x, 21, 5e-7));
  ASSERT_TRUE(scan.chosen && scan.systematic) << scan.choice;
  const auto& w = *scan.systematic;
  // The window is the plateau's: it starts where S was smallest and holds the chosen fit.
  ASSERT_TRUE(scan.rows[w.first].sensitivity);
  EXPECT_LE(w.first, *scan.chosen);
  EXPECT_GE(w.last, *scan.chosen);
  EXPECT_GE(w.n_fits, 3u);
  double lo = 1e9, hi = -1e9;
  for (std::size_t k = w.first; k <= w.last; ++k)
    if (scan.rows[k].fit.status == FitStatus::converged) {
      lo = std::min(lo, scan.rows[k].fit.params->a);
      hi = std::max(hi, scan.rows[k].fit.params->a);
    }
  EXPECT_NEAR(w.half_range.a, 0.5 * (hi - lo), 1e-12);
  EXPECT_GT(w.half_range.a, 0.0);
  // The quoted error combines both in quadrature, and the range part dominates here: with
  // little noise the stiffening moves a more than the noise does.
  const auto e = scan.errors();
  ASSERT_TRUE(e && e->a.stat && e->a.total());
  EXPECT_DOUBLE_EQ(e->a.sys, w.half_range.a);
  EXPECT_NEAR(*e->a.total(), std::hypot(*e->a.stat, e->a.sys), 1e-15);
  EXPECT_GT(e->a.sys, *e->a.stat);
  EXPECT_GT(e->phi_j.sys, 0.0);
  EXPECT_GT(e->p0.sys, 0.0);
}

TEST(RangeScan, ForcedFitGetsTheSpreadOfItsNeighbours) {
  const auto x = grid(0.6460, 0.7450, 1e-3);
  RangeScanOptions opt;
  opt.forced_n = 40;
  const auto scan = scan_fit_range(x, stiffening(x, 3, 5e-6), opt);
  ASSERT_TRUE(scan.chosen && scan.systematic);
  // n within a factor sqrt(1.5) of 40: 33 .. 48.
  EXPECT_EQ(scan.rows[scan.systematic->first].n, 33u);
  EXPECT_EQ(scan.rows[scan.systematic->last].n, 48u);
  EXPECT_GT(scan.systematic->half_range.a, 0.0);
}

TEST(RangeScan, TheChosenFitSpansThePointToBeRead) {
  const auto x = grid(0.6460, 0.7450, 1e-3);
  const auto p = stiffening(x, 21, 5e-6);
  RangeScanOptions opt;
  opt.must_cover = 0.700;  // beyond the free plateau (phi_max < 0.685 there)
  const auto free_scan = scan_fit_range(x, p);
  ASSERT_TRUE(free_scan.chosen);
  ASSERT_LT(free_scan.rows[*free_scan.chosen].phi_max, 0.700);
  const auto scan = scan_fit_range(x, p, opt);
  ASSERT_TRUE(scan.chosen) << scan.choice;
  EXPECT_GE(scan.rows[*scan.chosen].phi_max, 0.700);
  EXPECT_LE(scan.rows[*scan.chosen].fit.phi_min, 0.700);
  for (std::size_t k : scan.window_fits()) EXPECT_GE(scan.rows[k].phi_max, 0.700) << k;
  EXPECT_NE(scan.choice.find("spanning phi = 0.7"), std::string::npos) << scan.choice;
  // Past the data: no fit may be chosen, and the choice says why.
  opt.must_cover = 0.80;
  const auto past = scan_fit_range(x, p, opt);
  EXPECT_FALSE(past.chosen);
  EXPECT_FALSE(past.systematic);
  EXPECT_NE(past.choice.find("spanning phi = 0.8"), std::string::npos) << past.choice;
  // A forced fit that ends below the point is refused too.
  opt.must_cover = 0.700;
  opt.forced_n = 10;
  const auto forced = scan_fit_range(x, p, opt);
  EXPECT_FALSE(forced.chosen);
  EXPECT_NE(forced.choice.find("does not span"), std::string::npos) << forced.choice;
}

TEST(RangeScan, NarrowRangeAndTheLastUnjammedPoint) {
  auto x = grid(0.6400, 0.7450, 1e-3);
  const auto p = pressures(x, kTrue);  // zero up to phi_J = 0.645
  RangeScanOptions opt;
  opt.phi_max_limit = 0.665;
  const auto scan = scan_fit_range(x, p, opt);
  ASSERT_TRUE(scan.last_unjammed_phi);
  EXPECT_NEAR(*scan.last_unjammed_phi, 0.645, 1e-9);
  ASSERT_FALSE(scan.rows.empty());
  EXPECT_LE(scan.rows.back().phi_max, 0.665);
  EXPECT_EQ(scan.n_available, 20u);  // 0.646 .. 0.665
}
