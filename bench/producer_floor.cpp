// producer_floor: the cost floor of a producer step (issue 3): the producer's own contact
// force loop over a FIXED contact list plus the velocity-Verlet integration, without
// neighbour search, rebuild test, protocol or output; next to it the library's full
// Dynamics::step over the same states. Prints particle-steps per second of each.
//
// The states are those of the benchmark's timed segment, made with the producer library
// itself: place_randomly() at phi_ini, then the producer's Protocol (initial, compression,
// relaxation; the same --time-scale as jamlines-produce gives the same schedule), then the
// loading/unloading cycle phi0 -> phimax -> phi0 stepped with Dynamics::step (timed:
// "dynamics"). At --samples evenly spaced steps of the cycle a copy of the state is taken and
//   floor        contact_forces() over the list of touching pairs (list skin 1e-9), as
//                a near list holding all of them (the production pair loop's kernel)
//                + the integrator's kick-drift-kick loops, for --sample-steps steps;
//   floor_skin   the same over the list built with the production skin (every pair the
//                Verlet list holds, not only the near list's);
// are timed on it (the copies never feed back into the loading run).
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>


#include "producer/contact_model.hpp"
#include "producer/integrator.hpp"
#include "producer/near_list.hpp"
#include "producer/neighbor_list.hpp"
#include "producer/pair_forces.hpp"
#include "producer/particles.hpp"
#include "producer/periodic.hpp"
#include "producer/placement.hpp"
#include "producer/protocol.hpp"
#include "producer/run.hpp"
#include "producer/scene.hpp"

namespace {

using namespace jamlines;
using namespace jamlines::producer;
using Clock = std::chrono::steady_clock;

struct FloorOptions {
  std::int64_t n = 6000;
  double delta = 0.73;
  double x_s = 0.3;
  std::uint64_t seed = 1;
  ProtocolParams protocol;  ///< phi_ini, phi0/phimax (NaN = paper default), time_scale
  double v_ini = PlacementParams{}.v_ini;  ///< units of 2 r_L / t_u
  int samples = 5;          ///< floor measurements along the loading/unloading cycle
  int sample_steps = 1000;  ///< steps of each floor measurement
  double gamma_n = ContactMaterial{}.gamma_n;  ///< units of m_u / t_u
  double gamma_b = DynamicsParams{}.gamma_b;   ///< units of m_u / t_u
  double dt_factor = 50.0;
  double skin = RunOptions{}.skin;  ///< units of the smallest diameter present (as jamlines-produce --skin)
  double near_shell = RunOptions{}.near_shell;  ///< the same unit (as jamlines-produce --near-shell)
};

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// The integrator's step (integrator.cpp) at a fixed box and without the rebuild test:
/// v' = v + dt/2 a; x += dt v' (and its packed copy); v~ = v' + dt/2 a; contact_forces at
/// (x, v~) over the fixed list with the integrator's touch margin; a = (F - gamma_b v~)/m;
/// v = v' + dt/2 a. Returns the wall time of `steps` steps. Kept in step with
/// producer/integrator.cpp by hand: the library has no step without the rebuild test.
double time_floor(Particles p, const Box& box, const NeighborList& list, const DynamicsParams& prm, int steps) {
  const std::size_t n = p.size();
  const double dt = prm.contact.dt, hdt = 0.5 * dt, gb = prm.gamma_b;
  const double lx = box.edge(0), ly = box.edge(1), lz = box.edge(2);
  Packed4Array pos4(n), vel4(n), force(n);
  double r_max = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    pos4[i] = Packed4{{p.x[i], p.y[i], p.z[i], p.radius[i]}};
    vel4[i] = Packed4{{p.vx[i], p.vy[i], p.vz[i], 0.0}};
    r_max = std::max(r_max, p.radius[i]);
  }
  PairForceInput in;
  in.position = pos4.data();
  in.velocity = vel4.data();
  in.n = n;
  in.r_max = r_max;
  in.box = box;
  in.strain_rate = 0.0;
  double* __restrict x = p.x.data();
  double* __restrict y = p.y.data();
  double* __restrict z = p.z.data();
  double* __restrict vx = p.vx.data();
  double* __restrict vy = p.vy.data();
  double* __restrict vz = p.vz.data();
  double* __restrict fx = p.fx.data();
  double* __restrict fy = p.fy.data();
  double* __restrict fz = p.fz.data();
  const double* __restrict im = p.inv_mass.data();
  const double* __restrict rad = p.radius.data();
  Packed4* __restrict P = pos4.data();
  Packed4* __restrict W = vel4.data();
  // The production pair loop runs over a near list (near_list.hpp): here one that holds
  // every pair of the fixed list (a shell just below its skin), built once.
  NearList near(0.999 * list.skin());
  near.prepare(n);
  near.build(in, list);

  const auto t0 = Clock::now();
  for (int s = 0; s < steps; ++s) {
    double max_p2 = 0.0;
#pragma omp simd reduction(max : max_p2)
    for (std::size_t i = 0; i < n; ++i) {
      const double h = hdt * im[i];
      const double ax = h * fx[i], ay = h * fy[i], az = h * fz[i];
      const double wx = vx[i] + ax, wy = vy[i] + ay, wz = vz[i] + az;
      vx[i] = wx, vy[i] = wy, vz[i] = wz;
      const double qx = wx + ax, qy = wy + ay, qz = wz + az;
      W[i] = Packed4{{qx, qy, qz, 0.0}};
      const double nx = wrap_once(x[i] + dt * wx, lx);
      const double ny = wrap_once(y[i] + dt * wy, ly);
      const double nz = wrap_once(z[i] + dt * wz, lz);
      x[i] = nx, y[i] = ny, z[i] = nz;
      P[i] = Packed4{{nx, ny, nz, rad[i]}};
      max_p2 = std::max(max_p2, qx * qx + qy * qy + qz * qz);
    }
    // The integrator's touch margin (integrator.cpp): |alpha_dot| dt / 2 at a fixed box.
    in.touch_margin = 1.01 * std::sqrt(max_p2) * dt;
    contact_forces_rows(in, list, prm.contact, force.data(), nullptr, &near, false);
    const Packed4* F = force.data();
#pragma omp simd
    for (std::size_t i = 0; i < n; ++i) {
      const double tx = F[i].v[0] - gb * W[i].v[0], ty = F[i].v[1] - gb * W[i].v[1];
      const double tz = F[i].v[2] - gb * W[i].v[2];
      fx[i] = tx, fy[i] = ty, fz[i] = tz;
      const double h = hdt * im[i];
      vx[i] += h * tx, vy[i] += h * ty, vz[i] += h * tz;
    }
  }
  const double sec = seconds_since(t0);
  // Use the result so that the loop cannot be dropped, and catch a blow-up.
  double check = 0.0;
  for (std::size_t i = 0; i < n; ++i) check += vx[i] + x[i];
  if (!std::isfinite(check)) throw std::runtime_error("floor: the state went non-finite (NaN)");
  return sec;
}

/// Steps first .. last of the schedule in one Dynamics::advance call (as the producer's run
/// loop makes them, in calls of up to 64 steps).
void checked_steps(Dynamics& dyn, const Protocol& pr, std::int64_t first, std::int64_t last) {
  std::vector<Dynamics::StepBox> boxes;
  for (std::int64_t k = first; k <= last; ++k) {
    const double kk = static_cast<double>(k);
    boxes.push_back({pr.scale(kk), pr.scale(kk - 0.5), pr.rate(kk)});
  }
  StepReport rep;
  const std::size_t made = dyn.advance(boxes.data(), boxes.size(), false, std::numeric_limits<double>::infinity(), rep);
  if (made != boxes.size() || !std::isfinite(rep.max_step_displacement)) {
    const std::int64_t k = first + static_cast<std::int64_t>(made) - 1;
    throw std::runtime_error(fmt::format("non-finite state at step {} (phase {})", k, to_string(pr.phase_of(k))));
  }
}

int run(const FloorOptions& o) {
  const SceneParams sp{o.n, o.delta, o.x_s};
  sp.validate();
  o.protocol.validate(make_scene(sp));
  const Scene scene = make_scene(sp);
  DynamicsParams prm;
  prm.contact = make_contact_params(scene, ContactMaterial{1.0, o.gamma_n, false}, o.dt_factor);
  prm.gamma_b = o.gamma_b;
  // The producer's rule (run.cpp): the skin in units of the smallest diameter present.
  prm.skin = o.skin * 2.0 * (scene.n_small > 0 ? scene.r_small : scene.r_large);
  prm.near_shell = o.near_shell * 2.0 * (scene.n_small > 0 ? scene.r_small : scene.r_large);
  const Protocol pr(o.protocol, scene, prm.contact.dt);

  // Preparation (untimed): the producer's start and schedule up to the end of relaxation.
  const auto tp = Clock::now();
  Particles start = Particles::of_scene(scene);
  Random rng(o.seed);
  PlacementParams place;
  place.phi_ini = pr.params().phi_ini;
  place.v_ini = o.v_ini;
  const Box box_ini = place_randomly(start, place, rng);
  Dynamics dyn(std::move(start), box_ini, prm);
  const std::int64_t k_load = pr.begin(Phase::Loading), k_end = pr.end(Phase::Unloading);
  for (std::int64_t k = 1; k <= k_load; k += 64) checked_steps(dyn, pr, k, std::min(k + 63, k_load));
  const double prep_seconds = seconds_since(tp);

  // The loading and unloading cycle, timed in calls of up to 64 steps; floor samples on
  // copies in between.
  const std::int64_t n_load = k_end - k_load;
  std::vector<std::int64_t> sample_at;
  for (int m = 0; m < o.samples; ++m) sample_at.push_back(k_load + (n_load * (2 * m + 1)) / (2 * o.samples));
  double t_dyn = 0.0, t_floor = 0.0, t_floor_skin = 0.0, contacts = 0.0, padded_pairs = 0.0, phi_sum = 0.0;
  std::int64_t rebuilds = 0;
  std::size_t next = 0;
  const double n_part = static_cast<double>(scene.n());
  for (std::int64_t k0 = k_load + 1; k0 <= k_end;) {
    // Up to 64 steps, the last of them a sample step if one comes sooner.
    std::int64_t k = std::min(k0 + 63, k_end);
    if (next < sample_at.size() && sample_at[next] >= k0) k = std::min(k, sample_at[next]);
    const std::int64_t builds = dyn.list().builds();
    const auto t0 = Clock::now();
    checked_steps(dyn, pr, k0, k);
    t_dyn += seconds_since(t0);
    rebuilds += dyn.list().builds() - builds;
    k0 = k + 1;
    if (next < sample_at.size() && k == sample_at[next]) {
      ++next;
      const Particles& state = dyn.particles();
      NeighborList touching(1e-9);  // the list needs skin > 0: 1e-9 keeps the touching pairs
      touching.build(state, dyn.box());
      NeighborList padded(prm.skin);
      padded.build(state, dyn.box());
      contacts += 2.0 * static_cast<double>(touching.pairs()) / n_part;
      padded_pairs += 2.0 * static_cast<double>(padded.pairs()) / n_part;
      phi_sum += pr.phi_at(static_cast<double>(k));
      t_floor += time_floor(state, dyn.box(), touching, prm, o.sample_steps);
      t_floor_skin += time_floor(state, dyn.box(), padded, prm, o.sample_steps);
    }
  }
  const double ns = static_cast<double>(o.samples);
  const double floor_ps = n_part * ns * o.sample_steps;
  fmt::print(
      "n={}\tn_large={}\tn_small={}\tdelta={}\tx_s={:.6f}\tphi0={}\tphimax={}\tdt={:.9g}\tskin={}\t"
      "cycle_steps={}\tsamples={}\tsample_steps={}\tmean_sample_phi={:.4f}\tcontacts_per_particle={:.4f}\t"
      "list_pairs_per_particle={:.4f}\tfloor_psps={:.6e}\tfloor_skin_psps={:.6e}\tdynamics_psps={:.6e}\t"
      "dynamics_rebuilds={}\tprep_seconds={:.3f}\n",
      scene.n(), scene.n_large, scene.n_small, o.delta, scene.x_s, pr.params().phi0, pr.params().phimax,
      prm.contact.dt, prm.skin, n_load, o.samples, o.sample_steps, phi_sum / ns, contacts / ns,
      padded_pairs / ns, floor_ps / t_floor, floor_ps / t_floor_skin, n_part * static_cast<double>(n_load) / t_dyn,
      rebuilds, prep_seconds);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  FloorOptions o;
  ProtocolParams& pp = o.protocol;
  CLI::App app{"producer_floor: particle-steps/s of the producer's force loop over a fixed contact list plus "
               "integration (the floor), and of the library's Dynamics::step, over the loading/unloading cycle"};
  app.add_option("--n", o.n, "number of particles N")->capture_default_str();
  app.add_option("--delta", o.delta, "size ratio r_S / r_L, in (0, 1]")->capture_default_str();
  app.add_option("--xs", o.x_s, "volume concentration of small particles X_S, in [0, 1]")->capture_default_str();
  app.add_option("--seed", o.seed, "random seed of the placement")->capture_default_str();
  app.add_option("--phi-ini", pp.phi_ini, "volume fraction of the random placement")->capture_default_str();
  app.add_option("--phi0", pp.phi0, "start of loading (default: the paper's for delta)");
  app.add_option("--phimax", pp.phimax, "end of loading (default: the paper's for delta)");
  app.add_option("--period", pp.period, "period T of the loading/unloading cycle, units of t_u")
      ->capture_default_str();
  app.add_option("--time-scale", pp.time_scale, "multiplies every protocol duration")->capture_default_str();
  app.add_option("--v-ini", o.v_ini, "initial velocity components uniform in [-v, v], units of 2 r_L / t_u")
      ->capture_default_str();
  app.add_option("--samples", o.samples, "floor measurements along the cycle")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--sample-steps", o.sample_steps, "steps of each floor measurement")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000000));
  app.add_option("--gamma-n", o.gamma_n, "normal dashpot gamma_n, units of m_u / t_u")->capture_default_str();
  app.add_option("--gamma-b", o.gamma_b, "background damping gamma_b, units of m_u / t_u")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--dt-factor", o.dt_factor, "dt = t_c / dt-factor")->capture_default_str();
  app.add_option("--near-shell", o.near_shell, "near-list shell of the dynamics, same unit (0: none)")
      ->capture_default_str();
  app.add_option("--skin", o.skin, "Verlet skin, units of the smallest diameter present")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 2.0));
  CLI11_PARSE(app, argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    fmt::print(stderr, "producer_floor: {}\n", e.what());
    return 1;
  }
}
