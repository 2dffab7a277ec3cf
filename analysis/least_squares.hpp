// least_squares: the generic wrapper of GSL's trust-region nonlinear least squares
// (gsl_multifit_nlinear) with a scale-free convergence verdict and the covariance at the
// solution; checked on NIST StRD problems. The power-law fit is built on it.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace jamlines::analysis {

/// Outcome of a fit. converged: a stationary point of chi^2 with finite, well-conditioned
/// parameters in their sane range. did-not-converge: the solver stopped elsewhere, or the
/// parameters ran out of range (a outside [a_min, a_max], phi_J run away or pinned to the
/// first fitted point). ill-conditioned: converged, but the Jacobian is (nearly) rank
/// deficient, so the parameters are not determined (e.g. flat data). insufficient-data:
/// fewer usable points than parameters.
enum class FitStatus { converged, did_not_converge, ill_conditioned, insufficient_data };
const char* to_string(FitStatus s);

enum class TrustRegion { levenberg_marquardt, levenberg_marquardt_accel, dogleg, double_dogleg, subspace_2d };

/// Residuals r_i(p) (already weighted, e.g. (model - y)/sigma) and their Jacobian.
/// Callbacks must not throw; a non-finite residual is replaced by a huge finite value so
/// that the trust region rejects the step (GSL itself would accept a NaN step).
struct LeastSquaresProblem {
  std::size_t n_residuals = 0, n_params = 0;
  std::function<void(std::span<const double> p, std::span<double> r)> residuals;
  /// J[i * n_params + j] = d r_i / d p_j (row-major).
  std::function<void(std::span<const double> p, std::span<double> jac)> jacobian;
  /// Optional: true when the iterate has run somewhere hopeless (e.g. an exponent of 1e3);
  /// checked from the 50th iteration on, the solver then stops with did-not-converge instead
  /// of using all iterations.
  std::function<bool(std::span<const double> p)> hopeless;
};

struct LeastSquaresOptions {
  TrustRegion method = TrustRegion::levenberg_marquardt;
  std::size_t max_iterations = 500;
  double xtol = 1e-14;  ///< GSL's relative step test
  double gtol = 1e-14;  ///< GSL's gradient test (scale dependent: keep data O(1))
  double ftol = 0.0;    ///< GSL's residual-change test (off)
  /// A solution is a minimum when max_j |J_j . r| / (|J_j| |r|) <= this (scale-free).
  double stationarity_tol = 1e-6;
  /// |r| at or below this counts as an exact fit (stationarity is then rounding noise).
  double residual_floor = 0.0;
  /// So does chi^2 <= this times chi^2 at the start.
  double exact_fit_ratio = 1e-20;
  /// Ratio of the smallest to the largest singular value of J below this: ill-conditioned.
  double rcond_min = 1e-12;
};

struct LeastSquaresResult {
  FitStatus status = FitStatus::insufficient_data;
  std::string message;         ///< why, in words (GSL's reason included)
  std::vector<double> params;  ///< final parameters
  Eigen::MatrixXd covariance;  ///< (J^T J)^-1 at the solution, unscaled by chi^2/dof
  double chi2 = 0.0;           ///< sum of r_i^2 at the solution
  std::size_t dof = 0;         ///< n_residuals - n_params
  std::size_t iterations = 0;
  double rcond = 0.0;         ///< smallest / largest singular value of J
  double stationarity = 0.0;  ///< max cosine between r and a column of J
};

/// Solves min sum r_i(p)^2 from `start` with GSL's trust region, then polishes with at
/// most a few Gauss-Newton steps that may not raise chi^2. Never throws for numerical trouble (the status
/// says it); throws std::invalid_argument for an inconsistent problem (sizes, no callbacks).
/// Turns GSL's abort-on-error handler off (once, process-wide).
LeastSquaresResult solve_least_squares(const LeastSquaresProblem& problem, std::span<const double> start,
                                       const LeastSquaresOptions& options = {});

}  // namespace jamlines::analysis
