// modulus: `jamlines modulus FILE`: bulk moduli K = phi P0 a (phi - phi_J)^(a-1) of every
// part (K, K_L, K_S, K_LL, K_SS, K_LS) at phi_J + 0.01 of each transition (Sec. V, Fig. 14),
// with errors by propagation and the five-point cross-check K = phi dP/dphi, text or JSON.
#include "analysis/modulus.hpp"

#include <fmt/core.h>

#include <map>
#include <memory>
#include <optional>
#include <string>

#include "analysis/cli/json_out.hpp"
#include "analysis/cli/series_input.hpp"
#include "analysis/cli/subcommand.hpp"
#include "analysis/transitions.hpp"

namespace jamlines::cli {
namespace {

struct Args {
  SeriesInputFlags input;
  std::string transition = "both";
  std::optional<double> phi_j;
  double offset = 0.01;
  bool json = false, curve = false, relative = false;
};

const std::vector<std::string> kParts = {"P", "P_L", "P_S", "P_LL", "P_SS", "P_LS"};

struct Evaluated {
  std::string which, source;
  analysis::ModulusReport report;
};

std::optional<double> sum_of(const analysis::ModulusReport& r, const std::vector<std::string>& names) {
  double s = 0.0;
  bool any = false;
  for (const auto& n : names)
    for (const auto& p : r.parts)
      if (p.name == n) {
        if (!p.at_eval) return std::nullopt;  // a part without a fit: no sum
        s += p.at_eval->k;
        any = true;
      }
  return any ? std::optional(s) : std::nullopt;
}

int run(const Args& a) {
  const auto branch = load_series_branch(a.input, "modulus", 10);
  const auto phi = branch.finite_column("phi");
  std::vector<std::pair<std::string, std::vector<double>>> parts;
  branch.table.require(kParts);
  for (const auto& name : kParts) {
    auto v = branch.optional_column(name);
    if (!v.empty()) parts.emplace_back(name, std::move(v));
  }
  if (parts.empty())
    throw FormatError(branch.path(), "every pressure column is NA on the " + branch.phase + " branch");

  analysis::ModulusOptions mo;
  mo.offset = a.offset;
  mo.scan.fit.relative_weights = a.relative;
  std::vector<Evaluated> runs;
  if (a.phi_j) {
    runs.push_back({"given", "--phi-j", analysis::compute_moduli(phi, parts, *a.phi_j, mo)});
  } else {
    analysis::TransitionOptions to;
    const auto tin = transition_input(branch, to);
    const auto tr = analysis::find_transitions(tin, to);
    if (a.transition != "second")
      runs.push_back({"first", fmt::format("peak of dn_{}/dphi", tr.first.species),
                      analysis::compute_moduli(phi, parts, tr.first.phi_j, mo)});
    if (a.transition != "first" && tr.second)
      runs.push_back(
          {"second", "peak of dn_S/dphi", analysis::compute_moduli(phi, parts, tr.second->phi_j, mo)});
    if (a.transition == "second" && !tr.second)
      throw std::invalid_argument("--transition second: " + tr.second_verdict);
  }

  const char* sums_note =
      "K = K_L + K_S = K_LL + K_LS + K_SS holds for the data (P_L = P_LL + P_LS/2, "
      "P_S = P_SS + P_LS/2); each part is fitted on its own, so the sums of fitted K agree only "
      "approximately";
  if (a.json) {
    JsonWriter j;
    j.begin_object();
    j.field("file", branch.path()).field("phase", branch.phase).field("offset", a.offset);
    j.field("convention",
            "K = phi dP/dphi = phi P0 a (phi - phi_J)^a-1 from each part's chosen fit; K = 0 at or below "
            "that fit's phi_J; five_point = phi dP/dphi of the data, interpolated to phi_eval");
    j.field("sums_note", sums_note);
    j.key("transitions").begin_array();
    for (const auto& e : runs) {
      const auto& r = e.report;
      j.begin_object().field("transition", e.which).field("source", e.source);
      j.field("phi_ref", r.phi_ref).field("phi_eval", r.phi_eval);
      j.key("parts").begin_array();
      for (const auto& p : r.parts) {
        j.begin_object().field("name", p.name).field("pressure", p.pressure);
        j.field("K", p.at_eval ? std::optional(p.at_eval->k) : std::nullopt);
        j.field("error", p.at_eval ? p.at_eval->error : std::nullopt);
        j.field("jammed", p.at_eval ? std::optional(p.at_eval->jammed) : std::nullopt);
        j.field("five_point", p.five_point_at_eval);
        j.field("choice", p.scan.choice);
        j.key("fit");
        if (p.fit)
          write_fit(j, *p.fit);
        else
          j.null();
        if (a.curve) j.field("K_fit_curve", p.k_fit).field("K_five_point_curve", p.k_five_point);
        j.end();
      }
      j.end();
      j.key("sums").begin_object();
      j.field("K_L_plus_K_S", sum_of(r, {"K_L", "K_S"}));
      j.field("K_LL_plus_K_LS_plus_K_SS", sum_of(r, {"K_LL", "K_LS", "K_SS"})).end();
      if (a.curve) j.field("phi", r.phi);
      j.end();
    }
    j.end();
    j.end();
    fmt::print("{}", j.str());
    return 0;
  }

  fmt::print("jamlines modulus: {} ({} branch, {} frames)\n", branch.path(), branch.phase, phi.size());
  fmt::print(
      "K = phi P0 a (phi - phi_J)^(a-1) from each part's fit (range by the plateau criterion, `jamlines "
      "fit`); "
      "errors propagated from the fit covariance; K5 = phi dP/dphi of the data (five-point), the "
      "cross-check\n");
  for (const auto& e : runs) {
    const auto& r = e.report;
    fmt::print("\n{} transition: phi_J = {:.5f} ({}); K at phi = {:.5f} (phi_J + {})\n", e.which, r.phi_ref,
               e.source, r.phi_eval, a.offset);
    fmt::print("  {:<5} {:>11} {:>10} {:>11}   {:>10} {:>8} {:>10} {:>4}  {}\n", "part", "K", "err", "K5",
               "fit phi_J", "a", "P0", "n", "status");
    for (const auto& p : r.parts) {
      const auto& f = p.fit;
      fmt::print("  {:<5} {:>11} {:>10} {:>11}   {:>10} {:>8} {:>10} {:>4}  {}{}\n", p.name,
                 p.at_eval ? fmt::format("{:.5g}", p.at_eval->k) : "NA",
                 p.at_eval && p.at_eval->error ? fmt::format("{:.2g}", *p.at_eval->error) : "NA",
                 p.five_point_at_eval ? fmt::format("{:.5g}", *p.five_point_at_eval) : "NA",
                 f ? fmt::format("{:.6f}", f->params->phi_j) : "NA",
                 f ? fmt::format("{:.4f}", f->params->a) : "NA",
                 f ? fmt::format("{:.4g}", f->params->p0) : "NA", f ? std::to_string(f->n_points) : "NA",
                 f ? analysis::to_string(f->status) : "no fit",
                 p.at_eval && !p.at_eval->jammed ? " (not jammed here)" : "");
    }
    const auto s1 = sum_of(r, {"K_L", "K_S"}), s2 = sum_of(r, {"K_LL", "K_LS", "K_SS"});
    fmt::print("  sums: K_L + K_S = {}, K_LL + K_LS + K_SS = {}\n", s1 ? fmt::format("{:.5g}", *s1) : "NA",
               s2 ? fmt::format("{:.5g}", *s2) : "NA");
    if (a.curve) {
      fmt::print("\n  {:>10}", "phi");
      for (const auto& p : r.parts) fmt::print(" {:>11} {:>11}", p.name, p.name + "5");
      fmt::print("\n");
      for (std::size_t i = 0; i < r.phi.size(); ++i) {
        fmt::print("  {:>10.6f}", r.phi[i]);
        for (const auto& p : r.parts)
          fmt::print(" {:>11} {:>11}", p.k_fit[i] ? fmt::format("{:.5g}", *p.k_fit[i]) : "NA",
                     p.k_five_point[i] ? fmt::format("{:.5g}", *p.k_five_point[i]) : "NA");
        fmt::print("\n");
      }
    }
  }
  fmt::print("\n{}\n", sums_note);
  return 0;
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<Args>();
  a->input.add_to(sub);
  sub.add_option("--transition", a->transition, "which transition's phi_J: first, second or both (default)")
      ->check(CLI::IsMember({"first", "second", "both"}))
      ->default_val("both");
  sub.add_option("--phi-j", a->phi_j, "use this phi_J instead of the transitions");
  sub.add_option("--offset", a->offset, "K is read at phi_J + offset")
      ->default_val(0.01)
      ->check(CLI::Range(1e-9, 1.0));
  sub.add_flag("--relative", a->relative, "fit with relative residuals (model - P)/P");
  sub.add_flag("--curve", a->curve,
               "also K(phi) per frame from the fits and the five-point derivative (Figs. 9, 12)");
  sub.add_flag("--json", a->json, "JSON instead of text");
  return [a] { return run(*a); };
}

const Registration reg{"modulus", "bulk moduli K = phi dP/dphi per part at phi_J + 0.01 (Fig. 14)", setup};

}  // namespace
}  // namespace jamlines::cli
