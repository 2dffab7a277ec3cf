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
  check(max_rise_before >= 0.0 && max_rise_before <= 1.0, "max_rise_before", max_rise_before, "in [0, 1]");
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

// Tests (4) and (5): how much of the rise of n_S after the first transition is done by
// half-way to the peak, and how much from there to as far beyond it.
void judge_rise(SecondTransitionCandidate& c, const SecondTransitionInput& in, double mid, double beyond,
                const SecondTransitionOptions& o) {
  const double top = median_between(in.phi, in.n_s, in.phi.back() - o.top_probe, INFINITY);
  const double at_mid = level_at(in.phi, in.n_s, mid);
  c.rise_after_first = top - c.n_s_at_first;
  c.rise = level_at(in.phi, in.n_s, beyond) - at_mid;
  const bool later_rise = c.rise_after_first > 0.0;
  c.rise_before_share = later_rise ? (at_mid - c.n_s_at_first) / c.rise_after_first : 0.0;
  c.rise_share = later_rise ? c.rise / c.rise_after_first : 0.0;
  c.rattlers_half_way = later_rise && c.rise_before_share <= o.max_rise_before;
  c.carries_rise = later_rise && c.rise_share >= o.min_rise_share;
}

SecondTransitionCandidate evaluate(const SecondTransitionInput& in, const DerivativePeak& p,
                                   const SecondTransitionOptions& o) {
  SecondTransitionCandidate c;
  c.peak = p;
  c.significant = p.significance >= in.significance;  // test (1)
  judge_resolution(c, in.first, o);
  // Half-way from the first transition to this peak, and as far beyond it.
  const double half = 0.5 * (p.phi - in.first.phi);
  const double mid = in.first.phi + half, beyond = std::min(p.phi + half, in.phi.back());
  judge_small_at_first(c, in, mid, o);
  judge_rise(c, in, mid, beyond, o);
  return c;
}

// The accepted candidate of largest prominence; else the closest miss: resolved from the first
// transition (else it is that transition seen in n_S), the most tests passed, the largest
// significance.
std::optional<SecondTransitionCandidate> choose(const std::vector<SecondTransitionCandidate>& all) {
  auto rank = [](const SecondTransitionCandidate& c) {
    const int passed = int{c.significant} + int{c.resolved} + int{c.small_rattlers_at_first} +
                       int{c.rattlers_half_way} + int{c.carries_rise};
    return std::tuple<bool, bool, int, double>(c.accepted(), c.resolved, passed,
                                               c.accepted() ? c.peak.prominence : c.peak.significance);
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
  if (!c.significant) add(fmt::format("{:.3g} sigma < {}", c.peak.significance, sig));
  if (!c.resolved) add(fmt::format("not resolved from the first transition ({:.3g} half-widths)", c.separation_ratio));
  if (!c.small_rattlers_at_first)
    add(fmt::format("small particles already jammed at the first transition (n_S/n_L = {:.3g} > {})",
                    c.small_ratio_at_first, o.max_small_ratio_at_first));
  if (!c.rattlers_half_way)
    add(fmt::format("n_S rose by {:.3g} of its later rise half-way to the peak > {}", c.rise_before_share,
                    o.max_rise_before));
  if (!c.carries_rise)
    add(fmt::format("carries {:.3g} of the later rise of n_S < {}", c.rise_share, o.min_rise_share));
  return s;
}

std::string rule_text(const SecondTransitionOptions& o, double sig) {
  return fmt::format(
      "criterion: small particles jamming onto the large particles' structure, i.e. an n_S derivative peak "
      "at phi_S above phi_J1 with (1) prominence >= {} sigma of the noise around it, (2) separated from the n_L "
      "peak by >= {} x (its right + the n_S peak's left half-width) and >= {} grid points, (3) n_S/n_L <= {} "
      "over phi_J1 < phi <= phi_J1 + {} (most small particles rattlers at the first transition), (4) n_S risen "
      "by <= {} of its later rise (from there to the top of the branch) half-way from phi_J1 to phi_S (still "
      "rattlers while the large particles alone carry the packing), (5) n_S rising by >= {} of its later rise "
      "from half-way to as far beyond phi_S (the peak carries most of it)",
      sig, o.separation, o.min_separation_points, o.max_small_ratio_at_first, o.first_probe, o.max_rise_before,
      o.min_rise_share);
}

}  // namespace

SecondTransitionCheck judge_second_transition(const SecondTransitionInput& in, const SecondTransitionOptions& o) {
  o.validate();
  if (in.n_l.size() != in.phi.size() || in.n_s.size() != in.phi.size() || in.phi.empty())
    throw std::invalid_argument("second transition: phi, n_L and n_S must have the same non-zero length");
  SecondTransitionCheck r;
  for (const auto& p : in.candidates) r.candidates.push_back(evaluate(in, p, o));
  r.candidate = choose(r.candidates);
  r.found = r.candidate && r.candidate->accepted();
  const std::string rule = rule_text(o, in.significance);
  if (r.found) {
    const auto& c = *r.candidate;
    r.verdict = fmt::format(
        "second transition at phi = {:.5f}: n_S peak {:.3g} sigma, {:.4f} above the first; n_S/n_L = {:.3g} "
        "just above the first; the peak carries {:.3g} of the later rise of n_S; {}",
        c.peak.phi, c.peak.significance, c.peak.phi - in.first.phi, c.small_ratio_at_first, c.rise_share, rule);
  } else if (r.candidate) {
    r.verdict = fmt::format("no second transition (nearest: the n_S peak at phi = {:.5f}: {}); {}",
                            r.candidate->peak.phi, failed_tests(*r.candidate, o, in.significance), rule);
  } else {
    r.verdict = "no second transition (no n_S peak above the first transition); " + rule;
  }
  return r;
}

}  // namespace jamlines::analysis
