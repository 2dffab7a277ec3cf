// run_setup: the options' derived setup and the file's parameters, for both drivers.
#include "producer/run_setup.hpp"

#include <cmath>
#include <fmt/core.h>
#include <numbers>
#include <stdexcept>

namespace jamlines::producer {

namespace {

double gamma_b_of(const RunOptions& o) { return std::isnan(o.gamma_b) ? o.material.gamma_n : o.gamma_b; }

/// The smallest diameter present, the unit of --skin and --near-shell (units of 2 r_L).
double smallest_diameter(const Scene& s) { return s.n_small > 0 ? 2.0 * s.r_small : 2.0 * s.r_large; }
double skin_of(const RunOptions& o, const Scene& s) { return o.skin * smallest_diameter(s); }

}  // namespace

std::string protocol_warning(const Protocol& pr) {
  const double strain = pr.max_cycle_strain_per_step();
  if (strain <= Protocol::kWarnStrainPerStep) return {};
  return fmt::format(
      "fast protocol: the box strains by {:.3g} per step of the cycle (above {:g}): phi_J, phi~_J and Z~ depend "
      "strongly on the rate here (bench/accuracy)",
      strain, Protocol::kWarnStrainPerStep);
}

const char* to_string(ProtocolKind k) { return k == ProtocolKind::Quasistatic ? "quasistatic" : "dem"; }

namespace {

/// Every option's range, before any kernel is built: the one place (with the option structs'
/// validate()) that names the flags.
void validate_options(const RunOptions& o, const Scene& scene) {
  o.material.validate();
  o.protocol.validate(scene);
  if (o.protocol_kind == ProtocolKind::Quasistatic) o.quasistatic.validate();
  if (!(o.dt_factor >= 5.0 && std::isfinite(o.dt_factor)))
    throw std::invalid_argument(fmt::format("--dt-factor must be >= 5, got {}", o.dt_factor));
  const double gb = gamma_b_of(o);
  if (!(gb >= 0.0 && std::isfinite(gb))) throw std::invalid_argument(fmt::format("--gamma-b must be >= 0, got {}", gb));
  if (!(o.skin > 0.0 && o.skin <= 2.0 && std::isfinite(o.skin)))
    throw std::invalid_argument(fmt::format("--skin must be in (0, 2] (units of the smallest diameter), got {}", o.skin));
  if (!(o.near_shell == 0.0 || (o.near_shell > 0.0 && o.near_shell < o.skin)))
    throw std::invalid_argument(
        fmt::format("--near-shell must be 0 (none) or in (0, --skin = {}), got {}", o.skin, o.near_shell));
  if (!(o.v_ini >= 0.0 && std::isfinite(o.v_ini)))
    throw std::invalid_argument(fmt::format("--v-ini must be >= 0, got {}", o.v_ini));
  if (!(o.checkpoint_interval > 0.0)) throw std::invalid_argument("--checkpoint-interval must be > 0");
}

}  // namespace

Setup make_setup(const RunOptions& o) {
  o.scene.validate();
  Scene scene = make_scene(o.scene);
  validate_options(o, scene);
  const ContactModel::Params contact = make_contact_params(scene, o.material, o.dt_factor);
  Protocol protocol(o.protocol, scene, contact.dt);
  if (o.protocol_kind == ProtocolKind::Dem && protocol.max_cycle_strain_per_step() > Protocol::kMaxStrainPerStep) {
    ProtocolParams paper = o.protocol;  // the strain per step goes as 1 / time_scale once steps are many
    paper.time_scale = 1.0;
    const double need = Protocol(paper, scene, contact.dt).max_cycle_strain_per_step() / Protocol::kMaxStrainPerStep;
    throw std::invalid_argument(fmt::format(
        "--time-scale {}: the box strains by {:.3g} in one step of the cycle (at most {:g}; overlaps near jamming are "
        "~1e-4 diameter): raise --time-scale to at least {:.2g}",
        o.protocol.time_scale, protocol.max_cycle_strain_per_step(), Protocol::kMaxStrainPerStep, need));
  }
  // The minimum image needs every box edge above twice the largest cutoff, at phimax.
  const double skin = skin_of(o, scene);
  double solid = static_cast<double>(scene.n_large) * std::pow(scene.r_large, 3) +
                 static_cast<double>(scene.n_small) * std::pow(scene.r_small, 3);
  solid *= 4.0 / 3.0 * std::numbers::pi;
  const double edge_min = std::cbrt(solid / protocol.params().phimax);
  const double r_max = scene.n_large > 0 ? scene.r_large : scene.r_small;
  if (edge_min < 2.0 * (2.0 * r_max + skin))
    throw std::invalid_argument(fmt::format(
        "--n {} is too small: at phimax the box edge {:.3g} is below twice the contact cutoff {:.3g}, which the "
        "minimum-image convention needs (use more particles)",
        o.scene.n, edge_min, 2.0 * r_max + skin));
  const double near_shell = o.near_shell * smallest_diameter(scene);
  return Setup{std::move(scene), contact, std::move(protocol), gamma_b_of(o), skin, near_shell};
}

RunInfo make_info(const RunOptions& o, const Setup& s) {
  RunInfo info;
  const auto n = static_cast<std::size_t>(s.scene.n());
  const auto nl = static_cast<std::size_t>(s.scene.n_large);
  info.species.resize(n);
  info.radius.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    info.species[i] = i < nl ? Species::Large : Species::Small;
    info.radius[i] = i < nl ? s.scene.r_large : s.scene.r_small;
  }
  info.format = "h5md";
  info.path = o.output;
  Parameters& p = info.parameters;
  const ProtocolParams& pp = s.protocol.params();
  p.set("n", s.scene.n());
  p.set("n_large", s.scene.n_large);
  p.set("n_small", s.scene.n_small);
  p.set("delta", s.scene.delta);
  p.set("x_s", s.scene.x_s);
  p.set("x_s_requested", o.scene.x_s);
  p.set("r_large", s.scene.r_large);
  p.set("r_small", s.scene.r_small);
  p.set("m_large", s.scene.m_large);
  p.set("m_small", s.scene.m_small);
  p.set("kappa_n", s.contact.kappa_n);
  p.set("gamma_n", s.contact.gamma_n);
  p.set("clip_tensile", std::int64_t{s.contact.clip_tensile ? 1 : 0});
  const char* names[3] = {"ll", "ls", "ss"};
  for (int t = 0; t < 3; ++t) {
    const auto ti = static_cast<std::size_t>(t);
    if (!s.contact.present[ti]) continue;
    p.set(fmt::format("t_c_{}", names[t]), s.contact.t_c[ti]);
    p.set(fmt::format("e_{}", names[t]), s.contact.restitution[ti]);
  }
  p.set("seed", static_cast<std::int64_t>(o.seed));
  p.set("phi_ini", pp.phi_ini);
  p.set("phi0", pp.phi0);
  p.set("phimax", pp.phimax);
  p.set("dphi", pp.dphi);
  p.set("skin", s.skin);
  p.set("protocol", std::string(to_string(o.protocol_kind)));
  if (o.protocol_kind == ProtocolKind::Quasistatic) {
    // No dynamics: no durations, time step, damping or initial velocities.
    const FireOptions& f = o.quasistatic.fire;
    p.set("minimiser", std::string("fire2"));
    p.set("force_tolerance", f.force_tolerance);
    p.set("max_iterations", f.max_iterations);
    p.set("refine_phi_j", o.quasistatic.refine_phi_j);
    p.set("compression_step", QuasistaticOptions::kCompressionStep);
  } else {
    p.set("gamma_b", s.gamma_b);
    p.set("dt", s.contact.dt);
    p.set("dt_factor", s.contact.dt_factor);
    p.set("fastest_pair_type", std::string(to_string(s.contact.fastest)));
    p.set("period", pp.period);
    p.set("loading_fraction", pp.loading_fraction);
    p.set("t_initial", pp.t_initial);
    p.set("t_compression", pp.t_compression);
    p.set("t_relaxation", pp.t_relaxation);
    p.set("time_scale", pp.time_scale);
    p.set("trace_interval", pp.trace_interval);
    p.set("v_ini", o.v_ini);
    p.set("near_shell", s.near_shell);
    p.set("total_steps", s.protocol.total_steps());
    if (const std::string w = protocol_warning(s.protocol); !w.empty()) p.set("warnings", w);
  }
  p.set("version", std::string(JAMLINES_VERSION));
  p.set("command_line", o.command_line);
  return info;
}

std::string fingerprint(const Parameters& p) {
  std::string s;
  for (const auto& [k, v] : p.all()) {
    // The near list changes the speed only (near_list.hpp): a run may resume with another.
    if (k == "command_line" || k == "version" || k == "near_shell") continue;
    s += k + "=";
    if (const auto* i = std::get_if<std::int64_t>(&v)) s += std::to_string(*i);
    if (const auto* d = std::get_if<double>(&v)) s += fmt::format("{}", *d);  // shortest exact form
    if (const auto* t = std::get_if<std::string>(&v)) s += *t;
    s += "\n";
  }
  return s;
}

void require_same_parameters(const Checkpoint& c, const std::string& fp) {
  if (c.fingerprint != fp)
    throw std::invalid_argument(fmt::format(
        "--resume: the checkpoint was written with other parameters (first difference: {}); give the same options",
        first_difference(c.fingerprint, fp)));
}

H5mdWriterOptions output_columns() {
  H5mdWriterOptions o;
  o.observables = {"volume_fraction", "kinetic_energy", "potential_energy", "pressure", "pressure_damping", "strain_rate"};
  o.trace_columns = {"volume_fraction", "kinetic_energy", "potential_energy", "pressure", "pressure_damping", "phase",
                     "contacts"};
  return o;
}

H5mdWriterOptions output_options(const Protocol& pr) {
  H5mdWriterOptions o = output_columns();
  // Five phase ends, step 0 (a frame when the initial phase is empty), the targets of both branches.
  o.frame_capacity = static_cast<std::size_t>(6 + 2 * pr.frame_targets());
  o.trace_capacity = static_cast<std::size_t>(pr.total_steps() / pr.trace_every() + 1);
  return o;
}

std::unique_ptr<H5mdWriter> reopen_output(const std::string& output, const Checkpoint& c, const H5mdWriterOptions& room) {
  std::unique_ptr<H5mdWriter> w = H5mdWriter::reopen(output, c.frames_written, room);
  for (const auto& t : c.trace_since_frame) w->append_trace(t.step, t.time, t.values);
  w->flush();
  return w;
}

std::string first_difference(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const std::size_t ie = a.find('\n', i), je = b.find('\n', j);
    const std::string la = a.substr(i, ie - i), lb = b.substr(j, je - j);
    if (la != lb) {
      const std::size_t ea = la.find('='), eb = lb.find('=');
      if (la.substr(0, ea) != lb.substr(0, eb)) return la.substr(0, ea);
      return fmt::format("{} (checkpoint: {}, now: {})", la.substr(0, ea), la.substr(ea + 1), lb.substr(eb + 1));
    }
    i = ie + 1, j = je + 1;
  }
  return "?";
}

std::string duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const auto t = static_cast<long long>(s + 0.5);
  if (t >= 3600) return fmt::format("{}h{:02}m", t / 3600, (t / 60) % 60);
  if (t >= 60) return fmt::format("{}m{:02}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}


}  // namespace jamlines::producer
