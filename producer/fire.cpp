// fire: the FIRE 2.0 loop over structure-of-arrays positions, velocities and forces.
#include "producer/fire.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <stdexcept>

namespace jamlines::producer {

namespace {

struct Norms {
  double power = 0.0;    // F . v
  double v2 = 0.0, f2 = 0.0;
  double f2_max = 0.0;   // max_i |F_i|^2
};

Norms norms(const Particles& p) {
  Norms s;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double fi2 = p.fx[i] * p.fx[i] + p.fy[i] * p.fy[i] + p.fz[i] * p.fz[i];
    s.power += p.fx[i] * p.vx[i] + p.fy[i] * p.vy[i] + p.fz[i] * p.vz[i];
    s.v2 += p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
    s.f2 += fi2;
    s.f2_max = std::max(s.f2_max, fi2);
  }
  return s;
}

bool is_unjammed(const ElasticSums& sums, std::size_t n, double energy_floor) {
  return sums.contacts == 0 || sums.energy < energy_floor * static_cast<double>(n);
}

bool is_converged(const ElasticSums& sums, double max_force, std::size_t n, const FireOptions& o) {
  return is_unjammed(sums, n, o.energy_floor) || max_force <= o.force_tolerance * sums.rms_contact_force;
}

/// x -= dt/2 v, v = 0: FIRE 2.0's correction after an uphill step.
void step_back(Particles& p, double dt) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] -= 0.5 * dt * p.vx[i], p.y[i] -= 0.5 * dt * p.vy[i], p.z[i] -= 0.5 * dt * p.vz[i];
    p.vx[i] = p.vy[i] = p.vz[i] = 0.0;
  }
}

/// v += dt F, the mixing toward F, then x += dt v (unit masses).
void mix_and_move(Particles& p, double dt, double alpha) {
  double v2 = 0.0, f2 = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] += dt * p.fx[i], p.vy[i] += dt * p.fy[i], p.vz[i] += dt * p.fz[i];
    v2 += p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
    f2 += p.fx[i] * p.fx[i] + p.fy[i] * p.fy[i] + p.fz[i] * p.fz[i];
  }
  const double mix = f2 > 0.0 ? alpha * std::sqrt(v2 / f2) : 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] = (1.0 - alpha) * p.vx[i] + mix * p.fx[i];
    p.vy[i] = (1.0 - alpha) * p.vy[i] + mix * p.fy[i];
    p.vz[i] = (1.0 - alpha) * p.vz[i] + mix * p.fz[i];
    p.x[i] += dt * p.vx[i], p.y[i] += dt * p.vy[i], p.z[i] += dt * p.vz[i];
  }
}

void at_rest(Particles& p) {
  std::fill(p.vx.begin(), p.vx.end(), 0.0);
  std::fill(p.vy.begin(), p.vy.end(), 0.0);
  std::fill(p.vz.begin(), p.vz.end(), 0.0);
}

}  // namespace

void FireOptions::validate() const {
  if (!(force_tolerance > 0.0 && force_tolerance < 1.0))
    throw std::invalid_argument(fmt::format("--force-tolerance must be in (0, 1), got {}", force_tolerance));
  if (max_iterations < 1)
    throw std::invalid_argument(fmt::format("--max-iterations must be >= 1, got {}", max_iterations));
  if (!(energy_floor >= 0.0 && std::isfinite(energy_floor)))
    throw std::invalid_argument(fmt::format("FIRE energy floor must be >= 0, got {}", energy_floor));
  if (!(dt_min > 0.0 && dt_min <= dt_start && dt_start <= dt_max && std::isfinite(dt_max)))
    throw std::invalid_argument("FIRE steps must satisfy 0 < dt_min <= dt_start <= dt_max");
  if (n_delay < 0 || !(f_inc > 1.0) || !(f_dec > 0.0 && f_dec < 1.0) || !(alpha_start > 0.0 && alpha_start < 1.0) ||
      !(f_alpha > 0.0 && f_alpha < 1.0))
    throw std::invalid_argument("FIRE constants out of range (n_delay >= 0, f_inc > 1, f_dec, alpha, f_alpha in (0, 1))");
}

double FireResult::force_ratio() const {
  return sums.rms_contact_force > 0.0 ? max_force / sums.rms_contact_force : 0.0;
}

FireResult minimise_fire(Particles& p, const Box& box, ElasticForces& forces, const FireOptions& o,
                         const std::function<bool()>& stop) {
  at_rest(p);
  FireResult r;
  r.sums = forces.evaluate(p, box);
  Norms s = norms(p);
  r.max_force = std::sqrt(s.f2_max);
  double dt = o.dt_start, alpha = o.alpha_start;
  int downhill = 0;
  while (!is_converged(r.sums, r.max_force, p.size(), o)) {
    if (r.iterations >= o.max_iterations) break;
    if (stop && (r.iterations & 1023) == 1023 && stop()) {
      r.interrupted = true;
      break;
    }
    if (s.power > 0.0) {
      if (++downhill > o.n_delay) dt = std::min(dt * o.f_inc, o.dt_max), alpha *= o.f_alpha;
    } else {
      downhill = 0;
      // FIRE 2.0's initial delay: the first steps start at rest (P = 0) and keep dt.
      if (r.iterations >= o.n_delay) dt = std::max(dt * o.f_dec, o.dt_min), alpha = o.alpha_start;
      step_back(p, dt);
    }
    mix_and_move(p, dt, alpha);
    r.sums = forces.evaluate(p, box);
    s = norms(p);
    r.max_force = std::sqrt(s.f2_max);
    ++r.iterations;
  }
  r.converged = is_converged(r.sums, r.max_force, p.size(), o);
  r.unjammed = is_unjammed(r.sums, p.size(), o.energy_floor);
  at_rest(p);
  return r;
}

}  // namespace jamlines::producer
