// modulus: `jamlines modulus FILE`: bulk moduli at phi_J + 0.01 of each transition (Sec. V,
// Figs. 11, 12, 14): K_L and K_S from the species' power-law fits, K = K_L + K_S, and the contact
// types as shares of the species' stiffness (analysis/modulus.hpp says why), with statistical and
// fit-range errors and the five-point cross-check K = phi dP/dphi, text or JSON.
#include "analysis/modulus.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "analysis/cli/modulus_json.hpp"
#include "analysis/cli/series_input.hpp"
#include "analysis/cli/subcommand.hpp"
#include "analysis/transitions.hpp"

namespace jamlines::cli {
namespace {

struct Args {
  SeriesInputFlags input;
  std::string transition = "both";
  std::optional<double> phi_j, first_phi_j;
  double offset = 0.01;
  bool json = false, curve = false, relative = false;
};

struct Evaluated {
  std::string which, source;
  analysis::ModulusSite site;
  analysis::ModulusReport report;
};

constexpr const char* kRule =
    "K_L, K_S from power-law fits of P_L, P_S (each fit: phi_J within [phi_J - 0.02, phi_J + one frame "
    "spacing] of the transition it belongs to, a <= 3, points spanning phi_eval); K = K_L + K_S; "
    "K_LL = c_LL K_L, K_SS = c_SS K_S, K_LS = c_LS,L K_L + c_LS,S K_S with c = (dP_ij/dphi)/(dP_species/dphi) "
    "from least-squares slopes of the data within +-0.005 of the reading point (mixed contacts half on each "
    "species), so "
    "K = K_L + K_S = K_LL + K_SS + K_LS to round-off. Every fit uses the points up to phi_J + 0.03 of the "
    "site. At a second transition K_L comes from P_L's fit above the first transition, K_S from P_S fitted "
    "above the second with phi_J held >= phi_J2 - 0.02 and a prior a_S ~ N(a_L, 0.1). Errors: stat from the covariance, sys = half the spread of K over the fits of "
    "the plateau window, total = sqrt(stat^2 + sys^2); sums add stat in quadrature and sys linearly";

analysis::PressureParts pressures(const SeriesBranch& b) {
  b.table.require({"P", "P_L", "P_S", "P_LL", "P_SS", "P_LS"});
  analysis::PressureParts p{b.optional_column("P"),    b.optional_column("P_L"),  b.optional_column("P_S"),
                            b.optional_column("P_LL"), b.optional_column("P_SS"), b.optional_column("P_LS")};
  if (p.p.empty() && p.p_l.empty() && p.p_s.empty())
    throw FormatError(b.path(), "every pressure column is NA on the " + b.phase + " branch");
  return p;
}

// K may only be read inside the branch: one-line errors naming the flag.
void check_site(const Args& a, const std::vector<double>& phi, double phi_j, const std::string& which) {
  const auto [lo, hi] = std::minmax_element(phi.begin(), phi.end());
  if (a.phi_j && (phi_j < *lo || phi_j > *hi))
    throw std::invalid_argument(fmt::format(
        "--phi-j {}: outside the branch (phi {:.5f} .. {:.5f}); give a phi_J inside it, or omit --phi-j to use "
        "the transitions",
        phi_j, *lo, *hi));
  if (phi_j + a.offset > *hi)
    throw std::invalid_argument(fmt::format(
        "--offset {}: K would be read at phi = {:.5f} ({} transition {:.5f} + {}), above the largest phi of the "
        "branch ({:.5f}); no fit may be evaluated outside its data",
        a.offset, phi_j + a.offset, which, phi_j, a.offset, *hi));
}

std::vector<Evaluated> evaluate(const Args& a, const SeriesBranch& branch, const std::vector<double>& phi,
                                const analysis::PressureParts& parts) {
  analysis::ModulusOptions mo;
  mo.offset = a.offset;
  mo.scan.fit.relative_weights = a.relative;
  std::vector<Evaluated> runs;
  auto add = [&](std::string which, std::string source, analysis::ModulusSite site) {
    check_site(a, phi, site.phi_j, which);
    auto rep = analysis::compute_moduli(phi, parts, site, mo);
    runs.push_back({std::move(which), std::move(source), site, std::move(rep)});
  };
  if (a.phi_j) {
    if (!std::isfinite(*a.phi_j)) throw std::invalid_argument(fmt::format("--phi-j {}: must be a finite volume fraction", *a.phi_j));
    if (a.first_phi_j && !(std::isfinite(*a.first_phi_j) && *a.first_phi_j < *a.phi_j))
      throw std::invalid_argument(
          fmt::format("--first-phi-j {}: must be a finite volume fraction below --phi-j ({})", *a.first_phi_j, *a.phi_j));
    if (a.first_phi_j)
      add("second", "--phi-j (a second transition; the first at --first-phi-j)", {*a.phi_j, a.first_phi_j, "second"});
    else
      add("given", "--phi-j", {*a.phi_j, std::nullopt, "given"});
    return runs;
  }
  analysis::TransitionOptions to;
  const auto tr = analysis::find_transitions(transition_input(branch, to), to);
  if (a.transition == "second" && !tr.second) throw std::invalid_argument("--transition second: " + tr.second_verdict);
  if (a.transition != "second")
    add("first", fmt::format("peak of dn_{}/dphi", tr.first.species), {tr.first.phi_j, std::nullopt, "first"});
  if (a.transition != "first" && tr.second)
    add("second", "peak of dn_S/dphi", {tr.second->phi_j, tr.first.phi_j, "second"});
  return runs;
}

std::optional<double> sum_of(const analysis::ModulusReport& r, const std::vector<std::string>& names) {
  double s = 0.0;
  bool any = false;
  for (const auto& n : names)
    if (const auto* p = r.part(n)) {
      if (p->status == analysis::PartStatus::failed) return std::nullopt;
      s += p->k;
      any = true;
    }
  return any ? std::optional(s) : std::nullopt;
}

/// What `jamlines modulus` reports: the moduli at each site of one branch.
struct ModulusRuns {
  std::string file, phase;
  double offset = 0.0;
  bool curve = false;  ///< with K(phi) per frame
  std::vector<Evaluated> runs;
};

void to_json(Json& j, const ModulusRuns& m) {
  j = {{"file", m.file},
       {"phase", m.phase},
       {"offset", m.offset},
       {"convention",
        "K = phi dP/dphi = phi P0 a (phi - phi_J)^(a-1) from the species' fits; five_point = phi dP/dphi of "
        "the data, interpolated to phi_eval; status ok, not-jammed (K = 0: the part's pressure is at the "
        "floor there) or failed (reason given, K null)"},
       {"rule", kRule}};
  auto& sites = j["transitions"] = Json::array();
  for (const auto& e : m.runs) {
    const auto& r = e.report;
    Json site = {{"transition", e.which},
                 {"source", e.source},
                 {"phi_ref", r.phi_ref},
                 {"phi_eval", r.phi_eval},
                 {"phi_J_first", e.site.phi_j_first},
                 {"parts", r.parts}};
    if (m.curve)
      for (std::size_t i = 0; i < r.parts.size(); ++i) {
        site["parts"][i]["K_fit_curve"] = r.parts[i].k_fit;
        site["parts"][i]["K_five_point_curve"] = r.parts[i].k_five_point;
      }
    site["sums"] = {{"K_L_plus_K_S", sum_of(r, {"K_L", "K_S"})},
                    {"K_LL_plus_K_LS_plus_K_SS", sum_of(r, {"K_LL", "K_LS", "K_SS"})}};
    if (m.curve) site["phi"] = r.phi;
    sites.push_back(std::move(site));
  }
}

std::string num(const std::optional<double>& v, const char* spec) {
  return v ? fmt::format(fmt::runtime(spec), *v) : std::string("NA");
}

void print_site(const Evaluated& e, const Args& a) {
  const auto& r = e.report;
  fmt::print("\n{} transition: phi_J = {:.5f} ({}); K at phi = {:.5f} (phi_J + {})\n", e.which, r.phi_ref, e.source,
             r.phi_eval, a.offset);
  fmt::print("  {:<5} {:>9} {:>9} {:>9} {:>9} {:>9}   {:>9} {:>7} {:>9} {:>4}  {}\n", "part", "K", "err", "stat",
             "sys", "K5", "fit phi_J", "a", "P0", "n", "status");
  for (const auto& p : r.parts) {
    const bool have = p.status != analysis::PartStatus::failed;
    const auto& f = p.fit;
    fmt::print("  {:<5} {:>9} {:>9} {:>9} {:>9} {:>9}   {:>9} {:>7} {:>9} {:>4}  {}{}: {}\n", p.name,
               have ? fmt::format("{:.5g}", p.k) : "NA", have ? num(p.error.total(), "{:.2g}") : "NA",
               have ? num(p.error.stat, "{:.2g}") : "NA", have ? fmt::format("{:.2g}", p.error.sys) : "NA",
               num(p.five_point_at_eval, "{:.5g}"), f ? fmt::format("{:.5f}", f->params->phi_j) : "-",
               f ? fmt::format("{:.4f}", f->params->a) : "-", f ? fmt::format("{:.4g}", f->params->p0) : "-",
               f ? std::to_string(f->n_points) : "-", analysis::to_string(p.status),
               p.interpolation() ? " (interpolation)" : "", p.reason);
  }
  for (const auto& p : r.parts)
    if (p.scan) fmt::print("  {} fit ({}, belongs to the {} transition): {}\n", p.name, p.fit_rule, p.belongs_to, p.scan->choice);
  const auto s1 = sum_of(r, {"K_L", "K_S"}), s2 = sum_of(r, {"K_LL", "K_LS", "K_SS"});
  fmt::print("  sums: K_L + K_S = {}, K_LL + K_LS + K_SS = {}\n", num(s1, "{:.6g}"), num(s2, "{:.6g}"));
  if (!a.curve) return;
  fmt::print("\n  {:>10}", "phi");
  for (const auto& p : r.parts) fmt::print(" {:>11} {:>11}", p.name, p.name + "5");
  fmt::print("\n");
  for (std::size_t i = 0; i < r.phi.size(); ++i) {
    fmt::print("  {:>10.6f}", r.phi[i]);
    for (const auto& p : r.parts)
      fmt::print(" {:>11} {:>11}", num(p.k_fit[i], "{:.5g}"), num(p.k_five_point[i], "{:.5g}"));
    fmt::print("\n");
  }
}

int run(const Args& a) {
  const auto branch = load_series_branch(a.input, "modulus", 10);
  const auto phi = branch.finite_column("phi");
  const auto parts = pressures(branch);
  const ModulusRuns report{branch.path(), branch.phase, a.offset, a.curve, evaluate(a, branch, phi, parts)};
  if (a.json) {
    print_json(report);
    return 0;
  }
  fmt::print("jamlines modulus: {} ({} branch, {} frames)\n", branch.path(), branch.phase, phi.size());
  fmt::print("rule: {}\n", kRule);
  for (const auto& e : report.runs) print_site(e, a);
  return 0;
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<Args>();
  a->input.add_to(sub);
  sub.add_option("--transition", a->transition, "which transition's phi_J: first, second or both (default)")
      ->check(CLI::IsMember({"first", "second", "both"}))
      ->default_val("both");
  auto* pj = sub.add_option("--phi-j", a->phi_j, "use this phi_J instead of the transitions (a single site)");
  sub.add_option("--first-phi-j", a->first_phi_j,
                 "with --phi-j: read it as a second transition whose first lies here (P_L's fit starts there)")
      ->needs(pj);
  sub.add_option("--offset", a->offset, "K is read at phi_J + offset (inside the branch)")
      ->default_val(0.01)
      ->check(CLI::Range(1e-9, 1.0));
  sub.add_flag("--relative", a->relative, "fit with relative residuals (model - P)/P");
  sub.add_flag("--curve", a->curve,
               "also K(phi) per frame from the fits (inside each fit's points) and the five-point derivative "
               "(Figs. 11, 14)");
  sub.add_flag("--json", a->json, "JSON instead of text");
  sub.footer(
      "K_L and K_S come from power-law fits of P_L and P_S, K = K_L + K_S, and the contact-type moduli are "
      "the shares of the species' stiffness carried by each contact type (the ratio of the local slopes "
      "dP_ij/dphi and dP_species/dphi of the data within +-0.005), so that K = K_L + K_S = K_LL + "
      "K_SS + K_LS to round-off. A fit gives K only if its points span phi_J + offset, its phi_J lies within "
      "[phi_J - 0.02, phi_J + one frame spacing] of the transition it belongs to and a <= 3; otherwise the part "
      "is 'failed' with the reason. Every fit uses the points up to phi_J + 0.03 of the site. At a second "
      "transition K_L comes from P_L's fit above the first transition and K_S from P_S's fit above the second, "
      "with phi_J held >= phi_J2 - 0.02 and a prior a_S ~ N(a_L, 0.1). Errors: err = sqrt(stat^2 "
      "+ sys^2), stat from the fit covariance, sys half the spread of K over the plateau window of fit ranges.");
  return [a] { return run(*a); };
}

const Registration reg{"modulus", "bulk moduli K = phi dP/dphi per part at phi_J + 0.01 (Figs. 11, 12, 14)", setup};

}  // namespace
}  // namespace jamlines::cli
