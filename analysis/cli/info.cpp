// info: `jamlines info FILE`: what a trajectory holds (format, frames, species, box, phi range,
// stored parameters, reader warnings), as text or JSON.
#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "analysis/cli/json.hpp"
#include "analysis/cli/read_flags.hpp"
#include "analysis/cli/subcommand.hpp"
#include "formats/h5md_reader.hpp"
#include "formats/trajectory_reader.hpp"

namespace jamlines::cli {
namespace {

/// Everything `info` reports, gathered once and then printed in either form.
struct Summary {
  std::string file, format;
  std::size_t frames = 0, n = 0, n_large = 0, n_small = 0;
  std::optional<double> r_large, r_small;
  double delta = 1.0, x_s = 0.0;
  std::optional<std::int64_t> step_first, step_last;
  std::optional<double> time_first, time_last;
  std::optional<Vec3> box_first, box_last;
  double phi_min = std::numeric_limits<double>::infinity(), phi_max = -std::numeric_limits<double>::infinity();
  std::map<std::string, std::size_t> phases;  ///< frames per phase name
  bool has_velocity = false;
  std::optional<int> schema_version;  ///< H5MD only
  std::optional<std::string> particle_group;
  std::optional<bool> has_trace;
  Parameters parameters;
  std::vector<std::string> warnings;
};

/// Reads every frame (phi needs each frame's box; reading also checks every frame), with
/// a progress line on stderr when it is a terminal and the file is long.
Summary summarize(TrajectoryReader& r, const std::string& path) {
  Summary s;
  const RunInfo& info = r.info();
  s.file = path;
  s.format = info.format;
  s.frames = r.frame_count();
  s.n = info.size();
  s.n_large = info.count(Species::Large);
  s.n_small = info.count(Species::Small);
  s.r_large = info.radius_of(Species::Large);
  s.r_small = info.radius_of(Species::Small);
  s.delta = info.size_ratio();
  s.x_s = info.small_volume_concentration();
  s.parameters = info.parameters;
  if (auto* h5 = dynamic_cast<H5mdReader*>(&r)) {
    s.schema_version = h5->schema_version();
    s.particle_group = h5->particle_group();
    s.has_trace = h5->has_trace();
  }
  const bool progress = isatty(STDERR_FILENO) == 1 && s.frames > 20;
  auto last_print = std::chrono::steady_clock::now();
  const double solid = info.solid_volume();
  for (std::size_t k = 0; k < s.frames; ++k) {
    const Frame f = r.read_frame(k);
    if (k == 0) {
      s.step_first = f.step;
      s.time_first = f.time;
      s.box_first = f.box.edges();
      s.has_velocity = !f.velocity.empty();
    }
    s.step_last = f.step;
    s.time_last = f.time;
    s.box_last = f.box.edges();
    const double phi = solid / f.box.volume();
    s.phi_min = std::min(s.phi_min, phi);
    s.phi_max = std::max(s.phi_max, phi);
    ++s.phases[to_string(f.phase)];
    if (progress && std::chrono::steady_clock::now() - last_print > std::chrono::milliseconds(200)) {
      fmt::print(stderr, "\rjamlines info: frame {}/{}", k + 1, s.frames);
      std::fflush(stderr);
      last_print = std::chrono::steady_clock::now();
    }
  }
  if (progress) fmt::print(stderr, "\r\033[K");
  s.warnings = r.warnings();
  return s;
}

std::string param_text(const ParamValue& v) {
  if (const auto* i = std::get_if<std::int64_t>(&v)) return std::to_string(*i);
  if (const auto* d = std::get_if<double>(&v)) return fmt::format("{}", *d);
  return std::get<std::string>(v);
}

std::string edges_text(const Vec3& e) { return fmt::format("{:.10g} x {:.10g} x {:.10g}", e[0], e[1], e[2]); }

void print_text(const Summary& s) {
  const auto row = [](const char* key, const std::string& value) { fmt::print("{:<12} {}\n", key, value); };
  row("file", s.file);
  row("format", s.format);
  if (s.schema_version) row("schema", fmt::format("jamlines H5MD schema {} (0 = not written by jamlines), particles/{}",
                                                  *s.schema_version, *s.particle_group));
  row("frames", std::to_string(s.frames));
  row("N", fmt::format("{} (N_L {}, N_S {})", s.n, s.n_large, s.n_small));
  row("radii", fmt::format("r_L {}, r_S {}", s.r_large ? fmt::format("{:.10g}", *s.r_large) : "-",
                           s.r_small ? fmt::format("{:.10g}", *s.r_small) : "-"));
  row("delta", fmt::format("{:.10g} (r_S / r_L)", s.delta));
  row("X_S", fmt::format("{:.10g} (N_S r_S^3 / (N_L r_L^3 + N_S r_S^3))", s.x_s));
  if (s.frames > 0) {
    row("steps", fmt::format("{} .. {}", *s.step_first, *s.step_last));
    row("time", fmt::format("{:.10g} .. {:.10g}", *s.time_first, *s.time_last));
    row("box", fmt::format("{} (first frame), {} (last frame)", edges_text(*s.box_first), edges_text(*s.box_last)));
    row("phi", fmt::format("{:.10g} .. {:.10g} (min, max over {} frames)", s.phi_min, s.phi_max, s.frames));
    std::string phases;
    for (const auto& [name, count] : s.phases) phases += fmt::format("{}{} {}", phases.empty() ? "" : ", ", name, count);
    row("phases", phases);
    row("velocities", s.has_velocity ? "yes" : "no");
  }
  if (s.has_trace) row("trace", *s.has_trace ? "yes (/jamlines/trace)" : "no");
  if (s.parameters.all().empty()) {
    row("parameters", "(none stored in the file)");
  } else {
    fmt::print("parameters\n");
    for (const auto& [key, value] : s.parameters.all()) fmt::print("  {:<18} {}\n", key, param_text(value));
  }
  if (s.warnings.empty()) {
    row("warnings", "none");
  } else {
    fmt::print("warnings\n");
    for (const auto& w : s.warnings) fmt::print("  {}\n", w);
  }
}

void to_json(Json& j, const Summary& s) {
  j = {{"file", s.file}, {"format", s.format}};
  if (s.schema_version) {
    j["schema_version"] = *s.schema_version;
    j["particle_group"] = *s.particle_group;
  }
  j["frames"] = s.frames;
  j["n"] = s.n;
  j["n_large"] = s.n_large;
  j["n_small"] = s.n_small;
  j["r_large"] = s.r_large;
  j["r_small"] = s.r_small;
  j["delta"] = s.delta;
  j["x_s"] = s.x_s;
  j["steps"] = {s.step_first, s.step_last};
  j["time"] = {s.time_first, s.time_last};
  j["box_first"] = s.box_first;
  j["box_last"] = s.box_last;
  j["phi"] = s.frames ? Json{s.phi_min, s.phi_max} : Json{nullptr, nullptr};
  j["phases"] = s.phases;
  j["velocities"] = s.has_velocity;
  if (s.has_trace) j["trace"] = *s.has_trace;
  auto& params = j["parameters"] = Json::object();
  for (const auto& [key, value] : s.parameters.all()) std::visit([&](const auto& v) { params[key] = v; }, value);
  j["warnings"] = s.warnings;
}

struct InfoCommand {
  std::string file;
  ReadFlags read;
  bool json = false;
};

const Registration reg{"info", "what a trajectory file holds: format, frames, species, box and phi range, parameters",
                       [](CLI::App& sub) -> std::function<int()> {
                         auto cmd = std::make_shared<InfoCommand>();
                         sub.add_option("FILE", cmd->file, "H5MD, LAMMPS text dump or MercuryDPM .data file")->required();
                         cmd->read.add_to(sub);
                         sub.add_flag("--json", cmd->json, "print one JSON object instead of text");
                         return [cmd] {
                           const auto reader = open_any(cmd->file, cmd->read.options());
                           const Summary s = summarize(*reader, cmd->file);
                           if (cmd->json) print_json(s);
                           else print_text(s);
                           return 0;
                         };
                       }};

}  // namespace
}  // namespace jamlines::cli
