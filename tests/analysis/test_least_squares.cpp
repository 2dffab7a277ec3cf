// least_squares: the GSL wrapper reproduces NIST StRD certified values and rejects
// non-finite steps.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/least_squares.hpp"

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
