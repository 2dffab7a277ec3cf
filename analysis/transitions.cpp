// transitions: derivative peaks of n_L and n_S, the second-transition criterion, and the
// jammed-side values at each transition.
#include "analysis/transitions.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "analysis/derivative.hpp"

namespace jamlines::analysis {

void TransitionOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::invalid_argument(fmt::format("{} must be > 0, got {}", name, v));
  };
  positive(jammed_side_window, "jammed_side_window");
  positive(significance, "significance");
  positive(prominence_window, "prominence_window");
  if (!(separation >= 0.0) || !std::isfinite(separation))
    throw std::invalid_argument("separation must be >= 0");
  if (!(noise_floor_l >= 0.0) || !(noise_floor_s >= 0.0))
    throw std::invalid_argument("noise floors must be >= 0");
  if (!(duplicate_tol >= 0.0)) throw std::invalid_argument("duplicate_tol must be >= 0");
}

namespace {

// r_i = (y_i - linear interpolation of its neighbours) / sqrt(1 + a^2 + b^2) for the interior
// points (index i - 1): for white noise of variance s^2 each has variance s^2.
std::vector<double> normalised_residuals(std::span<const double> x, std::span<const double> y) {
  std::vector<double> r;
  for (std::size_t i = 1; i + 1 < x.size(); ++i) {
    const double a = (x[i] - x[i - 1]) / (x[i + 1] - x[i - 1]), b = 1.0 - a;
    r.push_back(std::abs(y[i] - (b * y[i - 1] + a * y[i + 1])) / std::sqrt(1.0 + a * a + b * b));
  }
  return r;
}

// Trimmed RMS: the largest 10 % of |r| (jumps, kinks) are left out and the RMS of the rest
// is scaled to a Gaussian sigma (E[r^2 | |r| < 1.645 s] = 0.6231 s^2). Unlike the median
// of |r| it does not vanish for quantised n (n = N~/N), where most residuals are 0.
double trimmed_sigma(std::vector<double> r) {
  if (r.empty()) return 0.0;
  std::sort(r.begin(), r.end());
  const std::size_t keep = std::max<std::size_t>(1, (r.size() * 9 + 9) / 10);
  double ss = 0.0;
  for (std::size_t i = 0; i < keep; ++i) ss += r[i] * r[i];
  return std::sqrt(ss / static_cast<double>(keep) / 0.6231);
}

}  // namespace

double estimate_noise(std::span<const double> x, std::span<const double> y, double floor) {
  return std::max(trimmed_sigma(normalised_residuals(x, y)), floor);
}

std::optional<JammedSideValue> jammed_side_value(std::span<const double> phi, std::span<const double> y,
                                                 double phi_j, double window, double exclude_up_to) {
  const double lower = std::max(phi_j, exclude_up_to);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  std::size_t n = 0;
  double only = 0.0;
  for (std::size_t i = 0; i < phi.size(); ++i) {
    if (!(phi[i] > lower && phi[i] <= phi_j + window) || !std::isfinite(y[i])) continue;
    const double dx = phi[i] - phi_j;
    sx += dx;
    sy += y[i];
    sxx += dx * dx;
    sxy += dx * y[i];
    only = y[i];
    ++n;
  }
  if (n == 0) return std::nullopt;
  if (n == 1) return JammedSideValue{only, 1, false};
  const double nn = static_cast<double>(n);
  const double den = nn * sxx - sx * sx;
  if (!(den > 0.0)) return JammedSideValue{sy / nn, n, false};
  // Linear least squares y = c0 + c1 (phi - phi_J): the intercept c0 is the value at phi_J.
  const double c1 = (nn * sxy - sx * sy) / den;
  return JammedSideValue{(sy - c1 * sx) / nn, n, true};
}

namespace {

struct Curve {
  const std::vector<double>* phi;
  const std::vector<FivePointStencil>* stencils;
  std::vector<double> d, noise;
  double noise_n = 0.0;          // standard deviation of the white noise of n (whole branch)
  std::vector<double> residual;  // normalised residuals of n, index i - 1 for point i
};

// Noise of n near point i: the trimmed RMS of the residuals within +-window in phi, with the
// whole peak left out (every point from its left base to its right base, and at least its core
// +-max(half-widths, 3 points)); never below the branch's value; the branch's value when fewer
// than 8 residuals remain. Fluctuations are not uniform along a branch (rearrangements cluster
// just above jamming), so a peak must stand out from the noise around it; but a broad jump of n
// is made of rearrangements too, and counting those (the peak itself) as noise would hide it.
double local_noise(const Curve& c, std::size_t i, double window, double exclude_lo, double exclude_hi) {
  const auto& x = *c.phi;
  std::vector<double> r;
  for (std::size_t j = 1; j + 1 < x.size(); ++j) {
    if (std::abs(x[j] - x[i]) > window || (x[j] >= exclude_lo && x[j] <= exclude_hi)) continue;
    r.push_back(c.residual[j - 1]);
  }
  return r.size() >= 8 ? std::max(c.noise_n, trimmed_sigma(std::move(r))) : c.noise_n;
}

// Standard deviation of d_i - d_b for white noise of n: the two stencils may overlap.
double difference_noise(const Curve& c, std::size_t i, std::size_t b, double noise_n) {
  const auto& si = (*c.stencils)[i];
  const auto& sb = (*c.stencils)[b];
  std::vector<std::pair<std::size_t, double>> w;
  for (std::size_t k = 0; k < 5; ++k) w.emplace_back(si.first + k, si.w[k]);
  for (std::size_t k = 0; k < 5; ++k) {
    const std::size_t idx = sb.first + k;
    auto it = std::find_if(w.begin(), w.end(), [&](const auto& e) { return e.first == idx; });
    if (it != w.end())
      it->second -= sb.w[k];
    else
      w.emplace_back(idx, -sb.w[k]);
  }
  double s = 0.0;
  for (const auto& e : w) s += e.second * e.second;
  return noise_n * std::sqrt(s);
}

DerivativePeak describe_peak(const Curve& c, std::size_t i, double window) {
  const auto& x = *c.phi;
  const auto& d = c.d;
  const std::size_t n = d.size();
  DerivativePeak p;
  p.index = i;
  p.phi_grid = x[i];
  p.phi = x[i];
  p.height = d[i];
  p.at_edge = i < 2 || i + 2 >= n;
  if (i > 0 && i + 1 < n) {
    // Vertex of the parabola through (x_{i-1}, x_i, x_{i+1}) on a non-uniform grid.
    const double h1 = x[i] - x[i - 1], h2 = x[i + 1] - x[i];
    const double s1 = (d[i] - d[i - 1]) / h1, s2 = (d[i + 1] - d[i]) / h2;
    const double curv = (s2 - s1) / (h1 + h2);  // half the second derivative
    if (curv < 0.0) {
      const double mid1 = x[i] - 0.5 * h1;  // where the slope s1 applies
      const double vertex = mid1 - s1 / (2.0 * curv);
      p.phi = std::clamp(vertex, x[i - 1], x[i + 1]);
    }
  }
  // Prominence: height above the higher of the lowest points on either side, searched
  // until a higher point or the window edge.
  std::optional<std::size_t> lmin, rmin;  // indices of the lowest points
  for (std::size_t j = i; j-- > 0 && x[i] - x[j] <= window;) {
    if (d[j] > d[i]) break;
    if (!lmin || d[j] < d[*lmin]) lmin = j;
  }
  for (std::size_t j = i + 1; j < n && x[j] - x[i] <= window; ++j) {
    if (d[j] > d[i]) break;
    if (!rmin || d[j] < d[*rmin]) rmin = j;
  }
  std::optional<std::size_t> base;
  if (lmin && rmin)
    base = d[*lmin] >= d[*rmin] ? lmin : rmin;
  else
    base = lmin ? lmin : rmin;
  p.prominence = base ? d[i] - d[*base] : 0.0;
  // Width at half prominence, crossings interpolated linearly.
  const double level = d[i] - 0.5 * p.prominence;
  if (p.prominence > 0.0) {
    for (std::size_t j = i; j-- > 0;)
      if (d[j] < level) {
        const double t = (level - d[j]) / (d[j + 1] - d[j]);
        p.left_half = x[i] - (x[j] + t * (x[j + 1] - x[j]));
        break;
      }
    for (std::size_t j = i + 1; j < n; ++j)
      if (d[j] < level) {
        const double t = (d[j - 1] - level) / (d[j - 1] - d[j]);
        p.right_half = (x[j - 1] + t * (x[j] - x[j - 1])) - x[i];
        break;
      }
    if (p.left_half && p.right_half) p.fwhm = *p.left_half + *p.right_half;
  }
  // The noise of the prominence d_i - d_base, exact for white noise of n (the stencils of
  // peak and base may share nodes; the five-point derivative of noise is anti-correlated at
  // lag 2, so this is ~1.7 x the noise of d_i alone for a nearby base).
  const double spacing3 = 3.0 * (x[std::min(i + 1, n - 1)] - x[i > 0 ? i - 1 : 0]) / 2.0;
  const double core = std::max({p.left_half.value_or(0.0), p.right_half.value_or(0.0), spacing3});
  const double lo = std::min(x[i] - core, lmin ? x[*lmin] : x[i]);
  const double hi = std::max(x[i] + core, rmin ? x[*rmin] : x[i]);
  p.noise_n = local_noise(c, i, window, lo, hi);
  p.noise = base ? difference_noise(c, i, *base, p.noise_n) : c.noise[i] * p.noise_n / c.noise_n;
  p.significance = p.noise > 0.0 ? p.prominence / p.noise : 0.0;
  return p;
}

std::size_t argmax(const std::vector<double>& d) {
  return static_cast<std::size_t>(std::max_element(d.begin(), d.end()) - d.begin());
}

std::vector<std::size_t> local_maxima(const std::vector<double>& d) {
  std::vector<std::size_t> m;
  for (std::size_t i = 1; i + 1 < d.size(); ++i)
    if (d[i] > d[i - 1] && d[i] >= d[i + 1]) m.push_back(i);
  return m;
}

}  // namespace

TransitionResult find_transitions(const TransitionInput& in, const TransitionOptions& options) {
  options.validate();
  const std::size_t n_in = in.phi.size();
  auto check_len = [&](const std::vector<double>& v, const std::string& name, bool optional) {
    if (optional && v.empty()) return;
    if (v.size() != n_in)
      throw std::invalid_argument(
          fmt::format("transitions: {} has {} values for {} frames", name, v.size(), n_in));
  };
  check_len(in.n_l, "n_L", true);
  check_len(in.n_s, "n_S", true);
  check_len(in.time, "time", true);
  check_len(in.e_kin, "E_kin", true);
  check_len(in.e_pot, "E_pot", true);
  for (const auto& [name, v] : in.quantities) check_len(v, name, false);
  auto present = [&](const std::vector<double>& v, const char* name) {
    if (v.empty()) return false;
    const auto nan =
        static_cast<std::size_t>(std::count_if(v.begin(), v.end(), [](double t) { return std::isnan(t); }));
    if (nan == v.size()) return false;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        throw std::invalid_argument(fmt::format("transitions: {} is not finite at entry {}", name, i));
    return true;
  };
  for (std::size_t i = 0; i < n_in; ++i)
    if (!std::isfinite(in.phi[i]))
      throw std::invalid_argument(fmt::format("transitions: phi is not finite at entry {}", i));
  const bool has_l = present(in.n_l, "n_L"), has_s = present(in.n_s, "n_S");
  if (!has_l && !has_s) throw std::invalid_argument("transitions: neither n_L nor n_S is given");

  // Sort by phi (the unloading branch runs downwards in time) and drop repeated states.
  std::vector<std::size_t> order(n_in);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return in.phi[a] < in.phi[b]; });
  std::vector<std::size_t> keep;
  for (std::size_t k : order)
    if (keep.empty() || in.phi[k] - in.phi[keep.back()] > options.duplicate_tol) keep.push_back(k);
  TransitionResult res;
  res.duplicates_dropped = n_in - keep.size();
  if (keep.size() < 5)
    throw std::invalid_argument(
        fmt::format("transitions: {} distinct unloading frames, need at least 5", keep.size()));
  auto gather = [&](const std::vector<double>& v) {
    std::vector<double> o;
    if (v.empty()) return o;
    for (std::size_t k : keep) o.push_back(v[k]);
    return o;
  };
  res.phi = gather(in.phi);
  const auto stencils = five_point_stencils(res.phi);
  std::vector<double> norm_w(stencils.size());  // |w|_2: white noise of n -> noise of dn/dphi
  for (std::size_t i = 0; i < stencils.size(); ++i) {
    double s = 0;
    for (double w : stencils[i].w) s += w * w;
    norm_w[i] = std::sqrt(s);
  }
  auto make_curve = [&](const std::vector<double>& n, double floor, double& noise_n, std::vector<double>& d,
                        std::vector<double>& nd) {
    const auto y = gather(n);
    d = apply_stencils(stencils, y);
    noise_n = estimate_noise(res.phi, y, floor);
    nd.resize(d.size());
    for (std::size_t i = 0; i < d.size(); ++i) nd[i] = noise_n * norm_w[i];
    return Curve{&res.phi, &stencils, d, nd, noise_n, normalised_residuals(res.phi, y)};
  };
  std::optional<Curve> cl, cs;
  if (has_l) cl = make_curve(in.n_l, options.noise_floor_l, res.noise_n_l, res.dn_l, res.noise_dn_l);
  if (has_s) cs = make_curve(in.n_s, options.noise_floor_s, res.noise_n_s, res.dn_s, res.noise_dn_s);

  auto significant_peaks = [&](const Curve& c) {
    std::vector<DerivativePeak> v;
    for (std::size_t i : local_maxima(c.d)) {
      auto p = describe_peak(c, i, options.prominence_window);
      if (p.significance >= options.significance) v.push_back(p);
    }
    return v;
  };
  if (cl) {
    res.main_l = describe_peak(*cl, argmax(cl->d), options.prominence_window);
    res.peaks_l = significant_peaks(*cl);
  }
  if (cs) {
    res.main_s = describe_peak(*cs, argmax(cs->d), options.prominence_window);
    res.peaks_s = significant_peaks(*cs);
  }

  // Quantities at a transition, from the jammed side (SPEC.md 5).
  std::vector<std::pair<std::string, std::vector<double>>> q;
  for (const auto& [name, v] : in.quantities) q.emplace_back(name, gather(v));
  const auto time = gather(in.time), ek = gather(in.e_kin), ep = gather(in.e_pot);
  auto make_transition = [&](const std::string& species, const DerivativePeak& p) {
    Transition t;
    t.species = species;
    t.peak = p;
    t.phi_j = p.phi;
    t.window_inside_jump = !p.right_half || *p.right_half > 0.5 * options.jammed_side_window;
    // The peak's grid frame is mid-jump: never part of the jammed side, even when the refined
    // phi_J lies just below it.
    const double exclude = p.phi_grid;
    for (const auto& [name, v] : q)
      t.at.emplace_back(name, jammed_side_value(res.phi, v, t.phi_j, options.jammed_side_window, exclude));
    const auto upper = [&](double x) {
      return static_cast<std::size_t>(std::upper_bound(res.phi.begin(), res.phi.end(), x) - res.phi.begin());
    };
    const std::size_t bracket = upper(t.phi_j);
    if (!time.empty() && bracket > 0 && bracket < res.phi.size()) {
      const double s = (t.phi_j - res.phi[bracket - 1]) / (res.phi[bracket] - res.phi[bracket - 1]);
      t.time = time[bracket - 1] + s * (time[bracket] - time[bracket - 1]);
    }
    const std::size_t above = upper(std::max(t.phi_j, exclude));  // first jammed-side frame
    if (!ek.empty() && !ep.empty() && above < res.phi.size() && std::isfinite(ek[above]) &&
        std::isfinite(ep[above]) && ep[above] > 0.0) {
      t.energy_ratio = ek[above] / ep[above];
      t.energy_ratio_phi = res.phi[above];
    }
    return t;
  };

  if (!cl) {  // only small particles: one transition, from n_S
    res.first = make_transition("S", *res.main_s);
    res.second_verdict = "no second transition: one species only";
    return res;
  }
  res.first = make_transition("L", *res.main_l);
  if (!cs) {
    res.second_verdict = "no second transition: one species only";
    return res;
  }

  // Second transition: a significant n_S peak above the first transition, resolved from it.
  const DerivativePeak& first = *res.main_l;
  std::optional<DerivativePeak> best;
  std::string nearest_miss;
  double miss_sig = -1.0;
  for (std::size_t i : local_maxima(cs->d)) {
    if (!(res.phi[i] > first.phi)) continue;
    const auto p = describe_peak(*cs, i, options.prominence_window);
    const double gap = p.phi - first.phi;
    const bool resolved = first.right_half && p.left_half &&
                          gap >= options.separation * (*first.right_half + *p.left_half) &&
                          i >= first.index + options.min_separation_points;
    const bool significant = p.significance >= options.significance;
    if (significant && resolved) {
      if (!best || p.prominence > best->prominence) best = p;
    } else if (p.significance > miss_sig) {
      miss_sig = p.significance;
      nearest_miss =
          fmt::format("largest other n_S peak: {:.3g} sigma at phi = {:.5f}{}", p.significance, p.phi,
                      significant && !resolved ? " (not resolved from the first transition)" : "");
    }
  }
  const std::string rule = fmt::format(
      "criterion: an n_S derivative peak above phi_J1 with prominence (above the higher of its two bases, "
      "searched within +-{1} in phi) >= {0} sigma of its noise, that noise from the noise of n_S within +-{1} "
      "in phi of the peak with the whole peak (base to base, at least its half-widths and 3 points) left "
      "out (trimmed RMS of the residuals from the linear interpolation of neighbouring points; the whole "
      "branch's value if that is larger or fewer than 8 points remain), separated from the n_L peak by >= "
      "{2} x (its right + the n_S peak's left half-width at half prominence) and >= {3} grid points",
      options.significance, options.prominence_window, options.separation, options.min_separation_points);
  if (best) {
    res.second = make_transition("S", *best);
    res.second_verdict = fmt::format(
        "second transition at phi = {:.5f}: n_S peak {:.3g} sigma above the noise, {:.4f} above "
        "the first; {}",
        best->phi, best->significance, best->phi - first.phi, rule);
  } else {
    res.second_verdict = fmt::format("no second transition{}; {}",
                                     nearest_miss.empty() ? "" : " (" + nearest_miss + ")", rule);
  }
  return res;
}

}  // namespace jamlines::analysis
