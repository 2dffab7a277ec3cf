// powerlaw_fit: the GSL wrapper on NIST StRD problems, and the power-law fit and range
// scan on synthetic pressures, clean, noisy and hard (Appendix C, issue 5's list).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/powerlaw_fit.hpp"

using namespace jamlines::analysis;

namespace {

// ---- NIST StRD problem files (data/nist/*.dat, format described in their headers) ----
struct NistProblem {
  std::vector<double> x, y;
  std::vector<double> start1, start2, certified, certified_sd;
  double rss = 0;
  std::size_t dof = 0;
};

NistProblem read_nist(const std::string& name) {
  const std::string path = std::string(JAMLINES_DATA_DIR) + "/nist/" + name + ".dat";
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  NistProblem p;
  std::string line;
  bool data = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    if (data) {
      double y = std::stod(key), x;
      ss >> x;
      p.y.push_back(y);
      p.x.push_back(x);
    } else if (key == "Data:") {
      data = true;
    } else if (key == "start") {
      std::string nm;
      double s1, s2;
      ss >> nm >> s1 >> s2;
      p.start1.push_back(s1);
      p.start2.push_back(s2);
    } else if (key == "certified") {
      std::string nm;
      double v, sd;
      ss >> nm >> v >> sd;
      p.certified.push_back(v);
      p.certified_sd.push_back(sd);
    } else if (key == "rss") {
      ss >> p.rss;
    } else if (key == "dof") {
      ss >> p.dof;
    }
  }
  return p;
}

// Both problems share the model y = b1 (1 - exp(-b2 x)).
LeastSquaresProblem exponential_rise(const NistProblem& p) {
  LeastSquaresProblem prob;
  prob.n_residuals = p.x.size();
  prob.n_params = 2;
  prob.residuals = [&p](std::span<const double> b, std::span<double> r) {
    for (std::size_t i = 0; i < p.x.size(); ++i) r[i] = b[0] * (1 - std::exp(-b[1] * p.x[i])) - p.y[i];
  };
  prob.jacobian = [&p](std::span<const double> b, std::span<double> J) {
    for (std::size_t i = 0; i < p.x.size(); ++i) {
      const double e = std::exp(-b[1] * p.x[i]);
      J[2 * i] = 1 - e;
      J[2 * i + 1] = b[0] * p.x[i] * e;
    }
  };
  return prob;
}

// Number of agreeing significant digits, -log10 |a - b| / |b|.
double digits(double a, double b) {
  return a == b ? 16.0 : -std::log10(std::abs(a - b) / std::abs(b));
}

// ---- synthetic pressures ----
constexpr PowerLawParams kTrue{0.6450, 1.25, 2.5};  // monodisperse-like (SPEC.md 5)

std::vector<double> grid(double from, double to, double h) {
  std::vector<double> x;
  for (double t = from; t <= to + 1e-12; t += h) x.push_back(t);
  return x;
}
std::vector<double> pressures(const std::vector<double>& x, const PowerLawParams& q) {
  std::vector<double> p;
  for (double t : x) p.push_back(power_law(q, t));
  return p;
}

void expect_all_finite(const PowerLawFit& f) {
  EXPECT_TRUE(std::isfinite(f.chi2));
  if (f.params) {
    EXPECT_TRUE(std::isfinite(f.params->phi_j));
    EXPECT_TRUE(std::isfinite(f.params->a));
    EXPECT_TRUE(std::isfinite(f.params->p0));
  }
  if (f.errors) {
    EXPECT_TRUE(std::isfinite(f.errors->phi_j));
    EXPECT_TRUE(std::isfinite(f.errors->a));
    EXPECT_TRUE(std::isfinite(f.errors->p0));
  }
  if (f.covariance) {
    EXPECT_TRUE(f.covariance->allFinite());
  }
  EXPECT_FALSE(f.message.empty());
}

}  // namespace

// ------------------------------------------------------------------------------------
// NIST StRD: the wrapper reproduces certified values (11 significant digits). Reached in
// this build (GSL 2.7 trust region + Gauss-Newton polish): parameters and RSS to >= 10
// significant digits, standard errors to >= 8 (asserted below). BoxBOD from NIST's start 1
// (b1 = b2 = 1) is the hard case: plain Levenberg-Marquardt walks to b2 ~ 115 where the
// model is flat, and must say did-not-converge; the geodesic-accelerated variant and the
// dogleg methods solve it.
struct NistCase {
  std::string name;
  int start;
  TrustRegion method;
  bool solvable;
};
class Nist : public ::testing::TestWithParam<NistCase> {};

TEST_P(Nist, ReproducesCertifiedValues) {
  const auto p = read_nist(GetParam().name);
  ASSERT_EQ(p.certified.size(), 2u);
  ASSERT_GT(p.x.size(), 2u);
  const auto prob = exponential_rise(p);
  const auto& start = GetParam().start == 1 ? p.start1 : p.start2;
  LeastSquaresOptions opt;
  opt.method = GetParam().method;
  const auto res = solve_least_squares(prob, start, opt);
  if (!GetParam().solvable) {
    EXPECT_EQ(res.status, FitStatus::did_not_converge) << res.message;
    EXPECT_GT(std::abs(res.params[1] - p.certified[1]), 1.0);
    return;
  }
  ASSERT_EQ(res.status, FitStatus::converged) << res.message;
  EXPECT_EQ(res.dof, p.dof);
  EXPECT_GE(digits(res.chi2, p.rss), 10.0) << res.chi2;
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_GE(digits(res.params[j], p.certified[j]), 10.0) << "b" << j + 1 << " = " << res.params[j];
    const double sd = std::sqrt(res.covariance(j, j) * res.chi2 / static_cast<double>(res.dof));
    EXPECT_GE(digits(sd, p.certified_sd[j]), 8.0) << "sd(b" << j + 1 << ") = " << sd;
  }
}
INSTANTIATE_TEST_SUITE_P(StRD, Nist,
                         ::testing::Values(NistCase{"BoxBOD", 1, TrustRegion::levenberg_marquardt, false},
                                           NistCase{"BoxBOD", 1, TrustRegion::levenberg_marquardt_accel,
                                                    true},
                                           NistCase{"BoxBOD", 1, TrustRegion::dogleg, true},
                                           NistCase{"BoxBOD", 2, TrustRegion::levenberg_marquardt, true},
                                           NistCase{"Misra1a", 1, TrustRegion::levenberg_marquardt, true},
                                           NistCase{"Misra1a", 2, TrustRegion::levenberg_marquardt, true},
                                           NistCase{"Misra1a", 1, TrustRegion::subspace_2d, true}),
                         [](const auto& tp) {
                           return tp.param.name + "_start" + std::to_string(tp.param.start) + "_method" +
                                  std::to_string(static_cast<int>(tp.param.method));
                         });

TEST(LeastSquares, NonFiniteResidualStepsAreRejectedNotAccepted) {
  // r = sqrt(p) - 2 is NaN for p < 0; a start at p = 0.01 with a large first step would
  // land there. The wrapper must end at p = 4, never at NaN.
  LeastSquaresProblem prob;
  prob.n_residuals = 1;
  prob.n_params = 1;
  prob.residuals = [](std::span<const double> q, std::span<double> r) { r[0] = std::sqrt(q[0]) - 2.0; };
  prob.jacobian = [](std::span<const double> q, std::span<double> J) { J[0] = 0.5 / std::sqrt(q[0]); };
  const std::vector<double> start{0.01};
  const auto res = solve_least_squares(prob, start);
  EXPECT_EQ(res.status, FitStatus::converged) << res.message;
  EXPECT_NEAR(res.params[0], 4.0, 1e-10);
}

TEST(LeastSquares, InsufficientData) {
  const auto p = read_nist("BoxBOD");
  auto prob = exponential_rise(p);
  prob.n_residuals = 1;
  const auto res = solve_least_squares(prob, p.start2);
  EXPECT_EQ(res.status, FitStatus::insufficient_data);
}

// ------------------------------------------------------------------------------------
// Clean synthetic data from far-away starting guesses on both sides (no seed scan, so it
// is the trust region itself that gets there), and with the seed scan alone.
struct Guess {
  const char* name;
  std::optional<PowerLawParams> g;
};
class CleanRecovery : public ::testing::TestWithParam<Guess> {};

TEST_P(CleanRecovery, To1e8) {
  const auto x = grid(0.6460, 0.7000, 1e-3);
  const auto p = pressures(x, kTrue);
  PowerLawFitOptions opt;
  opt.seed_scan = !GetParam().g.has_value();
  const auto f = fit_power_law(x, p, opt, GetParam().g);
  ASSERT_EQ(f.status, FitStatus::converged) << f.message;
  ASSERT_TRUE(f.params);
  EXPECT_NEAR(f.params->phi_j, kTrue.phi_j, 1e-8);
  EXPECT_NEAR(f.params->a, kTrue.a, 1e-8);
  EXPECT_NEAR(f.params->p0 / kTrue.p0, 1.0, 1e-8);
  EXPECT_EQ(f.n_points, x.size());
  expect_all_finite(f);
}
INSTANTIATE_TEST_SUITE_P(
    Starts, CleanRecovery,
    ::testing::Values(Guess{"seed_scan", std::nullopt},
                      Guess{"far_below", PowerLawParams{0.50, 0.4, 0.01}},  // phi_J 0.145 low, a and P0 small
                      Guess{"far_above", PowerLawParams{0.80, 4.0, 300.0}},  // phi_J above every point
                      Guess{"low_phi_high_a", PowerLawParams{0.55, 3.0, 0.001}},
                      Guess{"just_above_first", PowerLawParams{0.6461, 0.8, 50.0}}),
    [](const auto& tp) { return std::string(tp.param.name); });

TEST(PowerLawFit, ExactlyLinearAIsOne) {
  const PowerLawParams lin{0.70, 1.0, 0.8};
  const auto x = grid(0.7005, 0.7400, 1e-3);
  const auto f = fit_power_law(x, pressures(x, lin));
  ASSERT_EQ(f.status, FitStatus::converged) << f.message;
  EXPECT_NEAR(f.params->a, 1.0, 1e-8);
  EXPECT_NEAR(f.params->phi_j, 0.70, 1e-8);
  EXPECT_NEAR(f.params->p0, 0.8, 1e-8);
  expect_all_finite(f);
}

// Noisy data: the truth within 3 standard errors (errors = covariance x chi^2/dof).
class NoisyRecovery : public ::testing::TestWithParam<unsigned> {};

TEST_P(NoisyRecovery, WithinThreeStandardErrors) {
  std::mt19937 rng(GetParam());
  std::normal_distribution<double> noise(0.0, 2e-4);  // ~1 % of P at 1 % above phi_J
  const auto x = grid(0.6460, 0.7000, 1e-3);
  auto p = pressures(x, kTrue);
  for (double& v : p) v += noise(rng);
  for (const auto& g :
       {std::optional<PowerLawParams>{}, std::optional<PowerLawParams>{PowerLawParams{0.55, 3.0, 0.01}},
        std::optional<PowerLawParams>{PowerLawParams{0.75, 0.5, 100.0}}}) {
    PowerLawFitOptions opt;
    opt.seed_scan = !g.has_value();
    const auto f = fit_power_law(x, p, opt, g);
    ASSERT_EQ(f.status, FitStatus::converged) << f.message;
    ASSERT_TRUE(f.errors);
    EXPECT_LT(std::abs(f.params->phi_j - kTrue.phi_j), 3 * f.errors->phi_j);
    EXPECT_LT(std::abs(f.params->a - kTrue.a), 3 * f.errors->a);
    EXPECT_LT(std::abs(f.params->p0 - kTrue.p0), 3 * f.errors->p0);
    // The errors are meaningful, not huge: a to a few per cent.
    EXPECT_LT(f.errors->a, 0.1);
    expect_all_finite(f);
  }
}
INSTANTIATE_TEST_SUITE_P(Seeds, NoisyRecovery, ::testing::Values(1u, 2u, 3u, 4u, 5u, 6u));

TEST(PowerLawFit, PointsAtOrBelowPhiJAreDropped) {
  // The grid crosses phi_J: zero pressure at and below it.
  const auto x = grid(0.6200, 0.7000, 1e-3);
  const auto p = pressures(x, kTrue);
  const auto f = fit_power_law(x, p);
  ASSERT_EQ(f.status, FitStatus::converged) << f.message;
  EXPECT_GT(f.n_dropped, 20u);
  EXPECT_NEAR(f.params->phi_j, kTrue.phi_j, 1e-8);
  EXPECT_NEAR(f.params->a, kTrue.a, 1e-8);
  expect_all_finite(f);

  // The same through the range scan, with tiny positive "rattler" pressures below phi_J:
  // the scan starts above the last P <= 0, and nothing is NaN anywhere.
  auto q = p;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> blip(0.0, 1e-9);
  for (std::size_t i = 0; i < x.size(); ++i)
    if (x[i] < kTrue.phi_j) q[i] = (i % 3 == 0) ? 0.0 : blip(rng);
  const auto scan = scan_fit_range(x, q);
  ASSERT_FALSE(scan.rows.empty());
  for (const auto& r : scan.rows) expect_all_finite(r.fit);
  ASSERT_TRUE(scan.chosen) << scan.choice;
}

TEST(PowerLawFit, ExactlyThreePoints) {
  const std::vector<double> x{0.650, 0.651, 0.652};
  const auto p = pressures(x, kTrue);
  const auto f = fit_power_law(x, p);
  expect_all_finite(f);
  EXPECT_EQ(f.dof, 0u);
  EXPECT_FALSE(f.errors);  // no standard errors without a degree of freedom
  ASSERT_EQ(f.status, FitStatus::converged) << f.message;
  EXPECT_NEAR(f.params->a, kTrue.a, 1e-5);
  EXPECT_NEAR(f.params->phi_j, kTrue.phi_j, 1e-6);
  // Two points cannot fix three parameters.
  const auto g = fit_power_law(std::vector<double>{0.65, 0.66}, std::vector<double>{1e-3, 2e-3});
  EXPECT_EQ(g.status, FitStatus::insufficient_data);
  EXPECT_FALSE(g.params);
}

TEST(PowerLawFit, FlatDataIsNotReportedAsConverged) {
  const auto x = grid(0.70, 0.75, 1e-3);
  const std::vector<double> p(x.size(), 3e-3);
  const auto f = fit_power_law(x, p);
  expect_all_finite(f);
  EXPECT_TRUE(f.status == FitStatus::ill_conditioned || f.status == FitStatus::did_not_converge)
      << to_string(f.status) << ": " << f.message;
  // With phi_J fixed, flat data need a = 0: outside the sane range.
  PowerLawFitOptions fixed;
  fixed.phi_j_fixed = 0.69;
  const auto g = fit_power_law(x, p, fixed);
  expect_all_finite(g);
  EXPECT_NE(g.status, FitStatus::converged) << g.message;
}

TEST(PowerLawFit, DecreasingDataDoesNotConverge) {
  const auto x = grid(0.70, 0.75, 1e-3);
  std::vector<double> p;
  for (double t : x) p.push_back(1e-2 * std::exp(-(t - 0.70) / 0.01));
  const auto f = fit_power_law(x, p);
  expect_all_finite(f);
  EXPECT_NE(f.status, FitStatus::converged) << f.message;
}

TEST(PowerLawFit, FixedPhiJ) {
  const auto x = grid(0.6400, 0.7000, 1e-3);
  const auto p = pressures(x, kTrue);
  PowerLawFitOptions opt;
  opt.phi_j_fixed = kTrue.phi_j;
  const auto f = fit_power_law(x, p, opt);
  ASSERT_EQ(f.status, FitStatus::converged) << f.message;
  EXPECT_TRUE(f.phi_j_fixed);
  EXPECT_EQ(f.params->phi_j, kTrue.phi_j);
  EXPECT_NEAR(f.params->a, kTrue.a, 1e-9);
  EXPECT_NEAR(f.params->p0, kTrue.p0, 1e-8);
  ASSERT_TRUE(f.covariance);
  EXPECT_EQ((*f.covariance)(0, 0), 0.0);
  EXPECT_EQ(f.n_points + f.n_dropped, x.size());
}

TEST(PowerLawFit, RejectsNonFiniteInput) {
  std::vector<double> x{0.65, 0.66, 0.67, 0.68}, p{1e-3, NAN, 3e-3, 4e-3};
  EXPECT_THROW(fit_power_law(x, p), std::invalid_argument);
  EXPECT_THROW(fit_power_law(x, std::vector<double>{1, 2}), std::invalid_argument);
  PowerLawFitOptions bad;
  bad.a_min = -1;
  EXPECT_THROW(fit_power_law(x, x, bad), std::invalid_argument);
}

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
