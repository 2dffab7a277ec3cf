// power_law_fit: the power law recovered from clean and noisy synthetic pressures, from far
// starts, with phi_J fixed, and the verdicts on data that is not a power law.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/fit_range_scan.hpp"  // the scan in PointsAtOrBelowPhiJAreDropped
#include "power_law_fixtures.hpp"

using namespace jamlines::analysis;
using namespace jamlines::analysis::testing;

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

TEST(PowerLawFit, FourPointsOrFewerAreAnInterpolation) {
  const auto x = grid(0.6460, 0.6500, 1e-3);  // 5 points
  const auto p = pressures(x, kTrue);
  const auto five = fit_power_law(x, p);
  EXPECT_EQ(five.n_points, 5u);
  EXPECT_FALSE(five.interpolation());
  const auto four = fit_power_law(std::span(x).first(4), std::span(p).first(4));
  EXPECT_EQ(four.n_points, 4u);
  EXPECT_TRUE(four.interpolation());
}

TEST(PowerLawFit, APriorSettlesTheExponentOfANarrowRange) {
  // P = P_offset + rising part, seen over a narrow range: a pure power law through it is
  // degenerate in (phi_J, a). A prior a ~ N(1.25, sigma) pulls a to 1.25 as sigma shrinks,
  // and leaves the fit alone as sigma grows.
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 1e-6);
  const auto x = grid(0.8910, 0.9110, 1e-3);
  std::vector<double> p;
  for (double t : x) p.push_back(0.004 + 0.08 * std::pow(t - 0.889, 1.3) + noise(rng));
  const auto plain = fit_power_law(x, p);
  ASSERT_TRUE(plain.params) << plain.message;
  EXPECT_FALSE(plain.a_prior_used);
  PowerLawFitOptions opt;
  opt.a_prior = GaussianPrior{1.25, 1e-4};
  const auto tight = fit_power_law(x, p, opt);
  ASSERT_TRUE(tight.params) << tight.message;
  EXPECT_TRUE(tight.a_prior_used);
  EXPECT_NEAR(tight.params->a, 1.25, 1e-3) << tight.message;
  ASSERT_TRUE(tight.errors);
  EXPECT_LT(tight.errors->a, 2e-4);  // the prior's width bounds a's error
  opt.a_prior = GaussianPrior{1.25, 1e6};
  const auto loose = fit_power_law(x, p, opt);
  ASSERT_TRUE(loose.params) << loose.message;
  EXPECT_NEAR(loose.params->a, plain.params->a, 1e-4 * std::abs(plain.params->a));
  // A prior needs a residual scale: three points leave none.
  opt.a_prior = GaussianPrior{1.25, 0.1};
  const auto three = fit_power_law(std::span(x).first(3), std::span(p).first(3), opt);
  EXPECT_EQ(three.status, FitStatus::insufficient_data);
  EXPECT_NE(three.message.find("prior"), std::string::npos);
}
