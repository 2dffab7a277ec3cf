// second_transition: judges the n_S peaks above the first transition (see the header).
#include "analysis/second_transition.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

namespace jamlines::analysis {

void SecondTransitionOptions::validate() const {
  auto check = [](bool ok, const char* name, double v, const char* want) {
    if (!ok || !std::isfinite(v))
      throw std::invalid_argument(fmt::format("{} must be {}, got {}", name, want, v));
  };
  check(separation >= 0.0, "separation", separation, ">= 0");
  check(max_small_ratio_at_first > 0.0, "max_small_ratio_at_first", max_small_ratio_at_first, "> 0");
  check(first_probe > 0.0, "first_probe", first_probe, "> 0");
  check(min_rise_share >= 0.0 && min_rise_share <= 1.0, "min_rise_share", min_rise_share, "in [0, 1]");
  check(top_probe > 0.0, "top_probe", top_probe, "> 0");
  check(rise_window > 0.0, "rise_window", rise_window, "> 0");
  check(max_rate_ratio >= 0.0, "max_rate_ratio", max_rate_ratio, ">= 0");
}

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Median of y over the frames with lo < phi < hi; the first frame above lo if none.
double median_between(std::span<const double> phi, std::span<const double> y, double lo, double hi) {
  std::vector<double> v;
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (phi[i] > lo && phi[i] < hi) v.push_back(y[i]);
  if (!v.empty()) return median(std::move(v));
  const auto above = std::upper_bound(phi.begin(), phi.end(), lo);
  return above != phi.end() ? y[static_cast<std::size_t>(above - phi.begin())] : y.back();
}

// Level of y at x: the median of the three frames nearest to it, robust to one spike.
double level_at(std::span<const double> phi, std::span<const double> y, double x) {
  const auto it = std::lower_bound(phi.begin(), phi.end(), x);
  std::size_t b = static_cast<std::size_t>(it - phi.begin());
  if (b == phi.size() || (b > 0 && x - phi[b - 1] < phi[b] - x)) --b;
  const std::size_t lo = b > 0 ? b - 1 : 0, hi = std::min(b + 2, y.size());
  return median(std::vector<double>(y.begin() + static_cast<std::ptrdiff_t>(lo),
                                    y.begin() + static_cast<std::ptrdiff_t>(hi)));
}

// Test (2): the gap between the two peaks against the widths of the two jumps.
void judge_resolution(SecondTransitionCandidate& c, const DerivativePeak& first, const SecondTransitionOptions& o) {
  const auto& p = c.peak;
  const double gap = p.phi - first.phi;
  const bool widths = first.right_half && p.left_half && *first.right_half + *p.left_half > 0.0;
  if (widths) c.separation_ratio = gap / (*first.right_half + *p.left_half);
  c.resolved = widths && c.separation_ratio >= o.separation && p.index >= first.index + o.min_separation_points;
}

// Test (3): n_S against n_L just above the first transition, before half-way to the peak.
void judge_small_at_first(SecondTransitionCandidate& c, const SecondTransitionInput& in, double mid,
                          const SecondTransitionOptions& o) {
  const double probe_end = std::min(in.first.phi + o.first_probe, mid);
  c.n_l_at_first = median_between(in.phi, in.n_l, in.first.phi, probe_end);
  c.n_s_at_first = median_between(in.phi, in.n_s, in.first.phi, probe_end);
  c.small_ratio_at_first = c.n_l_at_first > 0.0 ? c.n_s_at_first / c.n_l_at_first : INFINITY;
  c.small_rattlers_at_first = c.small_ratio_at_first <= o.max_small_ratio_at_first;
}

// Test (4): the rate at which small particles join just above the first transition against the
// rate across the peak, over the same span.
void judge_join_rates(SecondTransitionCandidate& c, const SecondTransitionInput& in, const SecondTransitionOptions& o) {
  const double j1 = in.first.phi, s = c.peak.phi;
  const double p = std::min(o.first_probe, 0.25 * (s - j1));
  c.rate_first = (median_between(in.phi, in.n_s, j1 + p, j1 + 2 * p + 1e-12) -
                  median_between(in.phi, in.n_s, j1, j1 + p + 1e-12)) / p;
  const double q = o.first_probe;
  c.rate_peak = (level_at(in.phi, in.n_s, s + q) - level_at(in.phi, in.n_s, s - q)) / (2 * q);
  c.rate_ratio = c.rate_peak > 0.0 ? c.rate_first / c.rate_peak : INFINITY;
  c.joins_late = c.rate_ratio <= o.max_rate_ratio;
}

// Tests (5) and (1): how much of the rise of n_S after the first transition the peak carries
// across phi_S +- rise_window (from no lower than half-way), whether it is the steepest point
// there (no point steeper by more than the peak's noise), and whether that rise stands out
// from the noise.
void judge_rise(SecondTransitionCandidate& c, const SecondTransitionInput& in, double mid,
                const SecondTransitionOptions& o) {
  const double from = std::max(c.peak.phi - o.rise_window, mid);
  const double to = std::min(c.peak.phi + o.rise_window, in.phi.back());
  const double top = median_between(in.phi, in.n_s, in.phi.back() - o.top_probe, INFINITY);
  c.rise_after_first = top - c.n_s_at_first;
  c.rise = level_at(in.phi, in.n_s, to) - level_at(in.phi, in.n_s, from);
  c.rise_share = c.rise_after_first > 0.0 ? c.rise / c.rise_after_first : 0.0;
  c.steepest = true;
  for (std::size_t i = 0; i < in.phi.size(); ++i)
    if (in.phi[i] >= from && in.phi[i] <= to && in.dn_s[i] > c.peak.height + c.peak.noise) c.steepest = false;
  c.carries_rise = c.rise_after_first > 0.0 && c.rise_share >= o.min_rise_share && c.steepest;
  // The difference of two medians of three frames of white noise: sqrt(2) x 0.67 sigma.
  const double sigma = std::sqrt(2.0) * 0.67 * c.peak.noise_n;
  c.rise_significance = sigma > 0.0 ? c.rise / sigma : 0.0;
  c.significant = c.rise_significance >= in.significance;
}

SecondTransitionCandidate evaluate(const SecondTransitionInput& in, const DerivativePeak& p,
                                   const SecondTransitionOptions& o) {
  SecondTransitionCandidate c;
  c.peak = p;
  judge_resolution(c, in.first, o);
  const double mid = 0.5 * (in.first.phi + p.phi);  // half-way from the first transition
  judge_small_at_first(c, in, mid, o);
  judge_join_rates(c, in, o);
  judge_rise(c, in, mid, o);
  return c;
}

// The accepted candidate of largest prominence; else the closest miss: resolved from the first
// transition (else it is that transition seen in n_S), the most tests passed, the largest
// significance.
std::optional<SecondTransitionCandidate> choose(const std::vector<SecondTransitionCandidate>& all) {
  auto rank = [](const SecondTransitionCandidate& c) {
    const int passed = int{c.significant} + int{c.resolved} + int{c.small_rattlers_at_first} +
                       int{c.joins_late} + int{c.carries_rise};
    return std::tuple<bool, bool, int, double>(c.accepted(), c.resolved, passed,
                                               c.accepted() ? c.peak.prominence : c.rise_significance);
  };
  const SecondTransitionCandidate* best = nullptr;
  for (const auto& c : all)
    if (!best || rank(c) > rank(*best)) best = &c;
  if (!best) return std::nullopt;
  return *best;
}

std::string failed_tests(const SecondTransitionCandidate& c, const SecondTransitionOptions& o, double sig) {
  std::string s;
  auto add = [&](const std::string& t) { s += (s.empty() ? "" : "; ") + t; };
  if (!c.significant) add(fmt::format("its rise {:.3g} sigma < {}", c.rise_significance, sig));
  if (!c.resolved) add(fmt::format("not resolved from the first transition ({:.3g} half-widths)", c.separation_ratio));
  if (!c.small_rattlers_at_first)
    add(fmt::format("small particles already jammed at the first transition (n_S/n_L = {:.3g} > {})",
                    c.small_ratio_at_first, o.max_small_ratio_at_first));
  if (!c.joins_late)
    add(fmt::format("small particles join {:.3g} x as fast just above the first transition as at the peak > {}",
                    c.rate_ratio, o.max_rate_ratio));
  if (!c.carries_rise)
    add(c.steepest ? fmt::format("carries {:.3g} of the later rise of n_S < {}", c.rise_share, o.min_rise_share)
                   : std::string("another point within +-rise_window is steeper by more than the noise"));
  return s;
}

std::string rule_text(const SecondTransitionOptions& o, double sig) {
  return fmt::format(
      "criterion: small particles jamming onto the large particles' structure, i.e. an n_S derivative peak "
      "at phi_S above phi_J1 with (1) the rise of n_S it carries (5) >= {} sigma of the noise of n_S around it, "
      "(2) separated from the n_L peak by >= {} x (its right + the n_S peak's left half-width) and >= {} grid "
      "points, (3) n_S/n_L <= {} over phi_J1 < phi <= phi_J1 + {} (most small particles rattlers at the first "
      "transition), (4) n_S rising just above phi_J1 at <= {} x its rate across phi_S +- {} (still rattlers "
      "while the large particles alone carry the packing), (5) n_S rising across phi_S +- {} (not below half-way "
      "from phi_J1) by >= {} of its later rise (from just above phi_J1 to the top of the branch), the peak the "
      "steepest point there (the peak carries most of it)",
      sig, o.separation, o.min_separation_points, o.max_small_ratio_at_first, o.first_probe, o.max_rate_ratio,
      o.first_probe, o.rise_window, o.min_rise_share);
}

}  // namespace

SecondTransitionCheck judge_second_transition(const SecondTransitionInput& in, const SecondTransitionOptions& o) {
  o.validate();
  if (in.n_l.size() != in.phi.size() || in.n_s.size() != in.phi.size() || in.dn_s.size() != in.phi.size() ||
      in.phi.empty())
    throw std::invalid_argument("second transition: phi, n_L, n_S and dn_S/dphi must have the same non-zero length");
  SecondTransitionCheck r;
  for (const auto& p : in.candidates) r.candidates.push_back(evaluate(in, p, o));
  r.candidate = choose(r.candidates);
  r.found = r.candidate && r.candidate->accepted();
  const std::string rule = rule_text(o, in.significance);
  if (r.found) {
    const auto& c = *r.candidate;
    r.verdict = fmt::format(
        "second transition at phi = {:.5f}, {:.4f} above the first: n_S/n_L = {:.3g} just above the first, "
        "n_S rising there at {:.3g} x its rate at the peak, which carries {:.3g} of the later rise of n_S ({:.3g} "
        "sigma); {}",
        c.peak.phi, c.peak.phi - in.first.phi, c.small_ratio_at_first, c.rate_ratio, c.rise_share,
        c.rise_significance, rule);
  } else if (r.candidate) {
    r.verdict = fmt::format("no second transition (nearest: the n_S peak at phi = {:.5f}: {}); {}",
                            r.candidate->peak.phi, failed_tests(*r.candidate, o, in.significance), rule);
  } else {
    r.verdict = "no second transition (no n_S peak above the first transition); " + rule;
  }
  return r;
}

}  // namespace jamlines::analysis
