// run: the driver of the dynamic protocol: start or resume, the steps between two that
// record, frames and trace samples, checkpoints, progress and signals.
#include "producer/run.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/core.h>
#include <memory>
#include <numbers>
#include <optional>

#include "formats/h5md_writer.hpp"
#include "formats/snapshot.hpp"
#include "producer/checkpoint.hpp"
#include "producer/checkpoint_timer.hpp"
#include "producer/integrator.hpp"
#include "producer/lammps_deck.hpp"
#include "producer/observables.hpp"
#include "producer/particles.hpp"
#include "producer/progress.hpp"
#include "producer/recorder.hpp"
#include "producer/run_setup.hpp"
#include "producer/signal_guard.hpp"

namespace jamlines::producer {

namespace {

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
};

}  // namespace

std::string checkpoint_path(const std::string& output) { return output + ".ckpt"; }

namespace {

/// validate(), giving the Setup it derives, so that a run derives it once.
Setup validated_setup(const RunOptions& o) {
  if (o.output.empty()) throw std::invalid_argument("-o/--output is required");
  Setup s = make_setup(o);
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
  return s;
}

}  // namespace

void validate(const RunOptions& o) { (void)validated_setup(o); }

namespace {

/// One run of the dynamic protocol; run() reads as its phases.
class DemRun {
 public:
  DemRun(const RunOptions& o, Setup s);
  void run();

 private:
  void start();
  void resume();
  void warn() const;
  /// The steps up to the next one that records or looks around (a trace sample, a frame,
  /// or every 64th step), in one call of the integrator; that step.
  std::int64_t advance();
  void record(std::int64_t k, bool from_step);
  Observables observe(bool frame, bool from_step);
  /// A checkpoint at a phase end, on the timer, or before stopping for a signal.
  void checkpoints(std::int64_t k);
  void write_checkpoint(std::int64_t k);
  void progress(std::int64_t k);
  void finish();
  InstabilityError unstable(std::int64_t k, const std::string& what, const std::string& remedy);
  DynamicsParams dynamics_params() const;
  bool looks_around(std::int64_t k) const { return (k & 63) == 0 || k == total_; }

  const RunOptions& o_;
  const Setup s_;
  const Protocol& pr_;
  const RunInfo info_;
  const std::string fp_, ckpt_;
  const std::int64_t total_;
  const double n_particles_;
  Random rng_;
  std::unique_ptr<Dynamics> dyn_;
  std::optional<Recorder> out_;
  std::int64_t step_ = 0;
  double energy_max_ = 0.0;        // the largest E_kin + E_pot so far (blow-up test)
  double wall_before_ = 0.0;       // run time of the sessions before a resume
  std::int64_t builds_before_ = 0;  // list builds of the sessions before a resume
  std::int64_t prog_step_ = 0;      // the step of the last progress line
  CheckpointTimer timer_{0.0};
  ProgressLine line_{true, 0.0};
  Snapshot snap_;
  std::vector<Dynamics::StepBox> boxes_;
};

DemRun::DemRun(const RunOptions& o, Setup s)
    : o_(o),
      s_(std::move(s)),
      pr_(s_.protocol),
      info_(make_info(o, s_)),
      fp_(fingerprint(info_.parameters)),
      ckpt_(checkpoint_path(o.output)),
      total_(pr_.total_steps()),
      n_particles_(static_cast<double>(s_.scene.n())),
      rng_(o.seed) {}

DynamicsParams DemRun::dynamics_params() const {
  DynamicsParams dp;
  dp.contact = s_.contact;
  dp.gamma_b = s_.gamma_b;
  dp.skin = s_.skin;
  dp.near_shell = s_.near_shell;
  return dp;
}

void DemRun::start() {
  std::error_code ec;
  std::filesystem::remove(ckpt_, ec);  // a stale checkpoint of an overwritten run
  Particles particles = Particles::of_scene(s_.scene);
  PlacementParams pl;
  pl.phi_ini = pr_.params().phi_ini;
  pl.v_ini = o_.v_ini;
  const Box box = place_randomly(particles, pl, rng_);
  dyn_ = std::make_unique<Dynamics>(std::move(particles), box, dynamics_params());
  out_ = Recorder::create(o_.output, info_, output_options(pr_), o_.force);
}

void DemRun::resume() {
  Checkpoint c = load_checkpoint(ckpt_);
  require_same_parameters(c, fp_);
  rng_.set_state(c.rng_state);
  Particles particles = Particles::of_scene(s_.scene);
  load_particles(c, particles);
  Particles state = particles;
  dyn_ = std::make_unique<Dynamics>(std::move(particles), Box(c.ref_edges), dynamics_params());
  dyn_->restore(state, c.scale, c.rate, c.dynamics_steps);
  out_ = Recorder::reopen(o_.output, c, output_options(pr_));
  step_ = c.step;
  wall_before_ = c.wall_seconds;
  energy_max_ = c.energy_max;
  builds_before_ = c.list_builds;
}

void DemRun::warn() const {
  if (!o_.quiet && info_.parameters.has("warnings"))
    std::fprintf(stderr, "jamlines-produce: warning: %s\n", info_.parameters.get_string("warnings")->c_str());
}

std::int64_t DemRun::advance() {
  std::int64_t next = step_ + 1;
  while (next < total_ && (next & 63) != 0 && next % pr_.trace_every() != 0 && !pr_.writes_frame(next)) ++next;
  boxes_.clear();
  for (std::int64_t j = step_ + 1; j <= next; ++j) {
    const double jd = static_cast<double>(j);
    boxes_.push_back({pr_.scale(jd), pr_.scale(jd - 0.5), pr_.rate(jd)});
  }
  StepReport rep;
  const std::int64_t k = step_ + static_cast<std::int64_t>(
                                     dyn_->advance(boxes_.data(), boxes_.size(), next % pr_.trace_every() == 0, s_.skin, rep));
  if (std::isnan(rep.max_step_displacement))
    throw unstable(k, "a position or velocity is not finite", fmt::format("increase --dt-factor (now {})", o_.dt_factor));
  if (rep.max_step_displacement > s_.skin)
    throw unstable(k,
                   fmt::format("a particle moved {:.3g} in one step, more than the skin {:.3g}",
                               rep.max_step_displacement, s_.skin),
                   fmt::format("increase --dt-factor (now {}) or --skin (now {})", o_.dt_factor, o_.skin));
  return k;
}

Observables DemRun::observe(bool frame, bool from_step) {
  // A frame's observables come from its positions as written (the analysis recomputes
  // them to round-off); a trace sample alone takes the sums of the step's own force loop.
  if (!frame && from_step) {
    const ContactSums& cs = dyn_->last_sums();
    const double vol = dyn_->box().volume();
    Observables ob;
    ob.volume_fraction = info_.solid_volume() / vol;
    ob.kinetic_energy = dyn_->last_kinetic_energy();
    ob.potential_energy = cs.potential_energy;
    ob.pressure = cs.virial / (3.0 * vol);
    ob.pressure_damping = cs.virial_damping / (3.0 * vol);
    ob.contacts = cs.contacts;
    return ob;
  }
  const Particles& st = dyn_->particles();
  snap_.fill(st, dyn_->box());
  return compute_observables(dyn_->box(), snap_.position, snap_.velocity, st.radius, st.mass, dyn_->list(), s_.contact,
                             dyn_->rate());
}

void DemRun::record(std::int64_t k, bool from_step) {
  const bool trace = k % pr_.trace_every() == 0;
  const bool frame = pr_.writes_frame(k);
  if (!trace && !frame) return;
  const Observables ob = observe(frame, from_step);
  const double etot = ob.kinetic_energy + ob.potential_energy;
  // Energy enters only through the random start and the box's work; a kinetic energy
  // far above anything seen before is a numerical blow-up.
  if (!(ob.kinetic_energy <= 100.0 * energy_max_ + 1e-300) && k > 0)
    throw unstable(k, fmt::format("kinetic energy {:.3g} exceeds 100 x the largest total energy so far ({:.3g})",
                                  ob.kinetic_energy, energy_max_),
                   fmt::format("increase --dt-factor (now {})", o_.dt_factor));
  energy_max_ = std::max(energy_max_, etot);
  const double t = static_cast<double>(k) * pr_.dt();
  const std::map<std::string, double> values = {{"volume_fraction", ob.volume_fraction},
                                                {"kinetic_energy", ob.kinetic_energy},
                                                {"potential_energy", ob.potential_energy},
                                                {"pressure", ob.pressure},
                                                {"pressure_damping", ob.pressure_damping}};
  if (trace) {
    std::map<std::string, double> tv = values;
    tv["phase"] = static_cast<double>(static_cast<int>(pr_.phase_of(k)));
    tv["contacts"] = static_cast<double>(ob.contacts);
    out_->trace(k, t, tv);
  }
  if (frame) {
    Frame f;
    f.step = k;
    f.time = t;
    f.phase = pr_.phase_of(k);
    f.box = dyn_->box();
    f.position = snap_.position;
    f.velocity = snap_.velocity;
    f.observables = values;
    // L'/L at this step: the analysis adds the affine part rate * l to d(alpha)/dt of
    // the dashpot pressure, as the force loop does (velocities are peculiar).
    f.observables["strain_rate"] = dyn_->rate();
    out_->frame(f);
  }
}

void DemRun::checkpoints(std::int64_t k) {
  if (k < total_ && k == pr_.end(pr_.phase_of(k))) {  // a phase end: a checkpoint to resume from
    write_checkpoint(k);
    timer_.written();
  }
  if (SignalGuard::caught() != 0) {
    write_checkpoint(k);
    line_.end();
    throw Interrupted(fmt::format("interrupted by signal {} at step {}: checkpoint written to {}; continue with --resume",
                                  SignalGuard::caught(), k, ckpt_));
  }
  if (looks_around(k) && timer_.due()) {
    write_checkpoint(k);
    timer_.written();
  }
}

void DemRun::write_checkpoint(std::int64_t k) {
  Checkpoint c;
  out_->store(c);
  c.fingerprint = fp_;
  c.step = k;
  c.scale = dyn_->scale();
  c.rate = dyn_->rate();
  c.ref_edges = dyn_->ref_edges();
  c.rng_state = rng_.state();
  c.wall_seconds = timer_.run_seconds();
  c.energy_max = energy_max_;
  c.list_builds = builds_before_ + dyn_->list().builds();
  store_particles(dyn_->particles(), c);
  c.dynamics_steps = dyn_->steps();
  save_checkpoint(ckpt_, c);
}

void DemRun::progress(std::int64_t k) {
  if (!looks_around(k)) return;
  const double since = line_.due(k == total_);
  if (since < 0.0) return;
  const double kd = static_cast<double>(k);
  const double rate = static_cast<double>(k - prog_step_) * n_particles_ / std::max(since, 1e-9);
  const double eta = static_cast<double>(total_ - k) * n_particles_ / rate;
  line_.show(fmt::format("{:<11} phi {:.4f}  step {}/{} ({:.1f}%)  {:.3g} particle-steps/s  ETA {}",
                         to_string(pr_.phase_of(k)), pr_.phi_at(kd), k, total_,
                         100.0 * kd / static_cast<double>(total_), rate, duration(eta)));
  prog_step_ = k;
}

void DemRun::finish() {
  out_->flush();
  line_.end();
  const double wall = timer_.run_seconds();
  if (!o_.quiet)
    std::fprintf(stderr, "done: %lld steps, %zu frames, %lld neighbour-list builds, %s, %.3g particle-steps/s\n",
                 static_cast<long long>(total_), out_->frames_written(),
                 static_cast<long long>(builds_before_ + dyn_->list().builds()), duration(wall).c_str(),
                 static_cast<double>(total_) * n_particles_ / std::max(wall, 1e-9));
  out_->close();
  std::error_code ec;
  std::filesystem::remove(ckpt_, ec);  // the run is complete
}

InstabilityError DemRun::unstable(std::int64_t k, const std::string& what, const std::string& remedy) {
  line_.end();
  out_->flush();
  return InstabilityError(fmt::format("unstable at step {} (t = {:.6g}, phase {}): {}; {}. Frames written so far are kept in {}",
                                      k, static_cast<double>(k) * pr_.dt(), to_string(pr_.phase_of(k)), what, remedy,
                                      o_.output));
}

void DemRun::run() {
  if (o_.resume)
    resume();
  else
    start();
  SignalGuard signals;
  timer_ = CheckpointTimer(o_.checkpoint_interval, wall_before_);
  line_ = ProgressLine(o_.quiet, o_.progress_interval);
  prog_step_ = step_;
  if (!o_.resume) {
    record(0, false);
    write_checkpoint(0);  // from the start on, --resume has something to continue
  }
  warn();
  while (step_ < total_) {
    step_ = advance();  // the steps before it neither record nor look around
    record(step_, true);
    checkpoints(step_);
    progress(step_);
  }
  finish();
}

}  // namespace

void write_deck(const RunOptions& o) {
  if (o.protocol_kind != ProtocolKind::Dem)
    throw std::invalid_argument("--lammps-deck writes the dem protocol only: --protocol quasistatic has no LAMMPS deck");
  if (!o.output.empty()) throw std::invalid_argument("--lammps-deck writes a deck instead of simulating: drop -o/--output");
  if (o.resume) throw std::invalid_argument("--lammps-deck and --resume exclude each other");
  const Setup s = make_setup(o);
  // The start of a run: the same generator, placement and particle order.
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
  Setup s = validated_setup(o);
  if (o.protocol_kind == ProtocolKind::Quasistatic) return run_quasistatic(o, std::move(s));
  DemRun(o, std::move(s)).run();
}

}  // namespace jamlines::producer
