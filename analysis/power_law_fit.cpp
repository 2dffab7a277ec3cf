// power_law_fit: the reparametrised power law, its seeds and the checks of the result.
#include "analysis/power_law_fit.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

namespace jamlines::analysis {

void PowerLawFitOptions::validate() const {
  if (phi_j_fixed && !std::isfinite(*phi_j_fixed)) throw std::invalid_argument("phi_j_fixed must be finite");
  if (!(a_min > 0.0) || !(a_max > a_min) || !std::isfinite(a_max))
    throw std::invalid_argument(
        fmt::format("need 0 < a_min < a_max < inf, got a_min = {}, a_max = {}", a_min, a_max));
  if (!std::isfinite(phi_j_lower)) throw std::invalid_argument("phi_j_lower must be finite");
  if (seed_scan && seed_scan_points < 2) throw std::invalid_argument("seed_scan_points must be >= 2");
  if (solver.max_iterations == 0) throw std::invalid_argument("max_iterations must be >= 1");
  if (a_prior && (!std::isfinite(a_prior->mean) || !(a_prior->sigma > 0.0) || !std::isfinite(a_prior->sigma)))
    throw std::invalid_argument("a_prior needs a finite mean and a finite sigma > 0");
  if (phi_j_min && (!std::isfinite(*phi_j_min) || phi_j_fixed))
    throw std::invalid_argument("phi_j_min must be finite, and is for a free phi_J only");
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
  // The prior on a as the residual prior_w (a - prior_mean), after the data's residuals.
  std::optional<double> prior_w;
  double prior_mean = 0.0;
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

  std::size_t n_residuals() const { return pts->x.size() + (pts->prior_w ? 1 : 0); }

  void residuals(std::span<const double> q, std::span<double> r) const {
    for (std::size_t i = 0; i < pts->x.size(); ++i) {
      const double m = std::exp(v(q.data()) + a(q.data()) * log_d(i, q.data()));
      r[i] = pts->sw[i] * (m - pts->y[i]);
    }
    if (pts->prior_w) r[pts->x.size()] = *pts->prior_w * (a(q.data()) - pts->prior_mean);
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
    if (pts->prior_w) {  // prior row: d/da only
      double* row = &J[pts->x.size() * np];
      for (std::size_t j = 0; j < np; ++j) row[j] = 0.0;
      row[fixed ? 0 : 1] = *pts->prior_w;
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
  std::vector<double> r(m.n_residuals());
  m.residuals(q, r);
  double c = 0;
  for (double v : r) c += v * v;
  return std::isfinite(c) ? c : std::numeric_limits<double>::infinity();
}

}  // namespace

namespace {
PowerLawFit fit_unbounded(std::span<const double> phi, std::span<const double> p,
                          const PowerLawFitOptions& options, std::optional<PowerLawParams> guess);
}

// A lower bound on phi_J, the active-set way: the free optimum when it respects the bound,
// else the optimum on the bound (phi_J fixed there).
PowerLawFit fit_power_law(std::span<const double> phi, std::span<const double> p,
                          const PowerLawFitOptions& options, std::optional<PowerLawParams> guess) {
  options.validate();
  if (!options.phi_j_min) return fit_unbounded(phi, p, options, guess);
  PowerLawFitOptions free = options;
  free.phi_j_min.reset();
  PowerLawFit f = fit_unbounded(phi, p, free, guess);
  if (!f.params || f.params->phi_j >= *options.phi_j_min) return f;
  PowerLawFitOptions on_bound = free;
  on_bound.phi_j_fixed = options.phi_j_min;
  const double wanted = f.params->phi_j;
  f = fit_unbounded(phi, p, on_bound, guess);
  f.phi_j_at_bound = true;
  f.message += fmt::format("; phi_J held at its lower bound {:.6g} (the free fit wanted {:.6g})",
                           *options.phi_j_min, wanted);
  return f;
}

namespace {
PowerLawFit fit_unbounded(std::span<const double> phi, std::span<const double> p,
                          const PowerLawFitOptions& options, std::optional<PowerLawParams> guess) {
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
  // The prior's weight: the residual scale of the same points fitted without it.
  double noise2 = 0.0;  // s^2 in scaled residual units, set for a prior fit
  if (options.a_prior) {
    PowerLawFitOptions plain = options;
    plain.a_prior.reset();
    const auto f0 = fit_power_law(phi, p, plain, guess);
    const double to_scaled = options.relative_weights ? 1.0 : 1.0 / (pts.y_scale * pts.y_scale);
    noise2 = f0.dof > 0 ? f0.chi2 * to_scaled / static_cast<double>(f0.dof) : 0.0;
    if (!(noise2 > 0.0) || !std::isfinite(noise2)) {
      out.status = FitStatus::insufficient_data;
      out.message = fmt::format("the prior on a needs the residual scale of a fit without it ({}: {})",
                                to_string(f0.status), f0.message);
      return out;
    }
    pts.prior_w = std::sqrt(noise2) / options.a_prior->sigma;
    pts.prior_mean = options.a_prior->mean;
    out.a_prior_used = true;
  }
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
  prob.n_residuals = model.n_residuals();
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
  out.chi2 = ls.chi2 * (options.relative_weights ? 1.0 : pts.y_scale * pts.y_scale);  // prior term included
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
      const double s2 = options.a_prior ? noise2 : ls.chi2 / static_cast<double>(out.dof);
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
}  // namespace

}  // namespace jamlines::analysis
