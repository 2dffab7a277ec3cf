// series_input: how transitions, fit and modulus get their frames (glue only): a series.tsv
// read by name, or a trajectory (H5MD, LAMMPS dump, MercuryDPM .data) analysed on the fly;
// the branch selected by phase; one-line errors naming file, frame and column.
#pragma once

#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/cli/output_file.hpp"
#include "analysis/cli/read_flags.hpp"
#include "analysis/position_resolution.hpp"
#include "analysis/series.hpp"
#include "analysis/series_tsv.hpp"
#include "analysis/transitions.hpp"
#include "formats/error.hpp"

namespace jamlines::cli {

/// Flags shared by the subcommands that read a series.
struct SeriesInputFlags {
  std::string file;
  std::string phase = "unloading";  ///< branch to analyse; "all" = every frame (foreign dumps)
  std::string save_series;          ///< trajectory input: keep the computed series.tsv here
  ReadFlags read;

  void add_to(CLI::App& sub) {
    sub.add_option(
           "FILE", file,
           "series.tsv (from `jamlines series`), or a trajectory (H5MD, LAMMPS dump, MercuryDPM .data) "
           "whose series is computed first")
        ->required();
    sub.add_option("--phase", phase,
                   "branch to analyse: unloading (default), loading, initial, compression, relaxation, unknown, or all "
                   "(every frame)")
        ->check(CLI::Validator(
            [](std::string& p) -> std::string {
              const auto code = phase_from_string(p);
              if (p == "all" || (code && p == to_string(*code))) return {};  // names, not codes
              return "'" + p + "' is not a phase: use initial, compression, relaxation, loading, unloading, "
                     "unknown or all";
            },
            "PHASE"));
    sub.add_option("--save-series", save_series,
                   "with a trajectory: also write the computed series.tsv here");
    read.add_to(sub);
  }
};

/// The frames of one branch of a series, looked up by column name.
struct SeriesBranch {
  analysis::SeriesTable table;
  std::vector<std::size_t> rows;  ///< rows of `table` on the branch, in file order
  std::string phase;

  const std::string& path() const { return table.path; }
  bool has(const std::string& name) const { return table.has(name); }
  /// The column on the branch (NaN where NA).
  std::vector<double> column(const std::string& name) const {
    std::vector<double> v;
    v.reserve(rows.size());
    for (std::size_t r : rows) v.push_back(table.at(r, name));
    return v;
  }
  /// Frame number of branch entry k (the "frame" column, else the row).
  std::int64_t frame_of(std::size_t k) const {
    if (table.has("frame")) {
      const double f = table.at(rows[k], "frame");
      if (std::isfinite(f)) return static_cast<std::int64_t>(f);
    }
    return static_cast<std::int64_t>(rows[k]);
  }
  /// The column, required to exist and be a number on every frame of the branch.
  std::vector<double> finite_column(const std::string& name) const {
    table.require({name});
    auto v = column(name);
    for (std::size_t k = 0; k < v.size(); ++k)
      if (!std::isfinite(v[k]))
        throw FormatError(path(),
                          fmt::format("column '{}' is NA or not finite on the {} branch", name, phase),
                          frame_of(k));
    return v;
  }
  /// The column if present and a number on every frame; empty when absent or NA
  /// throughout (a species or contact type that does not exist); an error when NA on some
  /// frames only.
  std::vector<double> optional_column(const std::string& name) const {
    if (!has(name)) return {};
    auto v = column(name);
    const auto na = std::count_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); });
    if (na == static_cast<std::ptrdiff_t>(v.size())) return {};
    if (na > 0) return finite_column(name);  // throws, naming the first bad frame
    return v;
  }
  /// Quantisation floor 1/(N sqrt 12) of a fraction of N particles (N from column nc).
  double fraction_noise_floor(const std::string& nc) const {
    if (!has(nc) || rows.empty()) return 1e-6;
    const double n = table.at(rows.front(), nc);
    return std::isfinite(n) && n > 0 ? 1.0 / (n * std::sqrt(12.0)) : 1e-6;
  }
};

/// Columns reported at each transition from the jammed side (those present in the file).
inline const std::vector<std::string>& transition_quantities() {
  static const std::vector<std::string> q = {
      "phi_tilde",  "phi_tilde_L", "phi_tilde_S", "Z",   "Z_tilde", "Z_tilde_LL", "Z_tilde_LS",
      "Z_tilde_SS", "Z_tilde_SL",  "n_L",         "n_S", "c_L",     "c_S",        "alpha_LL",
      "alpha_LS",   "alpha_SS",    "P",           "P_L", "P_S"};
  return q;
}

/// The transitions kernel's input from a branch: phi, n_L, n_S (needed), time and
/// energies (if present), and the quantities above; noise floors from N_L, N_S.
inline analysis::TransitionInput transition_input(const SeriesBranch& b,
                                                  analysis::TransitionOptions& options) {
  analysis::TransitionInput in;
  in.phi = b.finite_column("phi");
  b.table.require({"n_L", "n_S"});
  in.n_l = b.optional_column("n_L");
  in.n_s = b.optional_column("n_S");
  if (in.n_l.empty() && in.n_s.empty())
    throw FormatError(b.path(), "columns 'n_L' and 'n_S' are NA on every frame: no particles?");
  in.time = b.optional_column("time");
  in.e_kin = b.optional_column("E_kin");
  in.e_pot = b.optional_column("E_pot");
  for (const auto& name : transition_quantities())
    if (b.has(name)) in.quantities.emplace_back(name, b.column(name));
  options.noise_floor_l = b.fraction_noise_floor("N_L");
  options.noise_floor_s = b.fraction_noise_floor("N_S");
  return in;
}

/// Reads the series (computing it from a trajectory unless FILE ends in .tsv) and selects
/// the branch. Throws FormatError / std::invalid_argument with one-line messages.
inline SeriesBranch load_series_branch(const SeriesInputFlags& f, const char* command,
                                       std::size_t min_frames) {
  namespace fs = std::filesystem;
  SeriesBranch b;
  b.phase = f.phase;
  const bool is_tsv = fs::path(f.file).extension() == ".tsv";
  if (is_tsv) {
    if (!f.save_series.empty()) throw std::invalid_argument("--save-series: FILE is already a series.tsv");
    b.table = analysis::read_series_tsv(f.file);
  } else {
    if (!f.save_series.empty()) refuse_overwriting_input("--save-series", f.save_series, {f.file});
    auto reader = open_any(f.file, f.read.options());
    for (const auto& w : reader->warnings()) fmt::print(stderr, "jamlines {}: warning: {}\n", command, w);
    analysis::SeriesOptions o;
    const bool tty = ::isatty(STDERR_FILENO) == 1;
    if (tty)  // a progress line only on a terminal, so that errors stay one line in logs
      o.progress = [command](std::size_t done, std::size_t total) {
        fmt::print(stderr, "\rjamlines {}: series {}/{} frames", command, done, total);
        std::fflush(stderr);
      };
    const auto rows = analysis::compute_series(*reader, o);
    if (tty) fmt::print(stderr, "\r\033[K");
    const RunInfo& info = reader->info();
    const auto resolution = analysis::check_resolution(rows);
    if (resolution.too_coarse())
      fmt::print(stderr, "jamlines {}: warning: {}\n", command, analysis::resolution_warning(resolution, rows));
    const std::vector<std::string> notes = {
        fmt::format("source: {} ({}), computed by `jamlines {}` with the default series options", info.path,
                    info.format, command),
        analysis::resolution_note(resolution)};
    std::ostringstream out;
    analysis::write_series_tsv(out, rows, false, notes);
    const std::string text = out.str();
    if (!f.save_series.empty())
      write_output("--save-series", f.save_series, {f.file}, [&](std::ostream& dst) { dst << text; });
    b.table = analysis::read_series_tsv_text(text, f.file);
  }
  b.table.require(f.phase == "all" ? std::vector<std::string>{"phi"}
                                   : std::vector<std::string>{"phase", "phi"});
  std::map<std::string, std::size_t> seen;
  for (std::size_t r = 0; r < b.table.size(); ++r) {
    std::string ph = r < b.table.phase.size() ? b.table.phase[r] : std::string();
    if (ph.empty()) ph = "unknown";
    ++seen[ph];
    if (f.phase == "all" || ph == f.phase) b.rows.push_back(r);
  }
  if (b.rows.size() < min_frames) {
    std::string present;
    for (const auto& [name, n] : seen)
      present += fmt::format("{}{} {}", present.empty() ? "" : ", ", n, name);
    throw FormatError(b.path(),
                      fmt::format("{} frames on the {} branch, need at least {} (frames by phase: {}{})",
                                  b.rows.size(), f.phase, min_frames, present.empty() ? "none" : present,
                                  f.phase != "all" ? "; --phase all uses every frame" : ""));
  }
  return b;
}

}  // namespace jamlines::cli
