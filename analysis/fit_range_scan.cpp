// fit_range_scan: the scan over fit ranges and the plateau choice.
#include "analysis/fit_range_scan.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace jamlines::analysis {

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
  if (must_cover && !std::isfinite(*must_cover)) throw std::invalid_argument("must_cover must be finite");
  if (phi_max_limit && !std::isfinite(*phi_max_limit))
    throw std::invalid_argument("phi_max_limit must be finite");
}

std::optional<double> ErrorParts::total() const {
  return stat ? std::optional(std::hypot(*stat, sys)) : std::nullopt;
}

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

bool usable(const RangeScanRow& r) {
  return r.fit.status == FitStatus::converged && r.fit.dof >= 1;
}

bool covers(const RangeScanRow& r, const RangeScanOptions& o) {
  return !o.must_cover || (r.fit.phi_min <= *o.must_cover && *o.must_cover <= r.phi_max);
}

void check_input(std::span<const double> phi, std::span<const double> p) {
  if (phi.size() != p.size())
    throw std::invalid_argument(
        fmt::format("range scan: {} phi values but {} pressures", phi.size(), p.size()));
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (!std::isfinite(phi[i]) || !std::isfinite(p[i]))
      throw std::invalid_argument(
          fmt::format("range scan: point {} is not finite (phi = {}, P = {})", i, phi[i], p[i]));
}

double lower_edge(const RangeScanOptions& o) {
  double lower = o.phi_start ? *o.phi_start : -std::numeric_limits<double>::infinity();
  return o.fit.phi_j_fixed ? std::max(lower, *o.fit.phi_j_fixed) : lower;
}

// The candidate points, ascending: above the lower edge and the last point with P <= p_floor
// max P (the jammed side is where P > 0 all the way up), at most phi_max_limit.
void jammed_side(std::span<const double> phi, std::span<const double> p, const RangeScanOptions& o,
                 std::vector<double>& x, std::vector<double>& y, RangeScan& scan) {
  std::vector<std::size_t> order(phi.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return phi[a] < phi[b]; });
  const double lower = lower_edge(o);
  const double upper = o.phi_max_limit ? *o.phi_max_limit : std::numeric_limits<double>::infinity();
  double pmax = 0.0;  // over the whole branch above the edge: a part's own scale, whatever the cap
  for (std::size_t k : order)
    if (phi[k] > lower) pmax = std::max(pmax, p[k]);
  const double floor = o.p_floor * pmax;
  for (std::size_t k : order)
    if (phi[k] > lower && !(p[k] > floor)) scan.last_unjammed_phi = phi[k];
  const double start = scan.last_unjammed_phi.value_or(lower);
  for (std::size_t k : order)
    if (phi[k] > start && phi[k] <= upper) {
      x.push_back(phi[k]);
      y.push_back(p[k]);
    }
}

// Lower-edge cleaning (see RangeScanOptions::max_skipped).
void skip_below_jamming(std::vector<double>& x, std::vector<double>& y, const RangeScanOptions& o,
                        RangeScan& scan) {
  if (o.fit.phi_j_fixed) return;
  const std::size_t m = std::max<std::size_t>(2 * o.n_min, 8);
  while (scan.skipped.size() < o.max_skipped && x.size() > m + 1) {
    const auto f = fit_power_law(std::span(x).subspan(1, m), std::span(y).subspan(1, m), o.fit);
    if (!f.params || f.status == FitStatus::did_not_converge || f.params->phi_j < x.front()) break;
    scan.skipped.push_back(x.front());
    x.erase(x.begin());
    y.erase(y.begin());
  }
}

void fit_rows(const std::vector<double>& x, const std::vector<double>& y, const RangeScanOptions& o,
              RangeScan& scan) {
  const std::size_t n_last = o.n_max ? std::min(o.n_max, x.size()) : x.size();
  std::optional<PowerLawParams> warm;
  for (std::size_t n = o.n_min; n <= n_last; ++n) {
    RangeScanRow row;
    row.n = n;
    row.phi_max = x[n - 1];
    row.fit = fit_power_law(std::span(x).first(n), std::span(y).first(n), o.fit, warm);
    if (row.fit.params && row.fit.status == FitStatus::converged) warm = row.fit.params;
    scan.rows.push_back(std::move(row));
  }
}

std::string cover_note(const RangeScanOptions& o) {
  return o.must_cover ? fmt::format(" spanning phi = {:.6g}", *o.must_cover) : std::string();
}

bool choose_forced(const RangeScanOptions& o, RangeScan& scan) {
  for (std::size_t k = 0; k < scan.rows.size(); ++k) {
    const bool hit = o.forced_n ? scan.rows[k].n == *o.forced_n
                                : (scan.rows[k].phi_max <= *o.forced_phi_max &&
                                   (k + 1 == scan.rows.size() || scan.rows[k + 1].phi_max > *o.forced_phi_max));
    if (!hit) continue;
    if (!covers(scan.rows[k], o)) {
      scan.choice = fmt::format("forced fit (n = {}, phi {:.6g} .. {:.6g}) does not span phi = {:.6g}",
                                scan.rows[k].n, scan.rows[k].fit.phi_min, scan.rows[k].phi_max, *o.must_cover);
      return false;
    }
    scan.chosen = k;
    scan.choice = o.forced_n ? fmt::format("forced: n = {}", *o.forced_n)
                             : fmt::format("forced: phi_max <= {}", *o.forced_phi_max);
    return true;
  }
  scan.choice = o.forced_n ? fmt::format("forced n = {} not available ({} to {} points)", *o.forced_n,
                                         scan.rows.front().n, scan.rows.back().n)
                           : fmt::format("forced phi_max = {} below the first fit ({:.6g})", *o.forced_phi_max,
                                         scan.rows.front().phi_max);
  return false;
}

std::size_t window_end(std::size_t n0, const RangeScanOptions& o) {
  return std::max(n0 + o.plateau_min_fits - 1,
                  static_cast<std::size_t>(std::floor(o.plateau_ratio * static_cast<double>(n0))));
}

// S of the window starting at row k (see RangeScanOptions), when it is defined.
std::optional<double> window_sensitivity(const RangeScan& scan, std::size_t k, const RangeScanOptions& o) {
  const std::size_t n1 = window_end(scan.rows[k].n, o);
  std::vector<double> as, pjs, lps, dist;
  std::size_t in_window = 0;
  for (std::size_t j = k; j < scan.rows.size() && scan.rows[j].n <= n1; ++j) {
    ++in_window;
    if (!usable(scan.rows[j]) || !covers(scan.rows[j], o)) continue;
    const auto& q = *scan.rows[j].fit.params;
    as.push_back(q.a);
    pjs.push_back(q.phi_j);
    lps.push_back(std::log(q.p0));
    dist.push_back(scan.rows[j].phi_max - q.phi_j);
  }
  if (as.size() < o.plateau_min_fits || 2 * as.size() < in_window) return std::nullopt;
  auto range = [](const std::vector<double>& v) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return *hi - *lo;
  };
  double s = range(as) / std::abs(median(as)) + range(lps);
  if (!o.fit.phi_j_fixed) s += range(pjs) / median(dist);
  return std::isfinite(s) ? std::optional(s) : std::nullopt;
}

bool choose_plateau(const RangeScanOptions& o, RangeScan& scan) {
  std::optional<double> best_s;
  std::size_t best_k = 0;
  for (std::size_t k = 0; k < scan.rows.size(); ++k) {
    if (window_end(scan.rows[k].n, o) > scan.rows.back().n) break;  // the window must lie inside the scan
    scan.rows[k].sensitivity = window_sensitivity(scan, k, o);
    if (scan.rows[k].sensitivity && (!best_s || *scan.rows[k].sensitivity < *best_s)) {
      best_s = scan.rows[k].sensitivity;
      best_k = k;
    }
  }
  if (!best_s) return false;
  const std::size_t n0 = scan.rows[best_k].n, n1 = window_end(n0, o);
  const double target = static_cast<double>(n0) * std::sqrt(o.plateau_ratio);
  std::optional<std::size_t> pick;
  std::size_t last = best_k;
  for (std::size_t j = best_k; j < scan.rows.size() && scan.rows[j].n <= n1; ++j) {
    last = j;
    const auto dn = [&](std::size_t i) { return std::abs(static_cast<double>(scan.rows[i].n) - target); };
    if (usable(scan.rows[j]) && covers(scan.rows[j], o) && (!pick || dn(j) < dn(*pick))) pick = j;
  }
  scan.chosen = pick;
  scan.systematic = RangeSystematic{best_k, last, 0, {}};
  scan.choice = fmt::format(
      "plateau: fits n = {}..{} (phi_max {:.6g}..{:.6g}){} vary least, S = {:.3g} "
      "(S = range(a)/|a| + range(phi_J)/(phi_max - phi_J) + range(ln P0)); chosen n = {}",
      n0, n1, scan.rows[best_k].phi_max, scan.rows[last].phi_max, cover_note(o), *best_s, scan.rows[*pick].n);
  return true;
}

// No window qualifies (too few converged fits): the longest converged fit.
void choose_longest(const RangeScanOptions& o, RangeScan& scan) {
  for (std::size_t k = scan.rows.size(); k-- > 0;)
    if (scan.rows[k].fit.status == FitStatus::converged && covers(scan.rows[k], o)) {
      scan.chosen = k;
      scan.choice = fmt::format(
          "no plateau window ({} or more converged fits with dof >= 1{} needed): longest converged fit, n = {}",
          o.plateau_min_fits, cover_note(o), scan.rows[k].n);
      return;
    }
  scan.choice = "no fit converged" + (o.must_cover ? cover_note(o) : std::string());
}

// The window of a non-plateau choice: n within a factor sqrt(ratio) of the chosen n.
RangeSystematic log_window(const RangeScan& scan, const RangeScanOptions& o) {
  const double n = static_cast<double>(scan.rows[*scan.chosen].n), f = std::sqrt(o.plateau_ratio);
  RangeSystematic w{*scan.chosen, *scan.chosen, 0, {}};
  for (std::size_t k = 0; k < scan.rows.size(); ++k) {
    const double nk = static_cast<double>(scan.rows[k].n);
    if (nk >= n / f - 1e-9 && nk <= n * f + 1e-9) {
      w.first = std::min(w.first, k);
      w.last = std::max(w.last, k);
    }
  }
  return w;
}

void measure_systematic(const RangeScanOptions& o, RangeScan& scan) {
  if (!scan.chosen) {
    scan.systematic.reset();
    return;
  }
  if (!scan.systematic) scan.systematic = log_window(scan, o);
  auto& w = *scan.systematic;
  const auto fits = scan.window_fits();
  w.n_fits = fits.size();
  auto half_range = [&](auto get) {
    double lo = get(*scan.rows[*scan.chosen].fit.params), hi = lo;
    for (std::size_t k : fits) {
      lo = std::min(lo, get(*scan.rows[k].fit.params));
      hi = std::max(hi, get(*scan.rows[k].fit.params));
    }
    return 0.5 * (hi - lo);
  };
  w.half_range = {half_range([](const PowerLawParams& q) { return q.phi_j; }),
                  half_range([](const PowerLawParams& q) { return q.a; }),
                  half_range([](const PowerLawParams& q) { return q.p0; })};
}

}  // namespace

std::vector<std::size_t> RangeScan::window_fits() const {
  std::vector<std::size_t> out;
  if (!systematic) return out;
  for (std::size_t k = systematic->first; k <= systematic->last && k < rows.size(); ++k)
    if (usable(rows[k]) && rows[k].fit.params) out.push_back(k);
  return out;
}

std::optional<ParameterErrors> RangeScan::errors() const {
  if (!chosen || !systematic || !rows[*chosen].fit.params) return std::nullopt;
  const auto& f = rows[*chosen].fit;
  const auto& h = systematic->half_range;
  auto part = [&](double PowerLawParams::*m, double sys) {
    return ErrorParts{f.errors ? std::optional((*f.errors).*m) : std::nullopt, sys};
  };
  return ParameterErrors{part(&PowerLawParams::phi_j, h.phi_j), part(&PowerLawParams::a, h.a),
                         part(&PowerLawParams::p0, h.p0)};
}

RangeScan scan_fit_range(std::span<const double> phi, std::span<const double> p, const RangeScanOptions& options) {
  options.validate();
  check_input(phi, p);
  RangeScan scan;
  std::vector<double> x, y;
  jammed_side(phi, p, options, x, y, scan);
  skip_below_jamming(x, y, options, scan);
  scan.n_available = x.size();
  scan.phi_first = x.empty() ? 0.0 : x.front();
  fit_rows(x, y, options, scan);
  if (scan.rows.empty()) {
    scan.choice = fmt::format("no fit: {} points above phi = {:.6g} (need {})", x.size(), lower_edge(options),
                              options.n_min);
  } else if (options.forced_n || options.forced_phi_max) {
    choose_forced(options, scan);
  } else if (!choose_plateau(options, scan)) {
    choose_longest(options, scan);
  }
  measure_systematic(options, scan);
  if (!scan.skipped.empty())
    scan.choice +=
        fmt::format("; {} point(s) at the lower edge skipped as below jamming (phi {:.6g} .. {:.6g})",
                    scan.skipped.size(), scan.skipped.front(), scan.skipped.back());
  return scan;
}

}  // namespace jamlines::analysis
