// power_law_fixtures: synthetic pressures P = P0 (phi - phi_J)^a on a grid, shared by the
// tests of the power-law fit, the fit-range scan and the moduli.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analysis/power_law_fit.hpp"

namespace jamlines::analysis::testing {

constexpr PowerLawParams kTrue{0.6450, 1.25, 2.5};  // monodisperse-like (docs/conventions.md §5)

inline std::vector<double> grid(double from, double to, double h) {
  std::vector<double> x;
  for (double t = from; t <= to + 1e-12; t += h) x.push_back(t);
  return x;
}
inline std::vector<double> pressures(const std::vector<double>& x, const PowerLawParams& q) {
  std::vector<double> p;
  for (double t : x) p.push_back(power_law(q, t));
  return p;
}

inline void expect_all_finite(const PowerLawFit& f) {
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

}  // namespace jamlines::analysis::testing
