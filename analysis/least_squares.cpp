// least_squares: GSL's trust region, a Gauss-Newton polish, and the verdict.
#include "analysis/least_squares.hpp"

#include <fmt/core.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>

namespace jamlines::analysis {

const char* to_string(FitStatus s) {
  switch (s) {
    case FitStatus::converged:
      return "converged";
    case FitStatus::did_not_converge:
      return "did-not-converge";
    case FitStatus::ill_conditioned:
      return "ill-conditioned";
    case FitStatus::insufficient_data:
      return "insufficient-data";
  }
  return "?";
}

namespace {

// A residual the trust region must reject: finite (so GSL's ratio test is false-safe) and
// far above any real residual of O(1)-scaled data.
constexpr double kHugeResidual = 1e100;

struct CallbackData {
  const LeastSquaresProblem* problem;
  std::vector<double> p, r, jac;
};

std::span<const double> copy_params(const gsl_vector* x, CallbackData& d) {
  for (std::size_t j = 0; j < d.p.size(); ++j) d.p[j] = gsl_vector_get(x, j);
  return d.p;
}

int residual_callback(const gsl_vector* x, void* params, gsl_vector* f) {
  auto& d = *static_cast<CallbackData*>(params);
  try {
    d.problem->residuals(copy_params(x, d), d.r);
  } catch (...) {
    return GSL_EFAILED;
  }
  for (std::size_t i = 0; i < d.r.size(); ++i) {
    double v = d.r[i];
    // GSL accepts a step whose residual is NaN (its rejection tests are false for NaN):
    // make such steps look terrible instead.
    if (!std::isfinite(v) || std::abs(v) > kHugeResidual)
      v = std::isnan(v) ? kHugeResidual : std::copysign(kHugeResidual, v);
    gsl_vector_set(f, i, v);
  }
  return GSL_SUCCESS;
}

int jacobian_callback(const gsl_vector* x, void* params, gsl_matrix* J) {
  auto& d = *static_cast<CallbackData*>(params);
  try {
    d.problem->jacobian(copy_params(x, d), d.jac);
  } catch (...) {
    return GSL_EFAILED;
  }
  const std::size_t np = d.p.size();
  for (std::size_t i = 0; i < d.r.size(); ++i)
    for (std::size_t j = 0; j < np; ++j) {
      const double v = d.jac[i * np + j];
      gsl_matrix_set(J, i, j, std::isfinite(v) ? v : 0.0);
    }
  return GSL_SUCCESS;
}

const gsl_multifit_nlinear_trs* trs_of(TrustRegion m) {
  switch (m) {
    case TrustRegion::levenberg_marquardt:
      return gsl_multifit_nlinear_trs_lm;
    case TrustRegion::levenberg_marquardt_accel:
      return gsl_multifit_nlinear_trs_lmaccel;
    case TrustRegion::dogleg:
      return gsl_multifit_nlinear_trs_dogleg;
    case TrustRegion::double_dogleg:
      return gsl_multifit_nlinear_trs_ddogleg;
    case TrustRegion::subspace_2d:
      return gsl_multifit_nlinear_trs_subspace2D;
  }
  return gsl_multifit_nlinear_trs_lm;
}

struct WorkspaceDeleter {
  void operator()(gsl_multifit_nlinear_workspace* w) const { gsl_multifit_nlinear_free(w); }
};

}  // namespace

LeastSquaresResult solve_least_squares(const LeastSquaresProblem& problem, std::span<const double> start,
                                       const LeastSquaresOptions& options) {
  static std::once_flag handler_off;
  std::call_once(handler_off, [] { gsl_set_error_handler_off(); });  // GSL aborts by default

  const std::size_t n = problem.n_residuals, np = problem.n_params;
  if (np == 0 || !problem.residuals || !problem.jacobian)
    throw std::invalid_argument("least squares: problem needs parameters, residuals and a Jacobian");
  if (start.size() != np)
    throw std::invalid_argument(
        fmt::format("least squares: start has {} values for {} parameters", start.size(), np));

  LeastSquaresResult res;
  res.params.assign(start.begin(), start.end());
  if (n < np) {
    res.status = FitStatus::insufficient_data;
    res.message = fmt::format("{} residuals for {} parameters", n, np);
    return res;
  }
  res.dof = n - np;
  for (double s : start)
    if (!std::isfinite(s)) {
      res.status = FitStatus::did_not_converge;
      res.message = "non-finite starting value";
      return res;
    }

  CallbackData data{&problem, std::vector<double>(np), std::vector<double>(n), std::vector<double>(n * np)};
  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = residual_callback;
  fdf.df = jacobian_callback;
  fdf.fvv = nullptr;
  fdf.n = n;
  fdf.p = np;
  fdf.params = &data;

  gsl_multifit_nlinear_parameters fp = gsl_multifit_nlinear_default_parameters();
  fp.trs = trs_of(options.method);
  std::unique_ptr<gsl_multifit_nlinear_workspace, WorkspaceDeleter> w(
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &fp, n, np));
  if (!w) throw std::runtime_error("least squares: GSL could not allocate its workspace");

  std::vector<double> x0(start.begin(), start.end());
  gsl_vector_view x0v = gsl_vector_view_array(x0.data(), np);
  int status = gsl_multifit_nlinear_init(&x0v.vector, &fdf, w.get());
  double start_chi2 = 0.0;
  if (status == GSL_SUCCESS) {
    const gsl_vector* f0 = gsl_multifit_nlinear_residual(w.get());
    for (std::size_t i = 0; i < n; ++i) start_chi2 += gsl_vector_get(f0, i) * gsl_vector_get(f0, i);
  }
  int info = 0;
  bool hopeless = false;
  // The loop of gsl_multifit_nlinear_driver, written out so that a hopeless iterate can stop
  // it early. GSL_ENOPROG: no step lowers chi^2 any more (at a minimum to rounding, or
  // stuck); stationarity below tells which.
  if (status == GSL_SUCCESS) {
    status = GSL_CONTINUE;
    for (std::size_t it = 0; it < options.max_iterations && status == GSL_CONTINUE; ++it) {
      const int st = gsl_multifit_nlinear_iterate(w.get());
      if (st != GSL_SUCCESS) {
        status = st;
        break;
      }
      // Give early, wild trust-region steps 50 iterations to come back.
      if (problem.hopeless && it >= 50) {
        const gsl_vector* xc = gsl_multifit_nlinear_position(w.get());
        if (problem.hopeless(copy_params(xc, data))) {
          hopeless = true;
          status = GSL_EFAILED;
          break;
        }
      }
      status = gsl_multifit_nlinear_test(options.xtol, options.gtol, options.ftol, &info, w.get());
    }
    if (status == GSL_CONTINUE) status = GSL_EMAXITER;
  }
  const gsl_vector* x = gsl_multifit_nlinear_position(w.get());
  res.iterations = gsl_multifit_nlinear_niter(w.get());
  for (std::size_t j = 0; j < np; ++j) res.params[j] = gsl_vector_get(x, j);
  const char* gsl_reason = hopeless                 ? "gave up: parameters ran somewhere hopeless"
                           : status == GSL_SUCCESS  ? (info == 1 ? "small step" : "small gradient")
                           : status == GSL_ENOPROG  ? "no step lowers chi^2 further"
                           : status == GSL_EMAXITER ? "iteration limit"
                                                    : gsl_strerror(status);
  const bool stopped_cleanly = status == GSL_SUCCESS || status == GSL_ENOPROG || status == GSL_EMAXITER;

  // Residuals and Jacobian at a point, through the same guards as the GSL callbacks.
  Eigen::VectorXd r(n);
  Eigen::MatrixXd jac(n, np);
  auto evaluate = [&](const std::vector<double>& q, bool with_jacobian) {
    gsl_vector_const_view qv = gsl_vector_const_view_array(q.data(), np);
    gsl_vector_view rv = gsl_vector_view_array(r.data(), n);
    if (residual_callback(&qv.vector, &data, &rv.vector) != GSL_SUCCESS) return false;
    if (with_jacobian) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> jr(n, np);
      gsl_matrix_view jv = gsl_matrix_view_array(jr.data(), n, np);
      if (jacobian_callback(&qv.vector, &data, &jv.matrix) != GSL_SUCCESS) return false;
      jac = jr;
    }
    return true;
  };
  auto finite_params = [](const std::vector<double>& q) {
    return std::all_of(q.begin(), q.end(), [](double v) { return std::isfinite(v); });
  };
  if (!stopped_cleanly || !finite_params(res.params) || !evaluate(res.params, true)) {
    res.status = FitStatus::did_not_converge;
    res.message = fmt::format("solver failed after {} iterations (GSL: {})", res.iterations, gsl_reason);
    return res;
  }
  auto svd_rcond = [&] {
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(jac);
    const auto& sv = svd.singularValues();
    return sv(0) > 0.0 ? sv(sv.size() - 1) / sv(0) : 0.0;
  };

  // Gauss-Newton polish: a few full steps from GSL's answer, each kept only if chi^2 does
  // not grow, and only where J is well conditioned (a flat direction would let it wander).
  // It removes the last digits that the trust region's small-step test leaves behind.
  double chi2 = r.squaredNorm();
  for (int it = 0; it < 8 && svd_rcond() >= options.rcond_min; ++it) {
    const Eigen::VectorXd dx = jac.colPivHouseholderQr().solve(-r);
    std::vector<double> trial(res.params);
    bool tiny = true, bounded = true;
    for (std::size_t j = 0; j < np; ++j) {
      trial[j] += dx[j];
      tiny = tiny && std::abs(dx[j]) <= 1e-15 * (std::abs(res.params[j]) + 1e-300);
      bounded = bounded && std::abs(dx[j]) <= 0.1 * (std::abs(res.params[j]) + 1.0);
    }
    if (tiny || !bounded || !finite_params(trial)) break;
    const Eigen::VectorXd r_keep = r;
    const Eigen::MatrixXd j_keep = jac;
    // At the minimum chi^2 is flat to rounding: allow a rounding-level rise.
    if (!evaluate(trial, true) || !(r.squaredNorm() <= chi2 * (1.0 + 1e-12))) {
      r = r_keep;
      jac = j_keep;
      break;
    }
    res.params = trial;
    chi2 = r.squaredNorm();
  }
  res.chi2 = chi2;
  res.rcond = svd_rcond();

  // Stationarity, scale-free: at a least-squares minimum r is orthogonal to every column
  // of J. An exact fit (|r| at rounding level) is stationary by definition.
  const double rnorm = r.norm();
  const bool exact = rnorm <= options.residual_floor || chi2 <= options.exact_fit_ratio * start_chi2;
  res.stationarity = 0.0;
  if (!exact)
    for (std::size_t j = 0; j < np; ++j) {
      const double cn = jac.col(j).norm();
      if (cn > 0.0) res.stationarity = std::max(res.stationarity, std::abs(jac.col(j).dot(r)) / (cn * rnorm));
    }
  const bool finite =
      finite_params(res.params) && std::isfinite(res.chi2) && r.cwiseAbs().maxCoeff() < kHugeResidual;
  if (!finite || res.stationarity > options.stationarity_tol) {
    res.status = FitStatus::did_not_converge;
    res.message =
        !finite
            ? fmt::format("non-finite result (GSL: {})", gsl_reason)
            : fmt::format("stopped away from a minimum after {} iterations (GSL: {}; stationarity {:.2e})",
                          res.iterations, gsl_reason, res.stationarity);
    return res;
  }

  // (J^T J)^-1 from the SVD of J: V diag(1/s^2) V^T.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(jac, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  Eigen::VectorXd inv2(np);
  for (std::size_t j = 0; j < np; ++j)
    inv2[j] = sv[j] > 0.0 ? 1.0 / (sv[j] * sv[j]) : std::numeric_limits<double>::infinity();
  res.covariance = svd.matrixV() * inv2.asDiagonal() * svd.matrixV().transpose();
  const bool cov_ok = res.covariance.allFinite() && res.covariance.diagonal().minCoeff() >= 0.0;
  if (res.rcond < options.rcond_min || !cov_ok) {
    res.status = FitStatus::ill_conditioned;
    res.message = fmt::format("Jacobian nearly rank deficient (singular-value ratio {:.2e}{})", res.rcond,
                              cov_ok ? "" : ", covariance not finite");
    return res;
  }
  res.status = FitStatus::converged;
  res.message = fmt::format("converged in {} iterations (GSL: {})", res.iterations, gsl_reason);
  return res;
}

}  // namespace jamlines::analysis
