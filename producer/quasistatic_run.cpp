// quasistatic_run: the driver of the quasi-static protocol: start or resume, one affine
// step and minimisation per state, the unloading branch's bisection to phi_J, frames and
// trace, checkpoints, progress and signals.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fmt/core.h>
#include <memory>
#include <optional>

#include "formats/h5md_writer.hpp"
#include "producer/checkpoint.hpp"
#include "producer/checkpoint_timer.hpp"
#include "producer/elastic_forces.hpp"
#include "producer/fire.hpp"
#include "producer/observables.hpp"
#include "producer/placement.hpp"
#include "producer/progress.hpp"
#include "producer/quasistatic.hpp"
#include "producer/recorder.hpp"
#include "producer/run.hpp"
#include "producer/run_setup.hpp"
#include "producer/signal_guard.hpp"

namespace jamlines::producer {

namespace {

/// A minimised state is jammed when overlaps remain in force balance; an unjammed one has
/// none left, or only residual ones below the energy floor (fire.hpp).
bool is_jammed(const FireResult& r) { return r.converged && !r.unjammed; }

class QuasistaticRun {
 public:
  QuasistaticRun(const RunOptions& o, Setup s);
  void run();

 private:
  Box box_at(double phi) const {
    const double sc = s_.protocol.scale_of_phi(phi);
    const Vec3& e = box0_.edges();
    return Box({e[0] * sc, e[1] * sc, e[2] * sc});
  }
  void start();
  void resume();
  /// Box to `phi`, positions affinely with it, then FIRE (stopped by a signal when
  /// interruptible); the result of the state.
  FireResult relax_at(double phi, bool minimise, bool interruptible = true);
  void report(const QuasistaticState& st, std::size_t index, const FireResult& r);
  void record(const QuasistaticState& st, const FireResult& r, bool frame);
  /// Bisection between the last jammed state (saved in jammed_) and the unjammed phi_lo.
  void refine_phi_j(double phi_lo);
  void write_checkpoint(std::size_t next_state);
  /// Room for every state's trace sample and frame, plus the bisection's (bounded).
  H5mdWriterOptions output_room() const;
  void progress(std::size_t index, bool last);
  [[noreturn]] void interrupted(std::size_t next_state);

  const RunOptions& o_;
  Setup s_;
  RunInfo info_;
  std::string fp_, ckpt_;
  std::vector<QuasistaticState> states_;
  Random rng_;
  Particles p_;
  Particles jammed_;  // the last jammed state of the unloading branch (bisection start)
  double jammed_phi_ = 0.0;
  bool refined_ = false;
  Box box0_;          // the placement's box: every box is box0_ scaled
  double phi_ = 0.0;  // of the current positions
  ElasticForces forces_;
  std::optional<Recorder> out_;
  std::size_t next_ = 0;          // the first state not done yet
  std::int64_t iterations_ = 0;   // minimiser iterations of the whole run: a frame's "step"
  std::int64_t unconverged_ = 0;  // states of this session that stopped at the iteration cap
  std::int64_t builds_before_ = 0;  // list builds before a resume
  bool was_jammed_ = false;         // the last unloading state done was jammed
  CheckpointTimer timer_;
  ProgressLine line_;
  std::chrono::steady_clock::time_point t_start_ = std::chrono::steady_clock::now();  // of the session, for the ETA
};

QuasistaticRun::QuasistaticRun(const RunOptions& o, Setup s)
    : o_(o),
      s_(std::move(s)),
      info_(make_info(o, s_)),
      fp_(fingerprint(info_.parameters)),
      ckpt_(checkpoint_path(o.output)),
      states_(quasistatic_states(s_.protocol)),
      rng_(o.seed),
      p_(Particles::of_scene(s_.scene)),
      forces_(s_.contact, s_.skin),
      timer_(o.checkpoint_interval),
      line_(o.quiet, o.progress_interval) {}

void QuasistaticRun::start() {
  std::error_code ec;
  std::filesystem::remove(ckpt_, ec);  // a stale checkpoint of an overwritten run
  PlacementParams pl;
  pl.phi_ini = s_.protocol.params().phi_ini;
  pl.v_ini = 0.0;  // no dynamics: the start is the positions alone
  box0_ = place_randomly(p_, pl, rng_);
  phi_ = pl.phi_ini;
  out_ = Recorder::create(o_.output, info_, output_room(), o_.force);
}

void QuasistaticRun::resume() {
  Checkpoint c = load_checkpoint(ckpt_);
  require_same_parameters(c, fp_);
  rng_.set_state(c.rng_state);
  load_particles(c, p_);
  box0_ = Box(c.ref_edges);
  // The state saved is the last one done: its phi exactly as the schedule gives it.
  next_ = static_cast<std::size_t>(c.step);
  if (next_ == 0 || next_ > states_.size())
    throw std::runtime_error(fmt::format("{}: state {} is not a state of this protocol", ckpt_, next_));
  phi_ = states_[next_ - 1].phi;
  out_ = Recorder::reopen(o_.output, c, output_room());
  iterations_ = c.dynamics_steps;
  timer_ = CheckpointTimer(o_.checkpoint_interval, c.wall_seconds);
  builds_before_ = c.list_builds;
  if (next_ > 0 && states_[next_ - 1].phase == Phase::Unloading) {
    // The bisection's start if that state was jammed, and the sign that the bisection is
    // behind if it was not (unjammed states stay so).
    Particles probe = p_;  // evaluate() may wrap positions: keep the saved bits for the next step
    const ElasticSums e = forces_.evaluate(probe, box_at(phi_));
    const bool jammed = e.energy >= o_.quasistatic.fire.energy_floor * static_cast<double>(p_.size());
    if (jammed) jammed_ = p_, jammed_phi_ = phi_;
    was_jammed_ = jammed;
    refined_ = !jammed;
  }
}

FireResult QuasistaticRun::relax_at(double phi, bool minimise, bool interruptible) {
  const double s = std::cbrt(phi_ / phi);  // L_new / L_old
  for (std::size_t i = 0; i < p_.size(); ++i) p_.x[i] *= s, p_.y[i] *= s, p_.z[i] *= s;
  phi_ = phi;
  const Box box = box_at(phi);
  forces_.invalidate();
  if (!minimise) {
    FireResult r;
    r.sums = forces_.evaluate(p_, box);
    r.converged = true;
    return r;
  }
  const auto stop = [] { return SignalGuard::caught() != 0; };
  FireResult r = interruptible ? minimise_fire(p_, box, forces_, o_.quasistatic.fire, stop)
                               : minimise_fire(p_, box, forces_, o_.quasistatic.fire);
  iterations_ += r.iterations;
  return r;
}

void QuasistaticRun::report(const QuasistaticState& st, std::size_t index, const FireResult& r) {
  if (r.converged || r.interrupted) return;
  ++unconverged_;
  line_.end();
  std::fprintf(stderr,
               "jamlines-produce: warning: state %zu (%s, phi = %.6f) stopped at --max-iterations %lld with max|F| = "
               "%.3g of the RMS contact force (tolerance %.3g); its frame is flagged minimiser_converged = 0\n",
               index, to_string(st.phase), st.phi, static_cast<long long>(o_.quasistatic.fire.max_iterations),
               r.force_ratio(), o_.quasistatic.fire.force_tolerance);
}

void QuasistaticRun::record(const QuasistaticState& st, const FireResult& r, bool frame) {
  const Box box = box_at(phi_);
  std::vector<Vec3> pos(p_.size()), vel(p_.size(), Vec3{0.0, 0.0, 0.0});
  for (std::size_t i = 0; i < p_.size(); ++i) pos[i] = box.wrap(p_.position(i));
  const Observables ob =
      compute_observables(box, pos, vel, p_.radius, p_.mass, forces_.list(), s_.contact, 0.0);
  std::map<std::string, double> values = {{"volume_fraction", ob.volume_fraction},
                                          {"kinetic_energy", 0.0},
                                          {"potential_energy", ob.potential_energy},
                                          {"pressure", ob.pressure},
                                          {"pressure_damping", 0.0}};
  // "time" of a quasi-static state: the minimiser's iterations so far (there is no physical time).
  const auto t = static_cast<double>(iterations_);
  std::map<std::string, double> tv = values;
  tv["phase"] = static_cast<double>(static_cast<int>(st.phase));
  tv["contacts"] = static_cast<double>(ob.contacts);
  out_->trace(iterations_, t, tv);
  if (!frame) return;
  Frame f;
  f.step = iterations_;
  f.time = t;
  f.phase = st.phase;
  f.box = box;
  f.position = std::move(pos);
  f.velocity = std::move(vel);
  f.observables = std::move(values);
  f.observables["strain_rate"] = 0.0;
  f.observables["minimiser_iterations"] = static_cast<double>(r.iterations);
  f.observables["minimiser_force_ratio"] = r.force_ratio();
  f.observables["minimiser_converged"] = r.converged ? 1.0 : 0.0;
  out_->frame(f);
}

void QuasistaticRun::refine_phi_j(double phi_lo) {
  const double tol = o_.quasistatic.refine_phi_j;
  const Particles unjammed = p_;  // the grid state, where the branch goes on
  const double phi_unjammed = phi_;
  double hi = jammed_phi_, lo = phi_lo;
  const QuasistaticState st{Phase::Unloading, 0.0, true, true};
  while (hi - lo > tol) {
    const double mid = 0.5 * (hi + lo);
    p_ = jammed_;
    phi_ = hi;
    const FireResult r = relax_at(mid, true, false);  // a few states: a signal waits for their end
    report(st, 0, r);
    if (is_jammed(r)) {
      record(st, r, true);  // phi decreases from frame to frame, as on the grid
      jammed_ = p_, hi = mid;
    } else {
      lo = mid;
    }
  }
  if (!o_.quiet) {
    line_.end();
    std::fprintf(stderr, "phi_J refined to [%.7f, %.7f] (last jammed state written as a frame)\n", lo, hi);
  }
  p_ = unjammed;
  phi_ = phi_unjammed;
}

H5mdWriterOptions QuasistaticRun::output_room() const {
  H5mdWriterOptions o = output_columns();
  o.observables.insert(o.observables.end(), {"minimiser_iterations", "minimiser_force_ratio", "minimiser_converged"});
  std::size_t frames = 0;
  double gap = 0.0;  // the widest step between unloading states: where the bisection starts
  for (std::size_t k = 0; k < states_.size(); ++k) {
    frames += states_[k].frame ? 1 : 0;
    if (k > 0 && states_[k].phase == Phase::Unloading) gap = std::max(gap, std::abs(states_[k - 1].phi - states_[k].phi));
  }
  // The bisection halves that gap until it is below --refine-phi-j: one frame per halving at most.
  const double tol = o_.quasistatic.refine_phi_j;
  const std::size_t bisection = tol > 0.0 && gap > tol ? static_cast<std::size_t>(std::ceil(std::log2(gap / tol))) + 1 : 0;
  o.frame_capacity = frames + bisection;
  o.trace_capacity = states_.size() + bisection;
  return o;
}

void QuasistaticRun::write_checkpoint(std::size_t next_state) {
  Checkpoint c;
  out_->store(c);
  c.fingerprint = fp_;
  c.step = static_cast<std::int64_t>(next_state);
  c.scale = std::cbrt(s_.protocol.params().phi_ini / phi_);
  c.ref_edges = box0_.edges();
  c.rng_state = rng_.state();
  c.wall_seconds = timer_.run_seconds();
  c.list_builds = builds_before_ + forces_.builds();
  store_particles(p_, c);
  c.dynamics_steps = iterations_;
  save_checkpoint(ckpt_, c);
}

void QuasistaticRun::progress(std::size_t index, bool last) {
  if (line_.due(last) < 0.0) return;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start_).count();
  const double done = static_cast<double>(index + 1 - next_);
  const double eta = elapsed / std::max(done, 1.0) * static_cast<double>(states_.size() - index - 1);
  line_.show(fmt::format("{:<11} phi {:.4f}  state {}/{}  {} minimiser iterations  ETA {}",
                         to_string(states_[index].phase), phi_, index + 1, states_.size(), iterations_, duration(eta)));
}

void QuasistaticRun::interrupted(std::size_t next_state) {
  write_checkpoint(next_state);
  line_.end();
  throw Interrupted(fmt::format("interrupted by signal {} at state {}: checkpoint written to {}; continue with --resume",
                                SignalGuard::caught(), next_state, ckpt_));
}

void QuasistaticRun::run() {
  if (o_.resume)
    resume();
  else
    start();
  SignalGuard signals;
  for (std::size_t k = next_; k < states_.size(); ++k) {
    const QuasistaticState& st = states_[k];
    const Particles before = p_;  // a signal during the state: saved as it was before it
    const double phi_before = phi_;
    const std::int64_t iterations_before = iterations_;
    const FireResult r = relax_at(st.phi, st.minimise);
    if (r.interrupted || SignalGuard::caught() != 0) {
      p_ = before, phi_ = phi_before, iterations_ = iterations_before;
      interrupted(k);
    }
    report(st, k, r);
    if (st.phase == Phase::Unloading && o_.quasistatic.refine_phi_j > 0.0 && !refined_ && was_jammed_ && !is_jammed(r)) {
      refined_ = true;
      refine_phi_j(st.phi);
    }
    if (st.phase == Phase::Unloading && is_jammed(r)) jammed_ = p_, jammed_phi_ = phi_;
    was_jammed_ = st.phase == Phase::Unloading && is_jammed(r);
    record(st, r, st.frame);
    const bool phase_end = k + 1 == states_.size() || states_[k + 1].phase != st.phase;
    if (phase_end || timer_.due()) {
      write_checkpoint(k + 1);
      timer_.written();
    }
    progress(k, k + 1 == states_.size());
  }
  out_->flush();
  line_.end();
  const double wall = timer_.run_seconds();
  if (!o_.quiet)
    std::fprintf(stderr,
                 "done: %zu states, %zu frames, %lld minimiser iterations, %lld neighbour-list builds, %lld states "
                 "not converged in this session, %s\n",
                 states_.size(), out_->frames_written(), static_cast<long long>(iterations_),
                 static_cast<long long>(builds_before_ + forces_.builds()), static_cast<long long>(unconverged_),
                 duration(wall).c_str());
  out_->close();
  std::error_code ec;
  std::filesystem::remove(ckpt_, ec);  // the run is complete
}

}  // namespace

void run_quasistatic(const RunOptions& options, Setup setup) { QuasistaticRun(options, std::move(setup)).run(); }

}  // namespace jamlines::producer
