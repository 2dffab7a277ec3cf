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
