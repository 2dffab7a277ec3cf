// run: the protocol loop around Dynamics, with output, checkpoints and progress.
#include "producer/run.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/core.h>
#include <memory>
#include <numbers>
#include <omp.h>

#include "formats/h5md_writer.hpp"
#include "formats/snapshot.hpp"
#include "producer/checkpoint.hpp"
#include "producer/integrator.hpp"
#include "producer/lammps_deck.hpp"
#include "producer/observables.hpp"
#include "producer/particles.hpp"
#include "producer/run_setup.hpp"
#include "producer/signal_guard.hpp"

namespace jamlines::producer {

namespace {

/// With threads > 1, the domains' shares of the last list build and how often the
/// balancer changed them (domain_balance.hpp), for the summary line.
std::string domain_note(const Dynamics& d) {
  const std::vector<double>& sh = d.list().shares();
  if (sh.size() < 2) return {};
  std::string s = "; domain shares";
  for (std::size_t k = 0; k < sh.size(); ++k) s += fmt::format("{}{:.3f}", k == 0 ? " " : "/", sh[k]);
  return s + fmt::format(" ({} changes this session)", d.balancer().changes());
}

/// The written state: positions wrapped with Box::wrap, as the analysis will read them.
struct Snapshot {
  std::vector<Vec3> position, velocity;
  void fill(const Particles& p, const Box& box) {
    const std::size_t n = p.size();
    position.resize(n);
    velocity.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      position[i] = box.wrap(p.position(i));
      velocity[i] = p.velocity(i);
    }
  }
  /// The filled state in the particles' own order: order[k] is the own index of entry k
  /// (Dynamics::order(); empty: the same order).
  void in_own_order(const std::vector<std::uint32_t>& order, std::vector<Vec3>& pos, std::vector<Vec3>& vel) const {
    if (order.empty()) {
      pos = position, vel = velocity;
      return;
    }
    pos.resize(position.size());
    vel.resize(velocity.size());
    for (std::size_t k = 0; k < order.size(); ++k) pos[order[k]] = position[k], vel[order[k]] = velocity[k];
  }
};

}  // namespace

std::string checkpoint_path(const std::string& output) { return output + ".ckpt"; }

void validate(const RunOptions& o) {
  if (o.output.empty()) throw std::invalid_argument("-o/--output is required");
  (void)make_setup(o);
  namespace fs = std::filesystem;
  std::error_code ec;
  if (o.resume && o.force) throw std::invalid_argument("--resume and --force exclude each other");
  if (o.resume) {
    if (!fs::exists(o.output, ec))
      throw std::invalid_argument(fmt::format("--resume: output {} does not exist", o.output));
    if (!fs::exists(checkpoint_path(o.output), ec))
      throw std::invalid_argument(fmt::format(
          "--resume: {} has no checkpoint {}: the run finished (its checkpoint is removed at the end) or was stopped "
          "before writing one; use --force to start it again",
          o.output, checkpoint_path(o.output)));
  } else if (fs::exists(o.output, ec) && !o.force) {
    throw std::invalid_argument(
        fmt::format("output {} exists: add --force to overwrite it or --resume to continue it", o.output));
  }
}

void write_deck(const RunOptions& o) {
  if (o.protocol_kind != ProtocolKind::Dem)
    throw std::invalid_argument("--lammps-deck writes the dem protocol only: --protocol quasistatic has no LAMMPS deck");
  if (!o.output.empty()) throw std::invalid_argument("--lammps-deck writes a deck instead of simulating: drop -o/--output");
  if (o.resume) throw std::invalid_argument("--lammps-deck and --resume exclude each other");
  const Setup s = make_setup(o);
  // The start of run(): the same generator, placement and particle order.
  Random rng(o.seed);
  Particles particles = Particles::of_scene(s.scene);
  PlacementParams pl;
  pl.phi_ini = s.protocol.params().phi_ini;
  pl.v_ini = o.v_ini;
  const Box box = place_randomly(particles, pl, rng);
  write_lammps_deck(o.lammps_deck, s, particles, box, o.force);
}

void run(const RunOptions& o) {
  if (!o.lammps_deck.empty()) return write_deck(o);
  if (o.protocol_kind == ProtocolKind::Quasistatic) return run_quasistatic(o);
  validate(o);
  const Setup s = make_setup(o);
  const Protocol& pr = s.protocol;
  RunInfo info = make_info(o, s);
  const std::string fp = fingerprint(info.parameters);
  const std::string ckpt = checkpoint_path(o.output);
  omp_set_dynamic(0);

  DynamicsParams dp;
  dp.contact = s.contact;
  dp.gamma_b = s.gamma_b;
  dp.skin = s.skin;
  dp.near_shell = s.near_shell;
  dp.threads = o.threads;
  dp.balance_domains = o.balance;

  Random rng(o.seed);
  Particles particles = Particles::of_scene(s.scene);
  std::unique_ptr<Dynamics> dyn;
  std::unique_ptr<H5mdWriter> writer;
  std::int64_t step = 0, last_frame_step = -1;
  std::vector<TraceSample> trace_since_frame;
  double wall_before = 0.0, energy_max = 0.0;
  std::int64_t builds_before = 0;

  if (o.resume) {
    Checkpoint c = load_checkpoint(ckpt);
    require_same_parameters(c, fp);
      rng.set_state(c.rng_state);
    load_particles(c, particles);
    Particles state = particles;
    dyn = std::make_unique<Dynamics>(std::move(particles), Box(c.ref_edges), dp);
    dyn->restore(state, c.scale, c.rate, c.order, c.dynamics_steps);
    writer = reopen_output(o.output, c, output_options(pr));
    step = c.step;
    last_frame_step = c.last_frame_step;
    trace_since_frame = std::move(c.trace_since_frame);
    wall_before = c.wall_seconds;
    energy_max = c.energy_max;
    builds_before = c.list_builds;
  } else {
    std::error_code ec;
    std::filesystem::remove(ckpt, ec);  // a stale checkpoint of an overwritten run
    PlacementParams pl;
    pl.phi_ini = pr.params().phi_ini;
    pl.v_ini = o.v_ini;
    const Box box = place_randomly(particles, pl, rng);
    dyn = std::make_unique<Dynamics>(std::move(particles), box, dp);
    H5mdWriterOptions wo = output_options(pr);
    wo.overwrite = o.force;
    writer = std::make_unique<H5mdWriter>(o.output, info, wo);
  }

  SignalGuard signals;
  const bool tty = isatty(STDERR_FILENO) != 0;
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto t_ckpt = t_start, t_prog = t_start;
  std::int64_t prog_step = step;
  const double n_particles = static_cast<double>(s.scene.n());
  const double dt = pr.dt();
  Snapshot snap;
  bool progress_open = false;

  // A frame's observables come from its positions as written (the analysis recomputes
  // them to round-off); a trace sample alone takes the sums of the step's own force loop.
  const double solid = info.solid_volume();
  auto observe = [&](bool frame, bool from_step) {
    if (!frame && from_step) {
      const ContactSums& cs = dyn->last_sums();
      const double vol = dyn->box().volume();
      Observables ob;
      ob.volume_fraction = solid / vol;
      ob.kinetic_energy = dyn->last_kinetic_energy();
      ob.potential_energy = cs.potential_energy;
      ob.pressure = cs.virial / (3.0 * vol);
      ob.pressure_damping = cs.virial_damping / (3.0 * vol);
      ob.contacts = cs.contacts;
      return ob;
    }
    // In the integrator's internal order, which its list indexes; the frame is written
    // in the particles' own order (Snapshot::in_own_order).
    const Particles& st = dyn->state();
    snap.fill(st, dyn->box());
    return compute_observables(dyn->box(), snap.position, snap.velocity, st.radius, st.mass, dyn->list(), s.contact,
                               dyn->rate(), o.threads);
  };
  auto write_checkpoint = [&](std::int64_t k) {
    writer->flush();
    Checkpoint c;
    c.fingerprint = fp;
    c.step = k;
    c.scale = dyn->scale();
    c.rate = dyn->rate();
    c.ref_edges = dyn->ref_edges();
    c.rng_state = rng.state();
    c.frames_written = writer->frames_written();
    c.last_frame_step = last_frame_step;
    c.trace_since_frame = trace_since_frame;
    c.wall_seconds = wall_before + std::chrono::duration<double>(clock::now() - t_start).count();
    c.energy_max = energy_max;
    c.list_builds = builds_before + dyn->list().builds();
    store_particles(dyn->particles(), c);
    c.dynamics_steps = dyn->steps();
    c.order = dyn->order();
    save_checkpoint(ckpt, c);
  };
  auto end_progress_line = [&] {
    if (progress_open) std::fputc('\n', stderr);
    progress_open = false;
  };
  auto unstable = [&](std::int64_t k, const std::string& what, const std::string& remedy) {
    end_progress_line();
    writer->flush();
    return InstabilityError(fmt::format(
        "unstable at step {} (t = {:.6g}, phase {}): {}; {}. Frames written so far are kept in {}", k,
        static_cast<double>(k) * dt, to_string(pr.phase_of(k)), what, remedy, o.output));
  };
  // Samples and frames of step k (also step 0 of a fresh run).
  auto record = [&](std::int64_t k, bool from_step) {
    const bool trace = k % pr.trace_every() == 0;
    const bool frame = pr.writes_frame(k);
    if (!trace && !frame) return;
    const Observables ob = observe(frame, from_step);
    const double etot = ob.kinetic_energy + ob.potential_energy;
    // Energy enters only through the random start and the box's work; a kinetic energy
    // far above anything seen before is a numerical blow-up.
    if (!(ob.kinetic_energy <= 100.0 * energy_max + 1e-300) && k > 0)
      throw unstable(k, fmt::format("kinetic energy {:.3g} exceeds 100 x the largest total energy so far ({:.3g})",
                                    ob.kinetic_energy, energy_max),
                     fmt::format("increase --dt-factor (now {})", o.dt_factor));
    energy_max = std::max(energy_max, etot);
    const std::map<std::string, double> values = {{"volume_fraction", ob.volume_fraction},
                                                  {"kinetic_energy", ob.kinetic_energy},
                                                  {"potential_energy", ob.potential_energy},
                                                  {"pressure", ob.pressure},
                                                  {"pressure_damping", ob.pressure_damping}};
    if (trace) {
      std::map<std::string, double> tv = values;
      tv["phase"] = static_cast<double>(static_cast<int>(pr.phase_of(k)));
      tv["contacts"] = static_cast<double>(ob.contacts);
      writer->append_trace(k, static_cast<double>(k) * dt, tv);
      trace_since_frame.push_back({k, static_cast<double>(k) * dt, tv});
    }
    if (frame) {
      Frame f;
      f.step = k;
      f.time = static_cast<double>(k) * dt;
      f.phase = pr.phase_of(k);
      f.box = dyn->box();
      snap.in_own_order(dyn->order(), f.position, f.velocity);
      f.observables = values;
      // L'/L at this step: the analysis adds the affine part rate * l to d(alpha)/dt of
      // the dashpot pressure, as the force loop does (velocities are peculiar).
      f.observables["strain_rate"] = dyn->rate();
      writer->append(f);
      last_frame_step = k;
      trace_since_frame.clear();  // the writer keeps samples up to the last frame on reopen
    }
  };

  if (!o.resume) {
    record(0, false);
    write_checkpoint(0);  // from the start on, --resume has something to continue
  }
  if (!o.quiet && info.parameters.has("warnings"))
    std::fprintf(stderr, "jamlines-produce: warning: %s\n", info.parameters.get_string("warnings")->c_str());
  const std::int64_t total = pr.total_steps();
  std::vector<Dynamics::StepBox> boxes;
  while (step < total) {
    // The steps up to the next one that records (a trace sample or a frame) or looks at
    // the signals, the checkpoint clock and the progress line (every 64th), in one call:
    // with threads > 1 they run in one parallel region between list builds.
    std::int64_t next = step + 1;
    while (next < total && (next & 63) != 0 && next % pr.trace_every() != 0 && !pr.writes_frame(next)) ++next;
    boxes.clear();
    for (std::int64_t j = step + 1; j <= next; ++j) {
      const double jd = static_cast<double>(j);
      boxes.push_back({pr.scale(jd), pr.scale(jd - 0.5), pr.rate(jd)});
    }
    StepReport rep;
    const std::int64_t k =
        step + static_cast<std::int64_t>(dyn->advance(boxes.data(), boxes.size(), next % pr.trace_every() == 0, s.skin, rep));
    if (std::isnan(rep.max_step_displacement))
      throw unstable(k, "a position or velocity is not finite", fmt::format("increase --dt-factor (now {})", o.dt_factor));
    if (rep.max_step_displacement > s.skin)
      throw unstable(k,
                     fmt::format("a particle moved {:.3g} in one step, more than the skin {:.3g}",
                                 rep.max_step_displacement, s.skin),
                     fmt::format("increase --dt-factor (now {}) or --skin (now {})", o.dt_factor, o.skin));
    step = k;  // = next: the steps before it neither record nor look at the clock
    const double kd = static_cast<double>(k);
    record(k, true);
    if (k < total && k == pr.end(pr.phase_of(k))) {  // a phase end: a checkpoint to resume from
      write_checkpoint(k);
      t_ckpt = clock::now();
    }

    if ((k & 63) == 0 || SignalGuard::caught() != 0 || k == total) {
      const auto now = clock::now();
      if (SignalGuard::caught() != 0) {
        write_checkpoint(k);
        end_progress_line();
        throw Interrupted(fmt::format("interrupted by signal {} at step {}: checkpoint written to {}; continue with --resume",
                                      SignalGuard::caught(), k, ckpt));
      }
      if (std::chrono::duration<double>(now - t_ckpt).count() >= o.checkpoint_interval) {
        write_checkpoint(k);
        t_ckpt = now;
      }
      const double since = std::chrono::duration<double>(now - t_prog).count();
      if (!o.quiet && (since >= (tty ? o.progress_interval : 30.0 * o.progress_interval) || k == total)) {
        const double rate = static_cast<double>(k - prog_step) * n_particles / std::max(since, 1e-9);
        const double eta = static_cast<double>(total - k) * n_particles / rate;
        const std::string line =
            fmt::format("{:<11} phi {:.4f}  step {}/{} ({:.1f}%)  {:.3g} particle-steps/s  ETA {}",
                        to_string(pr.phase_of(k)), pr.phi_at(kd), k, total, 100.0 * kd / static_cast<double>(total),
                        rate, duration(eta));
        if (tty) {
          std::fprintf(stderr, "\r%-100s", line.c_str());
          progress_open = true;
        } else {
          std::fprintf(stderr, "%s\n", line.c_str());
        }
        std::fflush(stderr);
        t_prog = now;
        prog_step = k;
      }
    }
  }
  writer->flush();
  end_progress_line();
  const double wall = wall_before + std::chrono::duration<double>(clock::now() - t_start).count();
  if (!o.quiet)
    std::fprintf(stderr, "done: %lld steps, %zu frames, %lld neighbour-list builds, %s, %.3g particle-steps/s%s\n",
                 static_cast<long long>(total), writer->frames_written(),
                 static_cast<long long>(builds_before + dyn->list().builds()), duration(wall).c_str(),
                 static_cast<double>(total) * n_particles / std::max(wall, 1e-9), domain_note(*dyn).c_str());
  writer.reset();
  std::error_code ec;
  std::filesystem::remove(ckpt, ec);  // the run is complete
}

}  // namespace jamlines::producer
