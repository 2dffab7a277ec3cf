// power_law_fit: P = P0 (phi - phi_J)^a fitted by least squares (Sec. V, Appendix C),
// robust by construction: phi_J stays below the data and P0 positive.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <span>
#include <string>

#include "analysis/least_squares.hpp"

namespace jamlines::analysis {

/// Parameters of the power law. phi_J dimensionless (volume fraction); a dimensionless;
/// P0 dimensionless pressure (units of kappa_n / (2 r_L)).
struct PowerLawParams {
  double phi_j = 0.0, a = 0.0, p0 = 0.0;
};

/// A Gaussian prior on a parameter: value ~ N(mean, sigma); dimensionless (an exponent).
struct GaussianPrior {
  double mean = 0.0, sigma = 0.0;
};

struct PowerLawFitOptions {
  std::optional<double> phi_j_fixed;  ///< fix phi_J (fit a and P0 only); free when absent
  /// A prior on the exponent: one more residual s (a - mean)/sigma, where s^2 = chi^2/dof of
  /// the same points fitted without it (the data's residual scale), so that the prior weighs
  /// as one measurement of a with error sigma. It settles the phi_J-a degeneracy of a
  /// narrow range (Appendix C keeps a_S close to a_L); the errors are then scaled by that
  /// s^2. Needs dof >= 1 without the prior.
  std::optional<GaussianPrior> a_prior;
  /// A lower bound on a free phi_J: when the free fit puts phi_J below it, the fit is made
  /// on the bound (phi_J fixed there, PowerLawFit::phi_j_at_bound set). The upper bound
  /// is built in: phi_J stays below the first fitted point.
  std::optional<double> phi_j_min;
  double a_min = 0.1, a_max = 10.0;   ///< sane exponent range, else did-not-converge
  double phi_j_lower = 0.0;           ///< a free phi_J below this has run away: did-not-converge
  bool relative_weights = false;      ///< residuals (model - P)/P instead of model - P
  bool seed_scan = true;              ///< seed from log-log linear fits over a scan of phi_J
  std::size_t seed_scan_points = 36;  ///< candidates phi_J = phi_min - span 10^k, k in [-6, 1]
  LeastSquaresOptions solver{};
  void validate() const;  ///< throws std::invalid_argument naming the bad field
};

struct PowerLawFit {
  FitStatus status = FitStatus::insufficient_data;
  std::string message;
  std::optional<PowerLawParams> params;  ///< absent for insufficient-data or non-finite results
  std::optional<PowerLawParams> errors;  ///< standard errors (covariance x chi^2/dof); absent when dof = 0
  /// Covariance of (phi_J, a, P0), scaled by chi^2/dof; phi_J row/column zero when fixed.
  std::optional<Eigen::Matrix3d> covariance;
  bool phi_j_fixed = false;
  double chi2 = 0.0;          ///< sum of squared residuals, units of P^2 (dimensionless if relative)
  std::size_t n_points = 0;   ///< points used
  std::size_t n_dropped = 0;  ///< points dropped: P <= 0 or phi <= fixed phi_J
  std::size_t dof = 0;
  std::size_t iterations = 0;
  double phi_min = 0.0, phi_max = 0.0;  ///< range of the points used
  bool a_prior_used = false;            ///< fitted with PowerLawFitOptions::a_prior
  bool phi_j_at_bound = false;          ///< phi_J held at PowerLawFitOptions::phi_j_min
  /// Four points or fewer for three parameters: the curve interpolates the points rather
  /// than averaging over their noise, so its parameters follow every wiggle.
  static constexpr std::size_t kInterpolationPoints = 4;
  bool interpolation() const { return n_points <= kInterpolationPoints; }
};

/// Fits the points (phi_i, P_i) (any order). Robust by construction: with phi_J free,
/// phi_J = phi_min - exp(u) stays below the smallest fitted phi and P0 = exp(v) > 0, so no
/// residual can be NaN; the starts are `guess` and the best seed of the scan (the runner-up
/// seed too when neither converges), the best outcome wins (converged before
/// ill-conditioned before did-not-converge, then lowest chi^2), and the result is checked
/// (finite, a sane, covariance finite).
/// Points with P <= 0 (unjammed) or phi <= a fixed phi_J are dropped and counted.
/// Throws std::invalid_argument for mismatched sizes or non-finite input.
PowerLawFit fit_power_law(std::span<const double> phi, std::span<const double> p,
                          const PowerLawFitOptions& options = {},
                          std::optional<PowerLawParams> guess = std::nullopt);

/// Model value P0 (phi - phi_J)^a, 0 at or below phi_J.
double power_law(const PowerLawParams& q, double phi);

}  // namespace jamlines::analysis
