// powerlaw_fit: GSL trust-region wrapper, the reparametrised power-law fit and the range scan.
#include "analysis/powerlaw_fit.hpp"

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
#include <numeric>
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

// ---------------------------------------------------------------------------------------

void PowerLawFitOptions::validate() const {
  if (phi_j_fixed && !std::isfinite(*phi_j_fixed)) throw std::invalid_argument("phi_j_fixed must be finite");
  if (!(a_min > 0.0) || !(a_max > a_min) || !std::isfinite(a_max))
    throw std::invalid_argument(
        fmt::format("need 0 < a_min < a_max < inf, got a_min = {}, a_max = {}", a_min, a_max));
  if (!std::isfinite(phi_j_lower)) throw std::invalid_argument("phi_j_lower must be finite");
  if (seed_scan && seed_scan_points < 2) throw std::invalid_argument("seed_scan_points must be >= 2");
  if (solver.max_iterations == 0) throw std::invalid_argument("max_iterations must be >= 1");
}

double power_law(const PowerLawParams& q, double phi) {
  const double d = phi - q.phi_j;
  return d > 0.0 ? q.p0 * std::pow(d, q.a) : 0.0;
}

namespace {

// The fitted points in scaled form: x ascending, y / y_scale, sqrt-weights.
struct Points {
  std::vector<double> x, y, sw;
  double y_scale = 1.0;
  double x_min = 0.0, span = 0.0;
};

// Internal parameters. Free phi_J: q = (u, a, v) with phi_J = x_min - exp(u) (always
// below the data, so every d_i > 0) and P0 = y_scale exp(v) > 0. Fixed phi_J: q = (a, v).
struct Model {
  const Points* pts;
  std::optional<double> fixed;

  // ln d_i, exact for the smallest point (ln exp(u) = u) so that u -> -inf stays finite.
  double log_d(std::size_t i, const double* q) const {
    if (fixed) return std::log(pts->x[i] - *fixed);
    const double dx = pts->x[i] - pts->x_min;
    return dx == 0.0 ? q[0] : std::log(dx + std::exp(q[0]));
  }
  double a(const double* q) const { return fixed ? q[0] : q[1]; }
  double v(const double* q) const { return fixed ? q[1] : q[2]; }

  void residuals(std::span<const double> q, std::span<double> r) const {
    for (std::size_t i = 0; i < pts->x.size(); ++i) {
      const double m = std::exp(v(q.data()) + a(q.data()) * log_d(i, q.data()));
      r[i] = pts->sw[i] * (m - pts->y[i]);
    }
  }
  void jacobian(std::span<const double> q, std::span<double> J) const {
    const std::size_t np = fixed ? 2 : 3;
    for (std::size_t i = 0; i < pts->x.size(); ++i) {
      const double L = log_d(i, q.data());
      const double m = pts->sw[i] * std::exp(v(q.data()) + a(q.data()) * L);
      double* row = &J[i * np];
      if (fixed) {
        row[0] = m * L;
        row[1] = m;
      } else {
        // d ln d_i / du = exp(u) / d_i = 1 / (1 + (x_i - x_min) exp(-u)).
        const double dx = pts->x[i] - pts->x_min;
        const double t = dx == 0.0 ? 1.0 : 1.0 / (1.0 + dx * std::exp(-q[0]));
        row[0] = m * a(q.data()) * t;
        row[1] = m * L;
        row[2] = m;
      }
    }
  }
};

// Linear least squares of ln y against ln d: the seed (a, v) for a given phi_J.
std::optional<std::pair<double, double>> loglog_seed(const Points& pts, const std::vector<double>& lnd) {
  const std::size_t n = pts.x.size();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double ly = std::log(pts.y[i]);
    sx += lnd[i];
    sy += ly;
    sxx += lnd[i] * lnd[i];
    sxy += lnd[i] * ly;
  }
  const double nn = static_cast<double>(n);
  const double den = nn * sxx - sx * sx;
  if (!(std::abs(den) > 1e-300)) return std::nullopt;
  const double a = (nn * sxy - sx * sy) / den;
  const double v = (sy - a * sx) / nn;
  if (!std::isfinite(a) || !std::isfinite(v)) return std::nullopt;
  return std::make_pair(a, v);
}

double cost_of(const Model& m, const std::vector<double>& q) {
  std::vector<double> r(m.pts->x.size());
  m.residuals(q, r);
  double c = 0;
  for (double v : r) c += v * v;
  return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
}

}  // namespace

PowerLawFit fit_power_law(std::span<const double> phi, std::span<const double> p,
                          const PowerLawFitOptions& options, std::optional<PowerLawParams> guess) {
  options.validate();
  if (phi.size() != p.size())
    throw std::invalid_argument(
        fmt::format("power-law fit: {} phi values but {} pressures", phi.size(), p.size()));
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (!std::isfinite(phi[i]) || !std::isfinite(p[i]))
      throw std::invalid_argument(
          fmt::format("power-law fit: point {} is not finite (phi = {}, P = {})", i, phi[i], p[i]));

  PowerLawFit out;
  out.phi_j_fixed = options.phi_j_fixed.has_value();
  const std::size_t np = out.phi_j_fixed ? 2 : 3;

  // Usable points: P > 0 (a power law is positive) and, with phi_J fixed, phi > phi_J.
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (p[i] > 0.0 && (!options.phi_j_fixed || phi[i] > *options.phi_j_fixed)) idx.push_back(i);
  out.n_dropped = phi.size() - idx.size();
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return phi[a] < phi[b]; });
  out.n_points = idx.size();
  if (!idx.empty()) {
    out.phi_min = phi[idx.front()];
    out.phi_max = phi[idx.back()];
  }
  std::size_t distinct = idx.empty() ? 0 : 1;
  for (std::size_t k = 1; k < idx.size(); ++k) distinct += phi[idx[k]] > phi[idx[k - 1]];
  if (idx.size() < np || distinct < np) {
    out.status = FitStatus::insufficient_data;
    out.message =
        fmt::format("{} usable points ({} distinct phi) for {} parameters ({} dropped: P <= 0{})", idx.size(),
                    distinct, np, out.n_dropped, out.phi_j_fixed ? " or phi <= phi_J" : "");
    return out;
  }
  out.dof = idx.size() - np;

  Points pts;
  for (std::size_t k : idx) {
    pts.x.push_back(phi[k]);
    pts.y.push_back(p[k]);
  }
  // Scale P to O(1): GSL's gradient test is absolute, and pressures near jamming are ~1e-5.
  pts.y_scale = *std::max_element(pts.y.begin(), pts.y.end());
  for (double& y : pts.y) y /= pts.y_scale;
  for (double y : pts.y) pts.sw.push_back(options.relative_weights ? 1.0 / y : 1.0);
  pts.x_min = pts.x.front();
  pts.span = pts.x.back() - pts.x.front();
  const Model model{&pts, options.phi_j_fixed};

  // Starting points in internal coordinates.
  std::vector<std::vector<double>> starts;
  auto to_internal = [&](const PowerLawParams& g) -> std::optional<std::vector<double>> {
    if (!(g.p0 > 0.0) || !std::isfinite(g.a) || !std::isfinite(g.phi_j)) return std::nullopt;
    const double v = std::log(g.p0 / pts.y_scale);
    if (out.phi_j_fixed) return std::vector<double>{g.a, v};
    // A guess at or above the first point is pulled just below it: the fit cannot start there.
    const double d0 = std::max(pts.x_min - g.phi_j, 1e-3 * pts.span);
    return std::vector<double>{std::log(d0), g.a, v};
  };
  if (guess)
    if (auto s = to_internal(*guess)) starts.push_back(*s);
  if (options.seed_scan || starts.empty()) {
    std::vector<std::pair<double, std::vector<double>>> seeds;
    std::vector<double> lnd(pts.x.size());
    const std::size_t ns = out.phi_j_fixed ? 1 : options.seed_scan_points;
    for (std::size_t s = 0; s < ns; ++s) {
      std::vector<double> q;
      if (out.phi_j_fixed) {
        for (std::size_t i = 0; i < pts.x.size(); ++i) lnd[i] = std::log(pts.x[i] - *options.phi_j_fixed);
      } else {
        const double k = -6.0 + 7.0 * static_cast<double>(s) / static_cast<double>(ns - 1);
        const double u = std::log(pts.span * std::pow(10.0, k));
        for (std::size_t i = 0; i < pts.x.size(); ++i) lnd[i] = model.log_d(i, &u);
        q.push_back(u);
      }
      const auto av = loglog_seed(pts, lnd);
      if (!av) continue;
      q.push_back(av->first);
      q.push_back(av->second);
      seeds.emplace_back(cost_of(model, q), q);
    }
    std::sort(seeds.begin(), seeds.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t s = 0; s < std::min<std::size_t>(2, seeds.size()); ++s)
      starts.push_back(seeds[s].second);
  }
  if (starts.empty()) {  // degenerate data (e.g. every log-log regression singular): a neutral start
    starts.push_back(out.phi_j_fixed ? std::vector<double>{1.0, 0.0}
                                     : std::vector<double>{std::log(pts.span), 1.0, 0.0});
  }

  LeastSquaresProblem prob;
  prob.n_residuals = pts.x.size();
  prob.n_params = np;
  prob.residuals = [&](std::span<const double> q, std::span<double> r) { model.residuals(q, r); };
  prob.jacobian = [&](std::span<const double> q, std::span<double> J) { model.jacobian(q, J); };
  // Far outside the sane region, where the verdict would be did-not-converge anyway: |a|
  // beyond 5 a_max, P0 beyond e^+-300 of the data scale, or phi_J more than 1 below
  // phi_j_lower (power laws creeping towards an exponential take hundreds of iterations).
  const double u_far = std::log(pts.x_min - options.phi_j_lower + 1.0);
  prob.hopeless = [&, u_far](std::span<const double> q) {
    const double a = model.a(q.data()), v = model.v(q.data());
    return std::abs(a) > 5.0 * options.a_max || std::abs(v) > 300.0 || (!options.phi_j_fixed && q[0] > u_far);
  };
  LeastSquaresOptions sopt = options.solver;
  double ynorm = 0;
  for (std::size_t i = 0; i < pts.y.size(); ++i) ynorm += std::pow(pts.y[i] * pts.sw[i], 2);
  sopt.residual_floor = std::max(sopt.residual_floor, 1e-9 * std::sqrt(ynorm));

  // Rank the outcomes: converged < ill-conditioned < did-not-converge, then by chi^2.
  auto rank = [](FitStatus s) {
    return s == FitStatus::converged ? 0 : s == FitStatus::ill_conditioned ? 1 : 2;
  };
  std::optional<LeastSquaresResult> best;
  const std::size_t tried_always = (guess ? 1 : 0) + 1;  // the guess and the best seed
  for (std::size_t k = 0; k < starts.size(); ++k) {
    // The runner-up seed only when nothing has converged yet.
    if (k >= tried_always && best && best->status == FitStatus::converged) break;
    const auto& s = starts[k];
    auto r = solve_least_squares(prob, s, sopt);
    if (!best || rank(r.status) < rank(best->status) ||
        (rank(r.status) == rank(best->status) && r.chi2 < best->chi2))
      best = std::move(r);
  }
  const LeastSquaresResult& ls = *best;
  out.iterations = ls.iterations;
  out.chi2 = ls.chi2 * (options.relative_weights ? 1.0 : pts.y_scale * pts.y_scale);
  out.status = ls.status;
  out.message = ls.message;

  const auto& q = ls.params;
  PowerLawParams par;
  double eu = 0.0;  // exp(u): distance from phi_J to the first point
  if (out.phi_j_fixed) {
    par = {*options.phi_j_fixed, q[0], pts.y_scale * std::exp(q[1])};
  } else {
    eu = std::exp(q[0]);
    par = {pts.x_min - eu, q[1], pts.y_scale * std::exp(q[2])};
  }
  if (!std::isfinite(par.phi_j) || !std::isfinite(par.a) || !std::isfinite(par.p0) || !(par.p0 > 0.0)) {
    out.status = FitStatus::did_not_converge;
    out.message = "parameters ran to non-finite values (" + out.message + ")";
    return out;
  }
  out.params = par;

  // Checks of the physics-side sanity of a numerically clean answer. A verdict of the
  // solver (ill-conditioned) is kept, with the reason added.
  if (out.status != FitStatus::did_not_converge) {
    std::string why;
    if (par.a < options.a_min || par.a > options.a_max)
      why = fmt::format("a = {:.6g} outside the sane range [{}, {}]", par.a, options.a_min, options.a_max);
    else if (!out.phi_j_fixed && par.phi_j < options.phi_j_lower)
      why = fmt::format("phi_J ran away to {:.6g} (below {})", par.phi_j, options.phi_j_lower);
    else if (!out.phi_j_fixed && eu < 1e-9 * std::max(pts.span, 1e-300))
      why = fmt::format("phi_J pinned to the first fitted point ({:.9g}): the data want phi_J above it",
                        pts.x_min);
    if (!why.empty()) {
      if (out.status == FitStatus::converged) {
        out.status = FitStatus::did_not_converge;
        out.message = why;
      } else {
        out.message += "; " + why;
      }
    }
  }
  if (out.status == FitStatus::did_not_converge) return out;

  // Covariance of (phi_J, a, P0) = G C G^T, G the Jacobian of the reparametrisation:
  // d phi_J / du = -exp(u), d a / d a = 1, d P0 / dv = P0; scaled by chi^2/dof.
  const Eigen::MatrixXd& C = ls.covariance;
  if (C.rows() == static_cast<Eigen::Index>(np) && C.allFinite()) {
    Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
    Eigen::MatrixXd Cint = Eigen::MatrixXd::Zero(3, 3);
    if (out.phi_j_fixed) {
      Cint.block(1, 1, 2, 2) = C;
    } else {
      Cint = C;
    }
    G(0, 0) = -eu;
    G(1, 1) = 1.0;
    G(2, 2) = par.p0;
    if (out.dof > 0) {
      const double s2 = ls.chi2 / static_cast<double>(out.dof);
      const Eigen::Matrix3d cov = s2 * (G * Cint * G.transpose());
      if (cov.allFinite() && cov.diagonal().minCoeff() >= 0.0) {
        out.covariance = cov;
        out.errors = PowerLawParams{std::sqrt(cov(0, 0)), std::sqrt(cov(1, 1)), std::sqrt(cov(2, 2))};
      } else if (out.status == FitStatus::converged) {
        out.status = FitStatus::ill_conditioned;
        out.message = "covariance not finite";
      }
    }
  }
  if (out.status == FitStatus::converged && out.errors && out.errors->a > std::abs(par.a)) {
    out.status = FitStatus::ill_conditioned;
    out.message =
        fmt::format("a undetermined: standard error {:.3g} exceeds |a| = {:.3g}", out.errors->a, par.a);
  }
  if (out.status == FitStatus::converged && out.dof == 0) out.message += "; dof = 0: no standard errors";
  return out;
}

// ---------------------------------------------------------------------------------------

void RangeScanOptions::validate() const {
  fit.validate();
  const std::size_t np = fit.phi_j_fixed ? 2 : 3;
  if (n_min < np)
    throw std::invalid_argument(fmt::format("n_min must be >= {} (the number of parameters)", np));
  if (n_max != 0 && n_max < n_min) throw std::invalid_argument("n_max must be 0 (all) or >= n_min");
  if (!(plateau_ratio > 1.0) || !std::isfinite(plateau_ratio))
    throw std::invalid_argument("plateau_ratio must be > 1");
  if (!(p_floor >= 0.0 && p_floor < 1.0)) throw std::invalid_argument("p_floor must lie in [0, 1)");
  if (plateau_min_fits < 2) throw std::invalid_argument("plateau_min_fits must be >= 2");
  if (phi_start && !std::isfinite(*phi_start)) throw std::invalid_argument("phi_start must be finite");
  if (forced_n && forced_phi_max)
    throw std::invalid_argument("force either the number of points or phi_max, not both");
  if (forced_n && *forced_n < np)
    throw std::invalid_argument(fmt::format("a forced range needs >= {} points", np));
  if (forced_phi_max && !std::isfinite(*forced_phi_max))
    throw std::invalid_argument("forced phi_max must be finite");
}

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

}  // namespace

namespace {
RangeScan scan_and_choose(std::span<const double> phi, std::span<const double> p,
                          const RangeScanOptions& options);
}

RangeScan scan_fit_range(std::span<const double> phi, std::span<const double> p,
                         const RangeScanOptions& options) {
  RangeScan scan = scan_and_choose(phi, p, options);
  if (!scan.skipped.empty())
    scan.choice +=
        fmt::format("; {} point(s) at the lower edge skipped as below jamming (phi {:.6g} .. {:.6g})",
                    scan.skipped.size(), scan.skipped.front(), scan.skipped.back());
  return scan;
}

namespace {
RangeScan scan_and_choose(std::span<const double> phi, std::span<const double> p,
                          const RangeScanOptions& options) {
  options.validate();
  if (phi.size() != p.size())
    throw std::invalid_argument(
        fmt::format("range scan: {} phi values but {} pressures", phi.size(), p.size()));
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (!std::isfinite(phi[i]) || !std::isfinite(p[i]))
      throw std::invalid_argument(
          fmt::format("range scan: point {} is not finite (phi = {}, P = {})", i, phi[i], p[i]));

  std::vector<std::size_t> order(phi.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return phi[a] < phi[b]; });
  double lower = -std::numeric_limits<double>::infinity();
  if (options.phi_start) lower = *options.phi_start;
  if (options.fit.phi_j_fixed) lower = std::max(lower, *options.fit.phi_j_fixed);
  // The jammed side is where P > 0 all the way up: skip everything up to the last P <= 0
  // (or at most p_floor of the largest P).
  double pmax = 0.0;
  for (std::size_t k : order)
    if (phi[k] > lower) pmax = std::max(pmax, p[k]);
  const double floor = options.p_floor * pmax;
  std::vector<double> x, y;
  for (std::size_t k : order) {
    if (!(phi[k] > lower)) continue;
    if (!(p[k] > floor)) {
      x.clear();
      y.clear();
      continue;
    }
    x.push_back(phi[k]);
    y.push_back(p[k]);
  }
  RangeScan scan;
  // Lower-edge cleaning (see RangeScanOptions::max_skipped).
  if (!options.fit.phi_j_fixed) {
    const std::size_t m = std::max<std::size_t>(2 * options.n_min, 8);
    while (scan.skipped.size() < options.max_skipped && x.size() > m + 1) {
      const auto f = fit_power_law(std::span(x).subspan(1, m), std::span(y).subspan(1, m), options.fit);
      if (!f.params || f.status == FitStatus::did_not_converge || f.params->phi_j < x.front()) break;
      scan.skipped.push_back(x.front());
      x.erase(x.begin());
      y.erase(y.begin());
    }
  }
  scan.n_available = x.size();
  scan.phi_first = x.empty() ? 0.0 : x.front();
  const std::size_t n_last = options.n_max ? std::min(options.n_max, x.size()) : x.size();

  std::optional<PowerLawParams> warm;
  for (std::size_t n = options.n_min; n <= n_last; ++n) {
    RangeScanRow row;
    row.n = n;
    row.phi_max = x[n - 1];
    row.fit = fit_power_law(std::span(x).first(n), std::span(y).first(n), options.fit, warm);
    if (row.fit.params && row.fit.status == FitStatus::converged) warm = row.fit.params;
    scan.rows.push_back(std::move(row));
  }
  if (scan.rows.empty()) {
    scan.choice =
        fmt::format("no fit: {} points above phi = {:.6g} (need {})", x.size(), lower, options.n_min);
    return scan;
  }

  if (options.forced_n || options.forced_phi_max) {
    for (std::size_t k = 0; k < scan.rows.size(); ++k) {
      const bool hit =
          options.forced_n
              ? scan.rows[k].n == *options.forced_n
              : (scan.rows[k].phi_max <= *options.forced_phi_max &&
                 (k + 1 == scan.rows.size() || scan.rows[k + 1].phi_max > *options.forced_phi_max));
      if (hit) {
        scan.chosen = k;
        scan.choice = options.forced_n ? fmt::format("forced: n = {}", *options.forced_n)
                                       : fmt::format("forced: phi_max <= {}", *options.forced_phi_max);
        return scan;
      }
    }
    scan.choice = options.forced_n ? fmt::format("forced n = {} not available ({} to {} points)",
                                                 *options.forced_n, scan.rows.front().n, scan.rows.back().n)
                                   : fmt::format("forced phi_max = {} below the first fit ({:.6g})",
                                                 *options.forced_phi_max, scan.rows.front().phi_max);
    return scan;
  }

  // Plateau criterion (see RangeScanOptions).
  auto usable = [](const RangeScanRow& r) { return r.fit.status == FitStatus::converged && r.fit.dof >= 1; };
  std::optional<double> best_s;
  std::size_t best_k = 0;
  for (std::size_t k = 0; k < scan.rows.size(); ++k) {
    const std::size_t n0 = scan.rows[k].n;
    const auto n1 =
        std::max(n0 + options.plateau_min_fits - 1,
                 static_cast<std::size_t>(std::floor(options.plateau_ratio * static_cast<double>(n0))));
    if (n1 > scan.rows.back().n) break;  // the window must lie inside the scan
    std::vector<double> as, pjs, lps, dist;
    std::size_t in_window = 0;
    for (std::size_t j = k; j < scan.rows.size() && scan.rows[j].n <= n1; ++j) {
      ++in_window;
      if (!usable(scan.rows[j])) continue;
      const auto& q = *scan.rows[j].fit.params;
      as.push_back(q.a);
      pjs.push_back(q.phi_j);
      lps.push_back(std::log(q.p0));
      dist.push_back(scan.rows[j].phi_max - q.phi_j);
    }
    if (as.size() < options.plateau_min_fits || 2 * as.size() < in_window) continue;
    auto range = [](const std::vector<double>& v) {
      const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
      return *hi - *lo;
    };
    double s = range(as) / std::abs(median(as)) + range(lps);
    if (!options.fit.phi_j_fixed) s += range(pjs) / median(dist);
    if (!std::isfinite(s)) continue;
    scan.rows[k].sensitivity = s;
    if (!best_s || s < *best_s) {
      best_s = s;
      best_k = k;
    }
  }
  if (best_s) {
    const std::size_t n0 = scan.rows[best_k].n;
    const auto n1 =
        std::max(n0 + options.plateau_min_fits - 1,
                 static_cast<std::size_t>(std::floor(options.plateau_ratio * static_cast<double>(n0))));
    const double target = static_cast<double>(n0) * std::sqrt(options.plateau_ratio);
    std::optional<std::size_t> pick;
    for (std::size_t j = best_k; j < scan.rows.size() && scan.rows[j].n <= n1; ++j)
      if (usable(scan.rows[j]) && (!pick || std::abs(static_cast<double>(scan.rows[j].n) - target) <
                                                std::abs(static_cast<double>(scan.rows[*pick].n) - target)))
        pick = j;
    scan.chosen = pick;
    scan.choice = fmt::format(
        "plateau: fits n = {}..{} (phi_max {:.6g}..{:.6g}) vary least, S = {:.3g} "
        "(S = range(a)/|a| + range(phi_J)/(phi_max - phi_J) + range(ln P0)); chosen n = {}",
        n0, n1, scan.rows[best_k].phi_max,
        scan.rows[std::min(scan.rows.size() - 1, best_k + (n1 - n0))].phi_max, *best_s, scan.rows[*pick].n);
    return scan;
  }
  // No window qualifies (too few converged fits): fall back to the longest converged fit.
  for (std::size_t k = scan.rows.size(); k-- > 0;)
    if (scan.rows[k].fit.status == FitStatus::converged) {
      scan.chosen = k;
      scan.choice = fmt::format(
          "no plateau window ({} or more converged fits with dof >= 1 needed): longest converged fit, n = {}",
          options.plateau_min_fits, scan.rows[k].n);
      return scan;
    }
  scan.choice = "no fit converged";
  return scan;
}
}  // namespace

}  // namespace jamlines::analysis
