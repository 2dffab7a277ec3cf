// model: `jamlines model furnas|restitution`: the closed forms of the paper as tables, the
// Furnas lines against X_S (Sec. III, docs/conventions.md §6) and e_ij, t_c^ij against delta (Appendix A,
// Fig. 13), as text or JSON.
#include <fmt/core.h>

#include <memory>
#include <string>

#include "analysis/cli/models_json.hpp"
#include "analysis/cli/subcommand.hpp"
#include "analysis/models.hpp"

namespace jamlines::cli {
namespace {

struct Args {
  double phi_rcp = 0.64;
  std::size_t points_furnas = 21, points_restitution = 20;
  double delta_min = 0.05, delta_max = 1.0;
  analysis::ContactMaterial material;
  bool json = false;
};

std::string opt(const std::optional<double>& v, const char* spec) {
  return v ? fmt::format(fmt::runtime(spec), *v) : std::string("NA");
}

int furnas(const Args& a) {
  const auto rows = analysis::furnas_table(a.phi_rcp, a.points_furnas);
  const double xs = analysis::furnas_x_star(a.phi_rcp);
  if (a.json) {
    print_json({{"model", "furnas"},
                {"phi_rcp", a.phi_rcp},
                {"x_star", xs},
                {"phi_at_x_star", analysis::furnas_phi(a.phi_rcp, xs)},
                {"rows", rows}});
    return 0;
  }
  fmt::print("# Furnas model (Sec. III), phi_RCP = {}\n", a.phi_rcp);
  fmt::print("# large skeleton filled by small ones: phi = phi_RCP / (1 - X_S)\n");
  fmt::print("# small matrix holding large ones:     phi = phi_RCP / (X_S + phi_RCP (1 - X_S))\n");
  fmt::print("# they meet at X_S* = (1 - phi_RCP) / (2 - phi_RCP) = {:.6f}, phi = {:.6f}\n", xs,
             analysis::furnas_phi(a.phi_rcp, xs));
  fmt::print("{:>8}\t{:>14}\t{:>12}\t{:>10}\n", "X_S", "large_skeleton", "small_matrix", "phi");
  for (const auto& r : rows)
    fmt::print("{:>8.4f}\t{:>14}\t{:>12.6f}\t{:>10.6f}\n", r.x_s,
               std::isfinite(r.large_skeleton) ? fmt::format("{:.6f}", r.large_skeleton) : "inf",
               r.small_matrix, r.phi);
  return 0;
}

int restitution(const Args& a) {
  const auto rows = analysis::restitution_table(a.delta_min, a.delta_max, a.points_restitution, a.material);
  using analysis::PairType;
  const auto ss = analysis::overdamped_below(PairType::SS, a.material);
  const auto ls = analysis::overdamped_below(PairType::LS, a.material);
  if (a.json) {
    print_json({{"model", "restitution"},
                {"kappa_n", a.material.kappa_n},
                {"gamma_n", a.material.gamma_n},
                {"overdamped_below", {{"SS", ss}, {"LS", ls}}},
                {"rows", rows}});
    return 0;
  }
  fmt::print("# contact duration and restitution per pair type (Appendix A, eqs. A1-A5, Fig. 13)\n");
  fmt::print(
      "# kappa_n = {}, gamma_n = {} m_u / t_u; t_c in units of t_u; NA = overdamped (t_c imaginary)\n",
      a.material.kappa_n, a.material.gamma_n);
  fmt::print("# overdamped below delta = {} (SS), {} (LS)\n", opt(ss, "{:.5f}"), opt(ls, "{:.5f}"));
  fmt::print("{:>8}\t{:>9}\t{:>9}\t{:>9}\t{:>7}\t{:>7}\t{:>7}\n", "delta", "t_c_LL", "t_c_LS", "t_c_SS",
             "e_LL", "e_LS", "e_SS");
  for (const auto& r : rows)
    fmt::print("{:>8.4f}\t{:>9}\t{:>9}\t{:>9}\t{:>7}\t{:>7}\t{:>7}\n", r.delta, opt(r.t_c[0], "{:.5f}"),
               opt(r.t_c[1], "{:.5f}"), opt(r.t_c[2], "{:.5f}"), opt(r.e[0], "{:.4f}"), opt(r.e[1], "{:.4f}"),
               opt(r.e[2], "{:.4f}"));
  return 0;
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<Args>();
  sub.require_subcommand(1);
  sub.add_flag("--json", a->json, "JSON instead of a table");
  auto* f = sub.add_subcommand("furnas", "Furnas jamming lines against X_S (Sec. III)");
  f->add_option("--phi-rcp", a->phi_rcp, "monodisperse jamming density (0.64 with rattlers, 0.61 without)")
      ->default_val(0.64)
      ->check(CLI::Range(0.0, 1.0));
  f->add_option("--points", a->points_furnas, "rows, X_S evenly spaced in [0, 1]")
      ->default_val(21)
      ->check(CLI::Range(2, 100000));
  f->add_flag("--json", a->json, "JSON instead of a table");
  auto* r = sub.add_subcommand("restitution",
                               "restitution e_ij and contact duration t_c^ij against delta (Fig. 13)");
  r->add_option("--gamma-n", a->material.gamma_n, "normal damping gamma_n, units of m_u / t_u")
      ->default_val(0.0136)
      ->check(CLI::Range(0.0, 1e6));
  r->add_option("--kappa-n", a->material.kappa_n, "normal stiffness kappa_n, units of kappa_u")
      ->default_val(1.0)
      ->check(CLI::Range(1e-12, 1e12));
  r->add_option("--delta-min", a->delta_min, "smallest size ratio")
      ->default_val(0.05)
      ->check(CLI::Range(1e-9, 1.0));
  r->add_option("--delta-max", a->delta_max, "largest size ratio")
      ->default_val(1.0)
      ->check(CLI::Range(1e-9, 1.0));
  r->add_option("--points", a->points_restitution, "rows, delta evenly spaced")
      ->default_val(20)
      ->check(CLI::Range(1, 100000));
  r->add_flag("--json", a->json, "JSON instead of a table");
  return [a, f] { return f->parsed() ? furnas(*a) : restitution(*a); };
}

const Registration reg{
    "model", "closed forms of the paper: furnas (Sec. III) or restitution (Appendix A) tables", setup};

}  // namespace
}  // namespace jamlines::cli
