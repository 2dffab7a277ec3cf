// contacts: `jamlines contacts FILE [--frame K | --step S]`: every snapshot quantity of one
// frame (contacts per type, rattlers, partial Z, overlaps, stress, pressures), text or JSON.
#include <fmt/core.h>
#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <string>

#include "analysis/cli/integer_flag.hpp"
#include "analysis/cli/json.hpp"
#include "analysis/cli/read_flags.hpp"
#include "analysis/cli/subcommand.hpp"
#include "analysis/series.hpp"
#include "analysis/series_tsv.hpp"
#include "formats/error.hpp"

namespace jamlines::cli {
namespace {

using analysis::Mat3;
using analysis::SnapshotQuantities;

struct ContactsArgs {
  std::string file;
  std::optional<std::size_t> frame;
  std::optional<std::int64_t> step;
  int k = 4;
  bool json = false, damping = false;
  std::optional<double> kappa_n, gamma_n;
  double strain_rate = 0.0;
  ReadFlags read;
};

const char* kConvention =
    "sigma_ab = (1/V) sum_contacts f_a l_b, l = x_i - x_j, f = kappa_n alpha n_ij (elastic); P = tr(sigma)/3 = "
    "P_LL + P_LS + P_SS (each mixed contact once); P_L = P_LL + P_LS/2, P_S = P_SS + P_LS/2, so P_L + P_S = P "
    "(Appendix B's P_L = P_LL + P_LS counts mixed contacts twice)";

std::string num(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return "NA";
  return fmt::format("{:.10g}", *v);
}
/// What `jamlines contacts` reports: one frame's snapshot quantities.
struct ContactsReport {
  std::string file, format;
  std::size_t frames = 0;  ///< in the file
  int k = 4;
  bool damping = false;
  analysis::SnapshotRow row;
};

void to_json(Json& j, const ContactsReport& c) {
  const SnapshotQuantities& q = c.row.q;
  j = {{"file", c.file},
       {"format", c.format},
       {"frames", c.frames},
       {"k", c.k},
       {"length_unit", q.length_unit},
       {"kappa_n", q.kappa_n},
       {"gamma_n", q.gamma_n},
       {"units",
        "lengths and overlaps in units of 2 r_L = length_unit; stress and pressures in kappa_n / (2 r_L); "
        "energies in kappa_n (2 r_L)^2"},
       {"pressure_convention", kConvention}};
  // The columns of series.tsv, under the same names.
  const auto& cols = analysis::series_columns(c.damping);
  const auto vals = analysis::series_values(c.row, c.damping);
  for (std::size_t i = 0; i < cols.size(); ++i)
    if (cols[i].name == "phase")
      j["phase"] = to_string(c.row.phase);
    else
      j[cols[i].name] = vals[i];
  j["contacts_tilde_LL"] = q.core_contacts[0];
  j["contacts_tilde_LS"] = q.core_contacts[1];
  j["contacts_tilde_SS"] = q.core_contacts[2];
  const auto by_type = [](const std::array<Mat3, 3>& m, const Mat3& total) {
    return Json{{"LL", m[0]}, {"LS", m[1]}, {"SS", m[2]}, {"total", total}};
  };
  j["stress"] = by_type(q.stress_by_type, q.stress);
  if (c.damping) {
    j["P_damp_LL"] = q.damping_pressure_by_type[0];
    j["P_damp_LS"] = q.damping_pressure_by_type[1];
    j["P_damp_SS"] = q.damping_pressure_by_type[2];
    j["stress_damp"] = by_type(q.damping_stress_by_type, q.damping_stress);
  }
}

void print_text(const ContactsReport& c) {
  const auto& row = c.row;
  const SnapshotQuantities& q = row.q;
  const int k = c.k;
  const bool damping = c.damping;
  fmt::print("{} ({}), frame {} of {}: step {}, time {}, phase {}\n", c.file, c.format, row.frame, c.frames, row.step,
             row.time, to_string(row.phase));
  fmt::print("units: lengths in 2 r_L = {} (file units); P in kappa_n/(2 r_L), kappa_n = {}; k-core k = {}\n\n",
             q.length_unit, q.kappa_n, k);
  fmt::print("{:<34}{:>16}{:>16}{:>16}\n", "per species", "large", "small", "all");
  fmt::print("{:<34}{:>16}{:>16}{:>16}\n", "N", q.n_large, q.n_small, q.n_particles);
  fmt::print("{:<34}{:>16}{:>16}{:>16}\n", "N~ (non-rattlers)", q.ntilde_large, q.ntilde_small,
             q.ntilde_large + q.ntilde_small);
  fmt::print("{:<34}{:>16}{:>16}\n", "n = N~/N", num(q.n_L), num(q.n_S));
  fmt::print("{:<34}{:>16}{:>16}\n", "c (fraction with >= 1 contact)", num(q.c_L), num(q.c_S));
  fmt::print("{:<34}{:>16}{:>16}{:>16}\n", "phi~ (non-rattler volume / V)", num(q.phi_tilde_L), num(q.phi_tilde_S),
             num(q.phi_tilde));
  fmt::print("{:<34}{:>16}{:>16}{:>16}\n", "phi (all particles)", "", "", num(q.phi));
  fmt::print("{:<34}{:>16}{:>16}\n", "Z~_LL, Z~_SS (eqs. 4, 6)", num(q.Z_tilde_LL), num(q.Z_tilde_SS));
  fmt::print("{:<34}{:>16}{:>16}\n", "Z~_LS, Z~_SL (eqs. 5, 7)", num(q.Z_tilde_LS), num(q.Z_tilde_SL));
  fmt::print("{:<34}{:>16}{:>16}{:>16}\n", "Z (all) / Z~ (non-rattlers)", "", "",
             num(q.Z) + " / " + num(q.Z_tilde));
  fmt::print("{:<34}{:>16}{:>16}{:>16}\n\n", "P_L, P_S (= P_ii + P_LS/2), P", num(q.P_L), num(q.P_S), num(q.P));
  fmt::print("{:<34}{:>16}{:>16}{:>16}{:>16}\n", "per contact type", "LL", "LS", "SS", "all");
  const std::size_t all = q.contacts[0] + q.contacts[1] + q.contacts[2];
  fmt::print("{:<34}{:>16}{:>16}{:>16}{:>16}\n", "contacts", q.contacts[0], q.contacts[1], q.contacts[2], all);
  fmt::print("{:<34}{:>16}{:>16}{:>16}{:>16}\n", "contacts between non-rattlers", q.core_contacts[0],
             q.core_contacts[1], q.core_contacts[2], q.core_contacts[0] + q.core_contacts[1] + q.core_contacts[2]);
  fmt::print("{:<34}{:>16}{:>16}{:>16}\n", "mean overlap [2 r_L]", num(q.alpha_mean[0]), num(q.alpha_mean[1]),
             num(q.alpha_mean[2]));
  fmt::print("{:<34}{:>16}{:>16}{:>16}\n", "max overlap [2 r_L]", num(q.alpha_max[0]), num(q.alpha_max[1]),
             num(q.alpha_max[2]));
  fmt::print("{:<34}{:>16}{:>16}{:>16}{:>16}\n", "pressure P_ij (elastic)", num(q.pressure_by_type[0]),
             num(q.pressure_by_type[1]), num(q.pressure_by_type[2]), num(q.P));
  if (damping)
    fmt::print("{:<34}{:>16}{:>16}{:>16}{:>16}\n", "pressure, dashpot part", num(q.damping_pressure_by_type[0]),
               num(q.damping_pressure_by_type[1]), num(q.damping_pressure_by_type[2]), num(q.P_damp));
  fmt::print("\nstress tensor sigma (elastic, all contacts):\n");
  for (const auto& r : q.stress) fmt::print("  {:>18.10g}{:>18.10g}{:>18.10g}\n", r[0], r[1], r[2]);
  fmt::print("\nE_pot = {}   E_kin = {}   (kappa_n (2 r_L)^2)\n", num(q.E_pot), num(q.E_kin));
  fmt::print("convention: {}\n", kConvention);
}

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<ContactsArgs>();
  sub.add_option("FILE", a->file, "trajectory: H5MD, LAMMPS dump or MercuryDPM .data")->required();
  auto* fr = sub.add_option("--frame", a->frame, "frame index (0-based; default 0)")->check(integer_in(0));
  auto* st = sub.add_option("--step", a->step, "the frame with this simulation step");
  fr->excludes(st);
  st->excludes(fr);
  sub.add_option("--k", a->k, "rattlers: particles with fewer than k contacts are removed recursively")
      ->default_val(4)
      ->check(integer_in(1, INT32_MAX));
  sub.add_flag("--json", a->json, "print JSON instead of text");
  sub.add_flag("--damping", a->damping, "also the dashpot part of the stress (needs velocities and gamma_n)");
  sub.add_option("--kappa-n", a->kappa_n, "normal stiffness when the file does not store kappa_n (default 1)");
  sub.add_option("--gamma-n", a->gamma_n, "normal damping when the file does not store gamma_n (for --damping)");
  sub.add_option("--strain-rate", a->strain_rate,
                 "for --damping: L'/L (1/t_u) when velocities are relative to the affine flow and the frame has no "
                 "strain_rate observable (default 0)");
  a->read.add_to(sub);
  return [a] {
    analysis::RattlerOptions ro{a->k};
    ro.validate();
    analysis::PartialsOptions po;
    if (a->kappa_n) po.kappa_n = *a->kappa_n;
    po.gamma_n = a->gamma_n;
    po.damping = a->damping;
    po.strain_rate = a->strain_rate;
    po.validate();
    auto reader = open_any(a->file, a->read.options());
    for (const auto& w : reader->warnings()) fmt::print(stderr, "jamlines contacts: warning: {}\n", w);
    std::size_t k = a->frame.value_or(0);
    if (a->step) k = analysis::find_frame_by_step(*reader, *a->step);
    analysis::check_frame_index(*reader, k);
    const Frame frame = reader->read_frame(k);
    po = analysis::with_run_parameters(po, reader->info());
    analysis::SnapshotAnalyzer an(ro, po);
    analysis::SnapshotRow row;
    row.frame = k;
    row.step = frame.step;
    row.time = frame.time;
    row.phase = frame.phase;
    try {
      row.q = an.analyze(reader->info(), frame);
    } catch (const FormatError&) {
      throw;
    } catch (const std::exception& e) {
      throw FormatError(reader->info().path, e.what(), static_cast<std::int64_t>(k));
    }
    const ContactsReport report{reader->info().path, reader->info().format, reader->frame_count(), a->k, a->damping,
                                row};
    if (a->json)
      print_json(report);
    else
      print_text(report);
    return 0;
  };
}

const Registration reg{"contacts",
                       "contacts, rattlers, partial contact numbers, overlaps and pressures of one frame", setup};

}  // namespace
}  // namespace jamlines::cli
