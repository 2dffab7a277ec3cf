// powerlaw_fit: P = P0 (phi - phi_J)^a by GSL's trust-region least squares (Sec. V,
// Appendix C), robust by construction, with the fit-range scan behind Figs. 15-16 and a
// plateau criterion; also the generic GSL wrapper it is built on (checked on NIST StRD).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <optional>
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

// ---------------------------------------------------------------------------------------
// Generic wrapper of gsl_multifit_nlinear (trust region).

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

// ---------------------------------------------------------------------------------------
// Power law P = P0 (phi - phi_J)^a.

/// Parameters of the power law. phi_J dimensionless (volume fraction); a dimensionless;
/// P0 dimensionless pressure (units of kappa_n / (2 r_L)).
struct PowerLawParams {
  double phi_j = 0.0, a = 0.0, p0 = 0.0;
};

struct PowerLawFitOptions {
  std::optional<double> phi_j_fixed;  ///< fix phi_J (fit a and P0 only); free when absent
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

// ---------------------------------------------------------------------------------------
// Fit-range scan (Appendix C, Figs. 15-16) and the plateau criterion.

struct RangeScanOptions {
  /// Lower edge: only points with phi > phi_start (e.g. phi_J of the transitions). The
  /// fitted points are further restricted to those above the last point with P <= 0 (or
  /// below p_floor), since pressure is positive all the way up from jamming on the jammed side.
  std::optional<double> phi_start;
  std::size_t n_min = 3;  ///< first fit: the first 3 points above phi_start
  std::size_t n_max = 0;  ///< last fit (0: all points)
  /// Points with P <= p_floor x max(P) (over the candidates) count as unjammed, like P <= 0:
  /// rattler or transient pressures below a part's own jamming, not a power law.
  double p_floor = 1e-6;
  /// Plateau: the window of fits n' in [n, max(n + min_fits - 1, floor(ratio n))] whose
  /// parameters vary least: S = range(a)/|median a| + range(phi_J)/median(phi_max - phi_J)
  /// + range(ln P0), over converged fits with dof >= 1; the chosen fit is the one in the
  /// best window nearest n sqrt(ratio). A window in log(range), so that the natural 1/n
  /// settling of long fits does not masquerade as a plateau.
  double plateau_ratio = 1.5;
  std::size_t plateau_min_fits = 3;
  std::optional<std::size_t> forced_n;   ///< force the fit with this many points
  std::optional<double> forced_phi_max;  ///< force the fit of all points up to this phi
  /// Lower-edge cleaning (phi_J free only): the first point is skipped while a fit of the
  /// next max(2 n_min, 8) points puts phi_J at or above it, i.e. while it lies below
  /// jamming (a rattler pressure, or a mid-jump frame); at most this many points. 0: off.
  std::size_t max_skipped = 10;
  PowerLawFitOptions fit{};
  void validate() const;
};

struct RangeScanRow {
  std::size_t n = 0;     ///< number of points
  double phi_max = 0.0;  ///< largest phi in the fit
  PowerLawFit fit;
  std::optional<double> sensitivity;  ///< S of the window starting here (when defined)
};

struct RangeScan {
  std::vector<RangeScanRow> rows;
  std::optional<std::size_t> chosen;  ///< index into rows
  std::string choice;                 ///< how the fit was chosen, in words
  double phi_first = 0.0;             ///< smallest phi that may enter a fit
  std::size_t n_available = 0;        ///< points available to the scan
  std::vector<double> skipped;        ///< phi of the points skipped as below jamming
};

/// Fits the first n points above the lower edge for n = n_min, n_min + 1, ..., each warm
/// started from the previous fit and seeded afresh, then applies the plateau criterion
/// (or the forced range). Throws std::invalid_argument for bad input.
RangeScan scan_fit_range(std::span<const double> phi, std::span<const double> p,
                         const RangeScanOptions& options = {});

}  // namespace jamlines::analysis
