// lammps_deck: writes in.jamlines (the protocol's phases as LAMMPS runs), start.data (the
// producer's own placement) and the dump step lists.
#include "producer/lammps_deck.hpp"

#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace jamlines::producer {

namespace {

namespace fs = std::filesystem;

/// Round-trip text of a double, so that LAMMPS reads the producer's numbers exactly.
std::string num(double v) { return fmt::format("{:.17g}", v); }

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(fmt::format("--lammps-deck: cannot write {}", path.string()));
}

/// The start as a LAMMPS data file (atom_style sphere: id type diameter density x y z).
/// Density 1 makes LAMMPS's mass (4/3) pi r^3 the producer's m_L = pi/6, m_S = m_L delta^3.
std::string data_file(const Particles& p, const Box& box) {
  std::ostringstream s;
  s << "LAMMPS data file of jamlines-produce's random start (producer/placement.cpp); units of 2 r_L\n\n";
  s << p.size() << " atoms\n2 atom types\n\n";
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) s << "0 " << num(box.edge(a)) << ' ' << axes[a] << "lo " << axes[a] << "hi\n";
  s << "\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    s << i + 1 << ' ' << (i < p.n_large ? 1 : 2) << ' ' << num(2.0 * p.radius[i]) << " 1 " << num(p.x[i]) << ' '
      << num(p.y[i]) << ' ' << num(p.z[i]) << '\n';
  s << "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    s << i + 1 << ' ' << num(p.vx[i]) << ' ' << num(p.vy[i]) << ' ' << num(p.vz[i]) << " 0 0 0\n";
  return s.str();
}

/// One step per line, then a sentinel after the end of the protocol: LAMMPS reads the next
/// dump step after each dump (dump_modify every v_...) and the last read must not fail.
std::string steps_file(const std::vector<std::int64_t>& steps, std::int64_t sentinel) {
  std::string s;
  for (std::int64_t k : steps) s += fmt::format("{}\n", k);
  return s + fmt::format("{}\n", sentinel);
}

/// What the deck says first: what it is, how to run it, and how it differs from jamlines-produce.
std::string header(const Setup& st) {
  const Scene& sc = st.scene;
  const ProtocolParams& pp = st.protocol.params();
  return fmt::format(
      R"(# in.jamlines: jamlines-produce's scene and protocol as a LAMMPS deck (producer/lammps_deck.cpp).
# Written instead of a simulation by `jamlines-produce ... --lammps-deck DIR`.
# Run it from its directory: cd DIR && lmp -in in.jamlines   (or mpirun -np 2 lmp -in in.jamlines)
# Tested with LAMMPS 29 Sep 2021 (Debian lammps 20220106). Read the unloading branch with
#   jamlines transitions unloading.lammpstrj --phase all
# (a dump carries no phase: each branch has its own dump file, so "all" frames of
# unloading.lammpstrj are the unloading branch).
#
# Scene: N_L = {} large (type 1, diameter 1), N_S = {} small (type 2, diameter delta = {}),
# X_S = {}; start.data holds jamlines-produce's own random start (positions and velocities
# of the same seed), so the particles, radii and masses are the same.
# Units: lj read as dimensionless, length 2 r_L, density 1, kappa_n = 1 (docs/conventions.md §1).
# Protocol (steps, dt = {} t_u): initial {}, compression {}, relaxation {}, loading {},
# unloading {}; phi_ini = {}, phi0 = {}, phimax = {}, frames every dphi = {}.
#
# Same as jamlines-produce: the contact law f = kappa_n alpha + gamma_n d(alpha)/dt (pair granular
# hooke with 'damping velocity', i.e. gamma_n absolute, not mass-scaled; no tangential force;
# --clip-tensile as 'limit_damping'), the background damping -gamma_b v on the velocity relative to the
# affine flow (fix viscous: with fix deform 'remap x' LAMMPS stores exactly that velocity),
# the box law L(step) of every phase (fix deform with a variable of the step), the time step,
# and the steps of the frames (loading.steps, unloading.steps: the dumps' phi are the frames').
# What differs (each an O(dt) or O(strain rate) effect on one trajectory, not on the physics):
# - Time stepping: LAMMPS's velocity Verlet evaluates the dashpot and fix viscous with the
#   half-step velocity (first order in dt in the dissipation); jamlines-produce predicts the
#   full-step velocity (second order; producer/integrator.hpp).
# - Contact begin/end: jamlines-produce gives the dashpot the impulse of the part of the step
#   the pair touches (producer/contact_model.hpp); LAMMPS applies it for the whole step.
# - Affine part of d(alpha)/dt: jamlines-produce's dashpot sees -(v_i - v_j + (L'/L) x_ij).n,
#   LAMMPS's only the stored velocities (L'/L x_ij ~ 1e-5 diameters per t_u at the paper's rate).
# - Box update: fix deform changes the box at the end of a step, so the forces of a step see
#   the box of the previous step (a lag of one step's strain); jamlines-produce splits the
#   affine flow around the drift (Strang).
# - Output: dumps of id type radius x y z vx vy vz at the frame steps of loading and
#   unloading only (no fine trace, no frames of the other phases, no H5MD parameters).
# Two trajectories from the same start therefore separate (the dynamics is chaotic); what
# agrees is the statistics, e.g. phi_J of the first transition (tests/scripts/test_lammps_deck.py).

)",
      sc.n_large, sc.n_small, num(sc.delta), num(sc.x_s), num(st.protocol.dt()),
      st.protocol.end(Phase::Initial) - st.protocol.begin(Phase::Initial),
      st.protocol.end(Phase::Compression) - st.protocol.begin(Phase::Compression),
      st.protocol.end(Phase::Relaxation) - st.protocol.begin(Phase::Relaxation),
      st.protocol.end(Phase::Loading) - st.protocol.begin(Phase::Loading),
      st.protocol.end(Phase::Unloading) - st.protocol.begin(Phase::Unloading), num(pp.phi_ini), num(pp.phi0),
      num(pp.phimax), num(pp.dphi));
}

/// Atoms, contact law, integration and thermo output.
std::string model(const Setup& st) {
  const Scene& sc = st.scene;
  const double vsolid = 4.0 / 3.0 * std::numbers::pi *
                        (static_cast<double>(sc.n_large) * std::pow(sc.r_large, 3) +
                         static_cast<double>(sc.n_small) * std::pow(sc.r_small, 3));
  return fmt::format(
      R"(units           lj
dimension       3
boundary        p p p
atom_style      sphere
atom_modify     map array
# pair granular needs the velocities of ghost atoms (the dashpot).
comm_modify     vel yes
read_data       {data}
# Frictionless linear spring-dashpot: kappa_n = {kn}, gamma_n = {gn} (absolute, units m_u/t_u).
# 'tangential linear_nohistory 0 0' with zero friction adds no force and no torque.{clipnote}
pair_style      granular
pair_coeff      * * hooke {kn} {gn} tangential linear_nohistory 0.0 0.0 damping velocity{clip}
# Skin as jamlines-produce's (units of 2 r_L); the result does not depend on it.
neighbor        {skin} bin
neigh_modify    delay 0 every 1 check yes
# No torques, so translation alone (fix nve with the per-atom mass) is exact.
fix             integrate all nve
# Background damping -gamma_b v, gamma_b = {gb} m_u/t_u, on the velocity relative to the affine flow.
fix             background all viscous {gb}
timestep        {dt}
# phi from the box: solid volume {vs} (units of (2 r_L)^3).
variable        phi equal {vs}/vol
thermo_style    custom step time v_phi press ke pe
thermo_modify   norm no
thermo          {thermo}
)",
      fmt::arg("data", LammpsDeckFiles::data), fmt::arg("kn", num(st.contact.kappa_n)),
      fmt::arg("gn", num(st.contact.gamma_n)),
      fmt::arg("clipnote", st.contact.clip_tensile ? "\n# --clip-tensile: 'limit_damping' sets an attractive total normal force to zero." : ""),
      fmt::arg("clip", st.contact.clip_tensile ? " limit_damping" : ""), fmt::arg("skin", num(st.skin)), fmt::arg("gb", num(st.gamma_b)),
      fmt::arg("dt", num(st.protocol.dt())), fmt::arg("vs", num(vsolid)),
      fmt::arg("thermo", std::max<std::int64_t>(1, st.protocol.total_steps() / 20)));
}

/// One phase whose edges follow L = L_start + dL(step): fix deform with the change dL and its
/// time derivative, as equal-style variables of the absolute step (so that they do not depend
/// on where a run starts). `dl` and `dldt` are LAMMPS formulas in `step`.
std::string deformed_phase(const std::string& name, std::int64_t steps, const std::string& dl,
                           const std::string& dldt) {
  return fmt::format(
      R"(variable        dl_{n} equal {dl}
variable        dldt_{n} equal {dldt}
fix             {n} all deform 1 x variable v_dl_{n} v_dldt_{n} y variable v_dl_{n} v_dldt_{n} z variable v_dl_{n} v_dldt_{n} remap x
run             {steps}
unfix           {n}
)",
      fmt::arg("n", name), fmt::arg("dl", dl), fmt::arg("dldt", dldt), fmt::arg("steps", steps));
}

/// A half cosine of the edge from step k0 over n steps: dL = A (1 - cos(pi (step - k0) / n)),
/// units of 2 r_L, and its derivative per t_u.
std::pair<std::string, std::string> half_cosine(double amplitude, std::int64_t k0, std::int64_t n, double dt) {
  const std::string u = fmt::format("PI*(step-{})/{}", k0, n);
  return {fmt::format("{}*(1.0-cos({}))", num(amplitude), u),
          fmt::format("{}*sin({})", num(amplitude * std::numbers::pi / (static_cast<double>(n) * dt)), u)};
}

/// A dump of the columns jamlines reads, written at the steps listed in `steps_file`
/// (full precision: overlaps near jamming are ~1e-4 diameter).
std::string dump_open(const std::string& name, const char* steps_file, const char* dump_file) {
  return fmt::format(
      R"(variable        steps_{n} file {sf}
variable        next_{n} equal next(steps_{n})
dump            {n} all custom 1 {df} id type radius x y z vx vy vz
dump_modify     {n} every v_next_{n} sort id time yes format float %.17g
)",
      fmt::arg("n", name), fmt::arg("sf", steps_file), fmt::arg("df", dump_file));
}

/// The phases of producer/protocol.cpp Protocol::scale as LAMMPS runs.
std::string phases(const Setup& st, double edge_ini) {
  const Protocol& pr = st.protocol;
  const double dt = pr.dt();
  const double s0 = pr.scale_of_phi(pr.params().phi0), sf = pr.scale_of_phi(pr.params().phimax);
  const auto length = [&](Phase ph) { return pr.end(ph) - pr.begin(ph); };
  std::string s;
  s += "\n# ---- initial: random overlaps and velocities damp out at phi_ini\n";
  if (length(Phase::Initial) > 0) s += fmt::format("run             {}\n", length(Phase::Initial));
  s += "\n# ---- compression phi_ini -> phi0: half cosine of L (no jerk at either end)\n";
  const auto comp = half_cosine(0.5 * edge_ini * (s0 - 1.0), pr.begin(Phase::Compression), length(Phase::Compression), dt);
  s += deformed_phase("compression", length(Phase::Compression), comp.first, comp.second);
  s += "\n# ---- relaxation at phi0\n";
  if (length(Phase::Relaxation) > 0) s += fmt::format("run             {}\n", length(Phase::Relaxation));
  s += "\n# ---- loading phi0 -> phimax: the first half of paper eq. (1), L = L_f + (L_0 - L_f)/2 (1 + cos)\n";
  const std::int64_t sentinel = pr.total_steps() + 1;
  s += dump_open("loading", LammpsDeckFiles::loading_steps, LammpsDeckFiles::loading_dump);
  const auto load = half_cosine(-0.5 * edge_ini * (s0 - sf), pr.begin(Phase::Loading), length(Phase::Loading), dt);
  s += deformed_phase("loading", length(Phase::Loading), load.first, load.second);
  s += "undump          loading\n";
  s += "\n# ---- unloading phimax -> phi0: the second half of eq. (1); the transitions are read here\n";
  s += dump_open("unloading", LammpsDeckFiles::unloading_steps, LammpsDeckFiles::unloading_dump);
  const auto unload =
      half_cosine(0.5 * edge_ini * (s0 - sf), pr.begin(Phase::Unloading), length(Phase::Unloading), dt);
  s += deformed_phase("unloading", length(Phase::Unloading), unload.first, unload.second);
  s += "undump          unloading\n";
  s += fmt::format("print           \"jamlines deck done: step {} phi ${{phi}}\"\n", sentinel - 1);
  return s;
}

}  // namespace

std::vector<std::int64_t> frame_steps(const Protocol& pr, Phase ph) {
  std::vector<std::int64_t> steps;
  for (std::int64_t k = pr.begin(ph) + 1; k <= pr.end(ph); ++k)
    if (pr.writes_frame(k)) steps.push_back(k);
  return steps;
}

void write_lammps_deck(const std::string& dir, const Setup& setup, const Particles& start, const Box& box,
                       bool overwrite) {
  const fs::path d(dir);
  std::error_code ec;
  if (fs::exists(d / LammpsDeckFiles::deck, ec) && !overwrite)
    throw std::invalid_argument(
        fmt::format("--lammps-deck {}: it already holds {}: add --force to overwrite it", dir, LammpsDeckFiles::deck));
  fs::create_directories(d, ec);
  if (ec) throw std::runtime_error(fmt::format("--lammps-deck {}: cannot create the directory ({})", dir, ec.message()));
  const Protocol& pr = setup.protocol;
  // The box law is relative to the edge of the start (a cube); s0, sf scale it.
  const double edge_ini = box.edge(0);
  write_file(d / LammpsDeckFiles::data, data_file(start, box));
  write_file(d / LammpsDeckFiles::loading_steps, steps_file(frame_steps(pr, Phase::Loading), pr.total_steps() + 1));
  write_file(d / LammpsDeckFiles::unloading_steps,
             steps_file(frame_steps(pr, Phase::Unloading), pr.total_steps() + 1));
  write_file(d / LammpsDeckFiles::deck, header(setup) + model(setup) + phases(setup, edge_ini));
}

}  // namespace jamlines::producer
