// derivative: Fornberg weights and the five-point first derivative on non-uniform grids.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "analysis/derivative.hpp"

using namespace jamlines::analysis;

namespace {
// A grid with strongly varying spacing, as snapshots taken at uneven delta_phi give.
std::vector<double> uneven_grid(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> h(0.3e-3, 1.7e-3);
  std::vector<double> x{0.60};
  while (x.size() < n) x.push_back(x.back() + h(rng));
  return x;
}
}  // namespace

TEST(FiniteDifferenceWeights, UniformCentredFivePoint) {
  const std::vector<double> x{-2, -1, 0, 1, 2};
  const auto w = finite_difference_weights(0.0, x, 1);
  const double expect[5] = {1.0 / 12, -8.0 / 12, 0.0, 8.0 / 12, -1.0 / 12};
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(w[k], expect[k], 1e-15) << k;
  // Second derivative of the same stencil: (-1, 16, -30, 16, -1) / 12.
  const auto w2 = finite_difference_weights(0.0, x, 2);
  const double e2[5] = {-1.0 / 12, 16.0 / 12, -30.0 / 12, 16.0 / 12, -1.0 / 12};
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(w2[k], e2[k], 1e-14) << k;
}

TEST(FiniteDifferenceWeights, RejectsCoincidentNodesAndTooHighOrder) {
  EXPECT_THROW(finite_difference_weights(0.0, std::vector<double>{0, 1, 1, 2, 3}, 1), std::invalid_argument);
  EXPECT_THROW(finite_difference_weights(0.0, std::vector<double>{0, 1}, 2), std::invalid_argument);
}

class QuarticExact : public ::testing::TestWithParam<int> {};

// Any polynomial of degree <= 4 is differentiated exactly (to rounding) at every point,
// including the one-sided stencils at the ends, on a non-uniform grid.
TEST_P(QuarticExact, NonUniformGrid) {
  const int degree = GetParam();
  const auto x = uneven_grid(40, 7u + static_cast<unsigned>(degree));
  const double c[5] = {0.3, -1.7, 2.9, -4.1, 5.3};
  auto f = [&](double t) {
    double s = 0, tp = 1;
    for (int k = 0; k <= degree; ++k, tp *= t - 0.63) s += c[k] * tp;
    return s;
  };
  auto df = [&](double t) {
    double s = 0, tp = 1;
    for (int k = 1; k <= degree; ++k, tp *= t - 0.63) s += k * c[k] * tp;
    return s;
  };
  std::vector<double> y;
  for (double t : x) y.push_back(f(t));
  const auto d = five_point_derivative(x, y);
  for (std::size_t i = 0; i < x.size(); ++i)
    EXPECT_NEAR(d[i], df(x[i]), 1e-8 * (1 + std::abs(df(x[i])))) << "i = " << i;
}
INSTANTIATE_TEST_SUITE_P(Degrees, QuarticExact, ::testing::Values(0, 1, 2, 3, 4));

TEST(FivePoint, QuinticIsNotExactSoTheTestAboveCanFail) {
  const auto x = uneven_grid(30, 3u);
  std::vector<double> y;
  for (double t : x) y.push_back(std::pow((t - 0.61) / 0.01, 5));
  const auto d = five_point_derivative(x, y);
  double worst = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    worst = std::max(worst, std::abs(d[i] - 5 * std::pow((x[i] - 0.61) / 0.01, 4) / 0.01));
  EXPECT_GT(worst, 1e-3);
}

TEST(FivePoint, FourthOrderConvergenceOnUniformGrid) {
  // Halving h reduces the interior error of sin by ~16.
  auto err = [](double h) {
    std::vector<double> x, y;
    for (int i = 0; i <= 40; ++i) {
      x.push_back(i * h);
      y.push_back(std::sin(x.back()));
    }
    const auto d = five_point_derivative(x, y);
    return std::abs(d[20] - std::cos(x[20]));
  };
  const double ratio = err(0.02) / err(0.01);
  EXPECT_NEAR(ratio, 16.0, 1.0);
}

TEST(FivePoint, StencilsCentredInsideOneSidedAtEnds) {
  const auto x = uneven_grid(12, 11u);
  const auto s = five_point_stencils(x);
  EXPECT_EQ(s[0].first, 0u);
  EXPECT_EQ(s[1].first, 0u);
  EXPECT_EQ(s[2].first, 0u);
  EXPECT_EQ(s[6].first, 4u);
  EXPECT_EQ(s[10].first, 7u);
  EXPECT_EQ(s[11].first, 7u);
  for (const auto& st : s) {  // weights of a derivative sum to zero (constants have slope 0)
    double sum = 0;
    for (double w : st.w) sum += w;
    EXPECT_NEAR(sum, 0.0, 1e-9);
  }
}

TEST(FivePoint, RejectsBadInput) {
  const std::vector<double> four{0, 1, 2, 3};
  EXPECT_THROW(five_point_derivative(four, four), std::invalid_argument);
  const std::vector<double> unsorted{0, 1, 3, 2, 4};
  EXPECT_THROW(five_point_derivative(unsorted, unsorted), std::invalid_argument);
  const std::vector<double> dup{0, 1, 1, 2, 4};
  EXPECT_THROW(five_point_derivative(dup, dup), std::invalid_argument);
  const std::vector<double> x{0, 1, 2, 3, 4}, y{0, 1, NAN, 3, 4};
  EXPECT_THROW(five_point_derivative(x, y), std::invalid_argument);
  EXPECT_THROW(five_point_derivative(x, std::vector<double>{1, 2, 3}), std::invalid_argument);
}
