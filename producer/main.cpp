// jamlines-produce: command line of the producer (CLI11 only: parse, then run, which
// validates every option once before any work).
#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <map>
#include <string>

#include "formats/error.hpp"
#include "producer/run.hpp"

namespace {

std::string join_command_line(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (a.find_first_of(" \t\"'") != std::string::npos) a = "'" + a + "'";
    if (i) s += ' ';
    s += a;
  }
  return s;
}

/// The seed is stored as an int64 attribute: 0 .. 2^63 - 1. CLI11 alone would wrap "-1" and
/// saturate "99999999999999999999999" into 2^64 - 1, stored as -1.
CLI::Validator seed_range() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::int64_t v = 0;
        const char* end = text.data() + text.size();
        const auto res = std::from_chars(text.data(), end, v);
        if (text.empty() || res.ec != std::errc() || res.ptr != end || v < 0)
          return "must be an integer in [0, 9223372036854775807], got '" + text + "'";
        return {};
      },
      "0..2^63-1");
}

/// "--config FILE: line L: unknown key 'K'" for CLI11's "INI was not able to parse K": the
/// line is found by reading the file again (CLI11 does not keep it).
std::string unknown_config_key(const CLI::App& app, const std::string& what) {
  const std::string prefix = "INI was not able to parse ";
  if (what.rfind(prefix, 0) != 0) return what;
  std::string key = what.substr(prefix.size());
  const bool section = key.size() > 3 && key.compare(key.size() - 3, 3, ".++") == 0;  // CLI11's "[name]" marker
  if (section) key.resize(key.size() - 3);
  const std::string name = section ? "[" + key + "]" : key.substr(key.rfind('.') == std::string::npos ? 0 : key.rfind('.') + 1);
  const std::string file = app.get_config_ptr() ? app.get_config_ptr()->as<std::string>() : std::string();
  std::ifstream in(file);
  std::string line;
  int number = 0, found = 0;
  while (!found && std::getline(in, line)) {
    ++number;
    const auto b = line.find_first_not_of(" \t\"'");
    if (b != std::string::npos && line.compare(b, name.size(), name) == 0 &&
        (section || line.find_first_of("=:", b + name.size()) != std::string::npos))
      found = number;
  }
  const std::string where = "--config " + file + ": " + (found ? "line " + std::to_string(found) + ": " : "");
  if (section) return where + "section " + name + " holds no options: write the keys without a section";
  return where + "unknown key '" + key + "' (the keys are the long option names without dashes)";
}

}  // namespace

int main(int argc, char** argv) {
  using jamlines::producer::RunOptions;
  RunOptions o;
  CLI::App app{
      "jamlines-produce: DEM simulation of one bidisperse scene (N, delta, X_S, seed) through the protocol of\n"
      "Petit et al. (random start at phi_ini, compression to phi_0, relaxation, cosine loading to phi_max and\n"
      "unloading back to phi_0), written as H5MD. Dimensionless units: length 2 r_L, density 1, kappa_n = 1\n"
      "(time unit t_u = sqrt(m_u / kappa_n)). Options can also come from --config FILE (key = value, keys are\n"
      "the long option names without dashes)."};
  app.option_defaults()->always_capture_default();
  app.set_config("--config", "", "read options from this TOML/INI file (keys: the long option names)")
      ->type_name("FILE");
  app.allow_config_extras(CLI::config_extras_mode::error);  // a misspelt key is an error, not ignored
  app.set_version_flag("--version", std::string("jamlines-produce ") + JAMLINES_VERSION);

  app.add_option("--n", o.scene.n, "number of particles N = N_L + N_S (>= 2)");
  app.add_option("--delta", o.scene.delta, "size ratio r_S / r_L, in (0, 1]");
  app.add_option("--xs", o.scene.x_s, "volume concentration of small particles X_S, in [0, 1]");
  app.add_option("--seed", o.seed, "random seed of the initial placement and velocities")->check(seed_range());
  // Required unless --lammps-deck (checked in run(): validate() and write_deck()).
  app.add_option("-o,--output", o.output, "output H5MD file (its checkpoint is OUTPUT.ckpt); required unless --lammps-deck");
  app.add_option("--lammps-deck", o.lammps_deck,
                 "instead of simulating, write DIR/in.jamlines: a LAMMPS deck of the same scene, start and protocol "
                 "(pair granular hooke, fix viscous, fix deform) that dumps loading.lammpstrj and unloading.lammpstrj "
                 "at the frames' steps; its comments say what differs (producer/README_producer.md)")
      ->type_name("DIR");

  const std::map<std::string, jamlines::producer::ProtocolKind> kinds{
      {"dem", jamlines::producer::ProtocolKind::Dem}, {"quasistatic", jamlines::producer::ProtocolKind::Quasistatic}};
  app.add_option("--protocol", o.protocol_kind,
                 "dem: the paper's dynamics at the cosine cycle's rate; quasistatic: the zero-rate reference, each "
                 "state on the phi grid reached by an affine box step and FIRE 2.0 energy minimisation (durations, "
                 "dt and damping do not apply)")
      ->transform(CLI::CheckedTransformer(kinds, CLI::ignore_case).description(""))
      ->type_name("dem|quasistatic")
      ->default_str("dem");
  app.add_option("--force-tolerance", o.quasistatic.fire.force_tolerance,
                 "quasistatic: a state is relaxed when every particle's net force is below this fraction of the RMS "
                 "contact force (or no pair overlaps)");
  app.add_option("--max-iterations", o.quasistatic.fire.max_iterations,
                 "quasistatic: minimiser iterations per state before the state is reported as not converged (and "
                 "flagged in its frame)");
  app.add_option("--refine-phi-j", o.quasistatic.refine_phi_j,
                 "quasistatic: bisect between the unloading branch's last jammed and first unjammed states down to "
                 "this width in phi, writing each jammed state found (0: off)");
  app.add_option("--phi-ini", o.protocol.phi_ini, "volume fraction of the random start, in (0, 1)");
  app.add_option("--phi0", o.protocol.phi0,
                 "phi_0: end of compression, start and end of the cosine cycle, in (phi_ini, 1) "
                 "[default: 0.60, or 0.70 for delta < 0.25 with both species present]")
      ->default_str("by delta");
  app.add_option("--phimax", o.protocol.phimax,
                 "phi_max: turning point of the cosine cycle, in (phi_0, 1) [default: 0.82, or 0.95 for delta < 0.25 "
                 "with both species present]")
      ->default_str("by delta");
  app.add_option("--period", o.protocol.period, "period T of the cosine loading and unloading, units of t_u (paper: ~12000)");
  app.add_option("--loading-fraction", o.protocol.loading_fraction,
                 "the loading half of the cosine cycle lasts this fraction of T/2, the unloading half T/2 (the "
                 "transitions are read on unloading); 1: the paper's symmetric cycle. 0.1 moves no quantity read on "
                 "unloading beyond the seed spread (monodisperse and delta = 0.41; "
                 "data/accuracy/speed_vs_error.tsv) and saves ~40 % of a run");
  app.add_option("--t-initial", o.protocol.t_initial, "duration of the random start at phi_ini, units of t_u");
  app.add_option("--t-compression", o.protocol.t_compression, "duration of the compression phi_ini -> phi_0, units of t_u");
  app.add_option("--t-relaxation", o.protocol.t_relaxation, "duration of the relaxation at phi_0, units of t_u");
  app.add_option("--time-scale", o.protocol.time_scale,
                 "factor on every duration (period, phases, trace interval); 1: the paper's rate. Faster cycles "
                 "jam looser: at 0.1, phi~_J and Z~ at jamming come out ~0.07 and ~0.3 lower (phi_J and K within "
                 "0.003 and 3 %), and the paper's rate is itself 0.04-0.05 and 0.3 below the quasi-static limit "
                 "(--protocol quasistatic; data/accuracy/speed_vs_error.tsv)");
  app.add_option("--dphi", o.protocol.dphi, "snapshot spacing in phi on loading and unloading (dimensionless)");
  app.add_option("--trace-interval", o.protocol.trace_interval,
                 "time between samples of the fine trace (phi, energies, pressure), units of t_u (scaled by --time-scale)");

  app.add_option("--dt-factor", o.dt_factor,
                 "dt = t_c / dt-factor, t_c of the fastest contact type present (>= 5); 50 is the paper's. 10 moves "
                 "no measured quantity beyond the seed spread (monodisperse and delta = 0.41; "
                 "data/accuracy/speed_vs_error.tsv) at a fifth of the cost");
  app.add_option("--kappa-n", o.material.kappa_n, "normal stiffness kappa_n, units of kappa_u (1 is the model; it defines the unit of force per length)");
  app.add_option("--gamma-n", o.material.gamma_n, "normal contact damping (absolute, force per velocity), units of m_u / t_u");
  app.add_option("--gamma-b", o.gamma_b, "background damping on the velocity relative to the affine flow, units of m_u / t_u")
      ->default_str("gamma-n");
  app.add_flag("--clip-tensile", o.material.clip_tensile, "clip the tensile part of the dashpot force (paper: no)");
  app.add_option("--v-ini", o.v_ini,
                 "initial velocities: each component uniform in [-v, v], units of 2 r_L / t_u (mean removed)");
  app.add_option("--skin", o.skin, "Verlet skin, in units of the smallest diameter present");
  app.add_option("--near-shell", o.near_shell,
                 "shell of the near list that the pair loop tests each step, rebuilt from the Verlet list every few "
                 "steps, in units of the smallest diameter present (below --skin; 0: none). Speed only: the result "
                 "does not depend on it");

  app.add_option("--checkpoint-interval", o.checkpoint_interval, "wall-clock seconds between checkpoints");
  app.add_flag("--resume", o.resume, "continue the run of OUTPUT from OUTPUT.ckpt (same options required)");
  app.add_flag("--force", o.force, "overwrite an existing OUTPUT");
  app.add_flag("-q,--quiet", o.quiet, "no progress line on stderr");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "jamlines-produce: error: %s (see --help)\n", unknown_config_key(app, e.what()).c_str());
    return 2;
  }
  // NaN stands for "the default" in RunOptions (phi0, phimax by delta; gamma_b = gamma_n):
  // a NaN given on the command line is an error, not a request for the default.
  for (const char* flag : {"--phi0", "--phimax", "--gamma-b"}) {
    const double v = std::string(flag) == "--phi0"     ? o.protocol.phi0
                     : std::string(flag) == "--phimax" ? o.protocol.phimax
                                                       : o.gamma_b;
    if (app.count(flag) > 0 && std::isnan(v)) {
      std::fprintf(stderr, "jamlines-produce: error: %s must be a number, got nan\n", flag);
      return 2;
    }
  }
  o.command_line = join_command_line(argc, argv);
  // A file-size limit (ulimit -f) then fails the write with EFBIG, reported like a full
  // disk, instead of killing the run with SIGXFSZ mid-write.
  std::signal(SIGXFSZ, SIG_IGN);
  try {
    jamlines::producer::run(o);  // validates every option first, before any work
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "jamlines-produce: error: %s\n", e.what());
    return 2;
  } catch (const jamlines::producer::InstabilityError& e) {
    std::fprintf(stderr, "jamlines-produce: %s\n", e.what());
    return 3;
  } catch (const jamlines::producer::Interrupted& e) {
    std::fprintf(stderr, "jamlines-produce: %s\n", e.what());
    return 130;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jamlines-produce: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
