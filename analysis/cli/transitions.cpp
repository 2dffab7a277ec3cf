// transitions: `jamlines transitions FILE`: jamming transitions on the unloading branch from
// the peaks of dn_L/dphi and dn_S/dphi (Sec. III), the second-transition criterion's tests,
// and the quantities at each transition from the jammed side, as text or JSON.
#include "analysis/transitions.hpp"

#include <fmt/core.h>

#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "analysis/cli/series_input.hpp"
#include "analysis/cli/subcommand.hpp"
#include "analysis/cli/transitions_json.hpp"

namespace jamlines::cli {
namespace {

struct Args {
  SeriesInputFlags input;
  bool json = false, curves = false;
  analysis::TransitionOptions opt;
};

std::string num(const std::optional<double>& v, const char* spec = "{:.6g}") {
  return v ? fmt::format(fmt::runtime(spec), *v) : std::string("NA");
}

void print_second_criterion(const analysis::SecondTransitionCheck& c) {
  if (!c.candidate) return;
  const auto& k = *c.candidate;
  auto mark = [](bool ok) { return ok ? "pass" : "FAIL"; };
  fmt::print("second-transition tests on the n_S peak at phi = {:.5f}:\n", k.peak.phi);
  fmt::print("  (1) rise carried {:.3g} sigma (the derivative peak {:.3g} sigma): {}\n", k.rise_significance,
             k.peak.significance, mark(k.significant));
  fmt::print("  (2) separation {:.3g} half-widths: {}\n", k.separation_ratio, mark(k.resolved));
  fmt::print("  (3) n_S/n_L just above the first {:.3g} (n_S {:.3g}, n_L {:.3g}): {}\n", k.small_ratio_at_first,
             k.n_s_at_first, k.n_l_at_first, mark(k.small_rattlers_at_first));
  fmt::print("  (4) n_S rate just above the first / at the peak {:.3g} ({:.3g} / {:.3g}): {}\n", k.rate_ratio,
             k.rate_first, k.rate_peak, mark(k.joins_late));
  fmt::print("  (5) share of the later rise of n_S ({:.3g}) carried by the peak {:.3g}: {}\n", k.rise_after_first,
             k.rise_share, mark(k.carries_rise));
}

void print_peak(const char* what, const analysis::DerivativePeak& p) {
  fmt::print(
      "  {:<14} phi = {:.5f} (grid {:.5f}), height {:.4g}, prominence {:.4g} = {:.3g} sigma, FWHM {}{}\n",
      what, p.phi, p.phi_grid, p.height, p.prominence, p.significance, num(p.fwhm, "{:.4f}"),
      p.at_edge ? " (at the edge of the branch)" : "");
}

int run(const Args& a) {
  // Five points make one derivative; a peak with a base on either side needs more.
  const auto branch = load_series_branch(a.input, "transitions", 10);
  auto opt = a.opt;
  const auto in = transition_input(branch, opt);
  std::string jammed_side = fmt::format(
      "quantities at a transition come from the jammed side: frames with phi_J < phi <= phi_J + {} (the "
      "peak's own, mid-jump frame excluded), fitted linearly and extrapolated back to phi_J; E_kin/E_pot at "
      "the first of them",
      opt.jammed_side_window);
  const TransitionsReport report{branch.path(), branch.phase, opt, analysis::find_transitions(in, opt),
                                 std::move(jammed_side)};
  const auto& r = report.result;

  if (a.json) {
    print_json(report);
    return 0;
  }

  fmt::print("jamlines transitions: {} ({} branch: {} frames, phi {:.5f} .. {:.5f}{})\n", branch.path(),
             branch.phase, r.phi.size(), r.phi.front(), r.phi.back(),
             r.duplicates_dropped ? fmt::format(", {} repeated frames dropped", r.duplicates_dropped) : "");
  fmt::print("noise of n on the whole branch (trimmed RMS of residuals from the linear interpolation of neighbours, "
             "floored at 1/(N sqrt 12)): n_L {}, n_S {}\n",
             r.dn_l.empty() ? "NA" : fmt::format("{:.3g}", r.noise_n_l),
             r.dn_s.empty() ? "NA" : fmt::format("{:.3g}", r.noise_n_s));
  fmt::print("peaks of the five-point derivative (global maxima):\n");
  if (r.main_l) print_peak("dn_L/dphi", *r.main_l);
  if (r.main_s) print_peak("dn_S/dphi", *r.main_s);
  auto print_transition = [&](const char* title, const analysis::Transition& t) {
    fmt::print("{}: phi_J = {:.5f} (from n_{}), time {}\n", title, t.phi_j, t.species, num(t.time, "{:.6g}"));
    fmt::print("  E_kin/E_pot = {} at phi = {} (first jammed-side frame; Fig. 2 arrow)\n",
               num(t.energy_ratio, "{:.4g}"), num(t.energy_ratio_phi, "{:.5f}"));
    if (t.window_inside_jump)
      fmt::print(
          "  note: the peak's right half-width ({}) exceeds half the window: jammed-side values are partly "
          "mid-jump\n",
          num(t.peak.right_half, "{:.4f}"));
  };
  if (r.first.peak.at_edge)
    fmt::print(
        "warning: the n_{} peak lies at the edge of the branch: the transition may lie outside the data\n",
        r.first.species);
  print_transition("first transition", r.first);
  if (r.second) print_transition("second transition", *r.second);
  print_second_criterion(r.second_check);
  fmt::print("{}\n", r.second_verdict);
  fmt::print("{}:\n", report.jammed_side);
  fmt::print("  {:<12} {:>14} {:>7}", "quantity", "first", "frames");
  if (r.second) fmt::print(" {:>14} {:>7}", "second", "frames");
  fmt::print("\n");
  for (std::size_t k = 0; k < r.first.at.size(); ++k) {
    const auto& [name, v1] = r.first.at[k];
    auto cell = [](const std::optional<analysis::JammedSideValue>& v) {
      return v ? fmt::format(" {:>14.6g} {:>7}", v->value,
                             fmt::format("{}{}", v->frames, v->extrapolated ? "" : "*"))
               : fmt::format(" {:>14} {:>7}", "NA", 0);
    };
    fmt::print("  {:<12}{}", name, cell(v1));
    if (r.second) fmt::print("{}", cell(r.second->at[k].second));
    fmt::print("\n");
  }
  fmt::print("  (* = a single frame, not extrapolated; NA = no frame in the window or no value)\n");
  if (a.curves) {
    fmt::print("\n{:>10} {:>14} {:>14} {:>14} {:>14}\n", "phi", "dn_L/dphi", "noise", "dn_S/dphi", "noise");
    for (std::size_t i = 0; i < r.phi.size(); ++i)
      fmt::print("{:>10.6f} {:>14} {:>14} {:>14} {:>14}\n", r.phi[i],
                 r.dn_l.empty() ? "NA" : fmt::format("{:.6g}", r.dn_l[i]),
                 r.dn_l.empty() ? "NA" : fmt::format("{:.3g}", r.noise_dn_l[i]),
                 r.dn_s.empty() ? "NA" : fmt::format("{:.6g}", r.dn_s[i]),
                 r.dn_s.empty() ? "NA" : fmt::format("{:.3g}", r.noise_dn_s[i]));
  }
  return 0;
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<Args>();
  a->input.add_to(sub);
  sub.add_flag("--json", a->json, "JSON instead of text (includes the derivative curves)");
  sub.add_flag("--curves", a->curves, "text: also print dn_L/dphi and dn_S/dphi per frame (Fig. 4)");
  sub.add_option("--window", a->opt.jammed_side_window,
                 "jammed-side window: quantities from frames with phi_J < phi <= phi_J + window")
      ->default_val(analysis::TransitionOptions{}.jammed_side_window)
      ->check(CLI::Range(1e-9, 1.0));
  const analysis::TransitionOptions d;
  sub.add_option("--significance", a->opt.significance,
                 "a derivative peak counts when its prominence is at least this many standard deviations of "
                 "the noise around it (5: false alarms well below 1 in 400 pure-noise branches); for a second "
                 "transition, the rise of n_S its peak carries must be as significant")
      ->default_val(d.significance)
      ->check(CLI::Range(0.1, 1000.0));
  // The second-transition criterion: small particles jamming onto the large particles' structure.
  auto& s = a->opt.second;
  sub.add_option("--separation", s.separation,
                 "second transition: the n_S peak lies above the n_L peak by at least this many times the sum of "
                 "their facing half-widths (closer peaks are one jump seen in both species)")
      ->default_val(d.second.separation)
      ->check(CLI::Range(0.0, 100.0));
  sub.add_option("--max-small-ratio", s.max_small_ratio_at_first,
                 "second transition: n_S/n_L just above the first transition at most this (most small particles "
                 "still rattlers; near 1 where both species jam together)")
      ->default_val(d.second.max_small_ratio_at_first)
      ->check(CLI::Range(1e-6, 10.0));
  sub.add_option("--first-probe", s.first_probe,
                 "second transition: 'just above the first transition' = the medians of n_L, n_S over phi_J1 < "
                 "phi <= phi_J1 + this (past the few mid-jump frames)")
      ->default_val(d.second.first_probe)
      ->check(CLI::Range(1e-6, 1.0));
  sub.add_option("--min-rise-share", s.min_rise_share,
                 "second transition: the n_S peak carries at least this share of the rise of n_S after the first "
                 "transition, across phi_S +- --rise-window, and is the steepest point there (a jump of the small "
                 "particles, not one step of a gradual filling in)")
      ->default_val(d.second.min_rise_share)
      ->check(CLI::Range(0.0, 1.0));
  sub.add_option("--rise-window", s.rise_window,
                 "second transition: half the span over which the rise an n_S peak carries is measured (fixed: "
                 "a rise made of many rearrangements is broad and ragged)")
      ->default_val(d.second.rise_window)
      ->check(CLI::Range(1e-6, 1.0));
  sub.add_option("--max-rate-ratio", s.max_rate_ratio,
                 "second transition: just above the first transition n_S rises at most this fraction of its rate "
                 "at the n_S peak, both over --first-probe (small particles stay rattlers while the large ones "
                 "alone carry the packing)")
      ->default_val(d.second.max_rate_ratio)
      ->check(CLI::Range(0.0, 100.0));
  sub.add_option("--top-probe", s.top_probe,
                 "second transition: the top of the branch's n_S = its median over phi >= phi_max - this")
      ->default_val(d.second.top_probe)
      ->check(CLI::Range(1e-6, 1.0));
  return [a] { return run(*a); };
}

const Registration reg{
    "transitions", "jamming transitions from the peaks of dn_L/dphi and dn_S/dphi on the unloading branch",
    setup};

}  // namespace
}  // namespace jamlines::cli
