// fit: `jamlines fit FILE --quantity P|P_L|P_S|P_LL|P_SS|P_LS`: P = P0 (phi - phi_J)^a on the
// unloading branch with the fit-range scan behind Figs. 15-16 and the plateau choice
// (Sec. V, Appendix C), as text or JSON. Each parameter's error has a statistical part (the
// covariance) and a systematic one (the spread over the plateau's fit ranges), and both are
// printed with their combination.
#include <fmt/core.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "analysis/cli/fit_range_scan_json.hpp"
#include "analysis/cli/series_input.hpp"
#include "analysis/cli/subcommand.hpp"
#include "analysis/fit_range_scan.hpp"
#include "analysis/modulus.hpp"
#include "analysis/transitions.hpp"

namespace jamlines::cli {
namespace {

struct Args {
  SeriesInputFlags input;
  std::string quantity = "P", transition = "first";
  std::optional<double> phi_j, phi_max, phi_start;
  std::optional<std::size_t> range;
  bool json = false, relative = false;
  double a_min = 0.1, a_max = 10.0;
};

constexpr const char* kErrorRule =
    "total = sqrt(stat^2 + sys^2): stat = standard error from the covariance x chi^2/dof, sys = half the "
    "spread over the fits of the plateau window (forced or fallback choices: the fits with n within a "
    "factor sqrt(1.5) of the chosen n)";

std::string pm(double v, const analysis::ErrorParts& e, const char* spec) {
  const std::string f(spec);
  if (!e.stat) return fmt::format(fmt::runtime(f + " +- NA (stat NA, sys " + f + ")"), v, e.sys);
  return fmt::format(fmt::runtime(f + " +- " + f + " (stat " + f + ", sys " + f + ")"), v, *e.total(), *e.stat,
                     e.sys);
}

// Flags checked once, here, naming the flag (CLI11 reads "nan" as a number).
void validate(const Args& a) {
  auto finite = [](const char* flag, const std::optional<double>& v) {
    if (v && !std::isfinite(*v)) throw std::invalid_argument(fmt::format("{} {}: must be a finite volume fraction", flag, *v));
  };
  finite("--phi-j", a.phi_j);
  finite("--phi-start", a.phi_start);
  finite("--phi-max", a.phi_max);
  if (!(a.a_min > 0.0) || !std::isfinite(a.a_min))
    throw std::invalid_argument(fmt::format("--a-min {}: must be a finite exponent > 0", a.a_min));
  if (!(a.a_max > a.a_min) || !std::isfinite(a.a_max))
    throw std::invalid_argument(fmt::format("--a-max {}: must be finite and above --a-min ({})", a.a_max, a.a_min));
}

/// What `jamlines fit` reports: the scan over fit ranges above the lower edge and the choice.
struct FitReport {
  std::string file, quantity, phase;
  bool relative = false;
  double lower_edge = 0.0;  ///< fitted points have phi above it
  std::string edge_source;  ///< where the lower edge comes from, in words
  analysis::RangeScan scan;
  std::optional<std::string> transition_check;  ///< `modulus`'s rule on the chosen fit ("ok" or why not)
  const analysis::RangeScanRow* chosen() const { return scan.chosen ? &scan.rows[*scan.chosen] : nullptr; }
};

void to_json(Json& j, const FitReport& f) {
  const auto& scan = f.scan;
  j = {{"file", f.file},
       {"quantity", f.quantity},
       {"phase", f.phase},
       {"model", "P = P0 (phi - phi_J)^a"},
       {"weighting", f.relative ? "relative: (model - P)/P" : "uniform: model - P"}};
  j["lower_edge"] = {{"phi", f.lower_edge},
                     {"source", f.edge_source},
                     {"first_fitted_phi", scan.n_available ? std::optional(scan.phi_first) : std::nullopt},
                     {"points_available", scan.n_available},
                     {"skipped_below_jamming", scan.skipped}};
  j["choice"] = scan.choice;
  j["chosen"] = nullptr;
  if (const auto* c = f.chosen()) {
    Json uncertainty;
    if (const auto e = scan.errors(); e && scan.systematic)
      uncertainty = {{"rule", kErrorRule},
                     {"window", analysis::systematic_window(scan)},
                     {"phi_J", e->phi_j},
                     {"a", e->a},
                     {"P0", e->p0}};
    j["chosen"] = {{"n", c->n},
                   {"phi_max", c->phi_max},
                   {"interpolation", c->fit.interpolation()},
                   {"transition_check", f.transition_check},
                   {"uncertainty", uncertainty},
                   {"fit", c->fit}};
  }
  j["scan"] = scan.rows;
}

int run(const Args& a) {
  validate(a);
  const auto branch = load_series_branch(a.input, "fit", 3);
  const auto phi = branch.finite_column("phi");
  branch.table.require({a.quantity});
  const auto p = branch.optional_column(a.quantity);
  if (p.empty())
    throw FormatError(branch.path(),
                      fmt::format("column '{}' is NA on every frame of the {} branch (no such species or "
                                  "contacts?)",
                                  a.quantity, branch.phase));

  analysis::RangeScanOptions so;
  so.fit.phi_j_fixed = a.phi_j;
  so.fit.relative_weights = a.relative;
  so.fit.a_min = a.a_min;
  so.fit.a_max = a.a_max;
  so.forced_n = a.range;
  so.forced_phi_max = a.phi_max;
  std::string edge_source;
  std::optional<double> transition_phi_j;  // the transition the fit belongs to, when it starts there
  if (a.phi_j) {
    edge_source = "the fixed phi_J";
  } else if (a.phi_start) {
    so.phi_start = a.phi_start;
    edge_source = "--phi-start";
  } else {
    analysis::TransitionOptions to;
    const auto tin = transition_input(branch, to);
    const auto tr = analysis::find_transitions(tin, to);
    if (a.transition == "second") {
      if (!tr.second) throw std::invalid_argument("--transition second: " + tr.second_verdict);
      so.phi_start = tr.second->phi_j;
    } else {
      so.phi_start = tr.first.phi_j;
    }
    transition_phi_j = so.phi_start;
    edge_source = fmt::format("phi_J of the {} transition (peak of dn_{}/dphi)", a.transition,
                              a.transition == "second" ? tr.second->species : tr.first.species);
  }
  so.validate();
  FitReport report{branch.path(), a.quantity, branch.phase, a.relative,
                   so.phi_start ? *so.phi_start : (a.phi_j ? *a.phi_j : 0.0), edge_source,
                   analysis::scan_fit_range(phi, p, so), std::nullopt};
  const auto& scan = report.scan;
  const analysis::RangeScanRow* chosen = report.chosen();
  // The rule that `modulus` applies before a fit may give K (phi_J near its transition, a <= 3).
  if (chosen && transition_phi_j) {
    const auto why = analysis::why_not_for_k(chosen->fit, *transition_phi_j, analysis::frame_spacing(phi));
    report.transition_check = why.empty() ? std::string("ok") : why;
  }
  const auto& k_check = report.transition_check;

  if (a.json) {
    print_json(report);
    return chosen ? 0 : 2;
  }

  fmt::print("jamlines fit: {}, {} on the {} branch ({} frames)\n", branch.path(), a.quantity, branch.phase,
             phi.size());
  fmt::print("model: P = P0 (phi - phi_J)^a by GSL's trust region (Levenberg-Marquardt), {}; residuals {}\n",
             a.phi_j
                 ? fmt::format("phi_J fixed at {}", *a.phi_j)
                 : std::string("phi_J free (phi_J = phi_min - exp(u) < every fitted phi, P0 = exp(v) > 0)"),
             a.relative ? "(model - P)/P" : "model - P");
  fmt::print("fitted points: phi > {:.6g} ({}) and above the last frame with {} <= 0: {} available\n",
             report.lower_edge, report.edge_source, a.quantity, scan.n_available);
  fmt::print("choice: {}\n", scan.choice);
  if (chosen) {
    const auto& f = chosen->fit;
    fmt::print("chosen fit: n = {} points, phi {:.6g} .. {:.6g}, status {}{}\n", chosen->n, f.phi_min,
               f.phi_max, analysis::to_string(f.status),
               f.interpolation() ? "; 4 points or fewer: an interpolation, not a fit" : "");
    if (const auto e = scan.errors()) {
      fmt::print("  phi_J = {}{}\n", pm(f.params->phi_j, e->phi_j, "{:.6f}"), f.phi_j_fixed ? " (fixed)" : "");
      fmt::print("  a     = {}\n", pm(f.params->a, e->a, "{:.5f}"));
      fmt::print("  P0    = {}\n", pm(f.params->p0, e->p0, "{:.5g}"));
      fmt::print("  errors: {}; window n = {}..{} ({} fits)\n", kErrorRule, scan.rows[scan.systematic->first].n,
                 scan.rows[scan.systematic->last].n, scan.systematic->n_fits);
    }
    fmt::print("  chi^2 = {:.4g}, dof {}; {}\n", f.chi2, f.dof, f.message);
    if (k_check)
      fmt::print("  transition check (phi_J within [phi_J - 0.02, phi_J + one frame] of the {} transition, a <= 3): "
                 "{}\n",
                 a.transition, *k_check);
  }
  fmt::print("\nfit-range scan (Figs. 15-16): the first n points above the lower edge\n");
  fmt::print("{:>4} {:>9} {:>10} {:>9} {:>8} {:>8} {:>10} {:>9} {:>10} {:>9}  {}\n", "n", "phi_max", "phi_J",
             "err", "a", "err", "P0", "err", "chi2", "S", "status");
  auto cell = [](bool have, double v, const char* spec) {
    return have ? fmt::format(fmt::runtime(spec), v) : std::string("NA");
  };
  for (const auto& r : scan.rows) {
    const auto& f = r.fit;
    const bool hp = f.params.has_value(), he = f.errors.has_value();
    fmt::print("{:>4} {:>9.5f} {:>10} {:>9} {:>8} {:>8} {:>10} {:>9} {:>10.3e} {:>9}  {}{}\n", r.n, r.phi_max,
               cell(hp, hp ? f.params->phi_j : 0, "{:.6f}"), cell(he, he ? f.errors->phi_j : 0, "{:.1e}"),
               cell(hp, hp ? f.params->a : 0, "{:.4f}"), cell(he, he ? f.errors->a : 0, "{:.1e}"),
               cell(hp, hp ? f.params->p0 : 0, "{:.4g}"), cell(he, he ? f.errors->p0 : 0, "{:.1e}"), f.chi2,
               r.sensitivity ? fmt::format("{:.3g}", *r.sensitivity) : "NA", analysis::to_string(f.status),
               chosen == &r ? "  <- chosen" : "");
  }
  if (!chosen) {
    fmt::print(stderr, "jamlines fit: no fit chosen: {}\n", scan.choice);
    return 2;
  }
  return 0;
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<Args>();
  a->input.add_to(sub);
  sub.add_option("--quantity", a->quantity, "pressure column to fit")
      ->check(CLI::IsMember({"P", "P_L", "P_S", "P_LL", "P_SS", "P_LS"}))
      ->default_val("P");
  sub.add_option("--phi-j", a->phi_j, "fix phi_J (fit a and P0 only); fitted points have phi > phi_J");
  auto* range = sub.add_option("--range", a->range, "force the fit of the first n points (n >= 3)")
                    ->check(CLI::Range(3, 1000000));
  auto* pmax = sub.add_option("--phi-max", a->phi_max, "force the fit of all points up to this phi");
  range->excludes(pmax);
  auto* start = sub.add_option("--phi-start", a->phi_start,
                               "lower edge: fit points with phi > this (default: the transition)");
  start->excludes(sub.get_option("--phi-j"));
  sub.add_option("--transition", a->transition, "lower edge from the first or the second transition")
      ->check(CLI::IsMember({"first", "second"}))
      ->default_val("first");
  sub.add_flag("--relative", a->relative, "relative residuals (model - P)/P instead of model - P");
  sub.add_option("--a-min", a->a_min, "smallest sane exponent (outside: did-not-converge)")->default_val(0.1);
  sub.add_option("--a-max", a->a_max, "largest sane exponent")->default_val(10.0);
  sub.add_flag("--json", a->json, "JSON instead of text");
  sub.footer(
      "Errors: total = sqrt(stat^2 + sys^2), stat from the fit covariance x chi^2/dof, sys half the spread of "
      "the parameter over the fits of the plateau window of fit ranges (a forced --range/--phi-max: over the "
      "fits with n within a factor sqrt(1.5) of it). A fit of 4 points or fewer is flagged as an "
      "interpolation.\nExit status 2 when no fit of the scan could be chosen (the scan is still printed).");
  return [a] { return run(*a); };
}

const Registration reg{"fit", "power-law fit P = P0 (phi - phi_J)^a with the fit-range scan (Figs. 15-16)",
                       setup};

}  // namespace
}  // namespace jamlines::cli
