// Conservation laws of the integrator: energy to O(dt^2) without damping, momentum to
// round-off with contact damping (gamma_b = 0, fixed box).
#include <gtest/gtest.h>

#include <cmath>

#include "producer_test_util.hpp"

using namespace jamlines::producer;
using namespace jamlines::producer::testing;
using jamlines::Box;
using jamlines::Vec3;

namespace {

/// RMS of E(t) - E(0) over `steps` steps of `d` (no damping), sampled 500 times.
double energy_error(Dynamics& d, std::int64_t steps, double& relative) {
  const double e0 = kinetic_energy(d.particles()) + potential_energy(d.particles(), d.box());
  double sum2 = 0.0;
  std::int64_t samples = 0;
  const std::int64_t every = steps / 500;
  for (std::int64_t k = 1; k <= steps; ++k) {
    d.step();
    if (k % every == 0) {
      const double e = kinetic_energy(d.particles()) + potential_energy(d.particles(), d.box());
      sum2 += (e - e0) * (e - e0);
      ++samples;
    }
  }
  const double rms = std::sqrt(sum2 / static_cast<double>(samples));
  relative = rms / e0;
  return rms;
}

DynamicsParams undamped(const Scene& scene, double dt_factor) {
  ContactMaterial m;
  m.gamma_n = 0.0;
  DynamicsParams dp;
  dp.contact = make_contact_params(scene, m, dt_factor);
  dp.gamma_b = 0.0;
  dp.skin = 0.2;
  return dp;
}

/// A compressed fcc crystal of 32 large particles (nearest-neighbour distance 0.95: twelve
/// contacts of overlap 0.05 each, rigid, no floppy mode) with small random velocities.
Dynamics compressed_crystal(double dt_factor) {
  const Scene scene = scene_of(32, 0.73, 0.0);
  Particles p = Particles::of_scene(scene);
  const double a = 0.95 * std::sqrt(2.0);  // cubic cell
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  Random rng(3);
  std::size_t i = 0;
  for (int cx = 0; cx < 2; ++cx)
    for (int cy = 0; cy < 2; ++cy)
      for (int cz = 0; cz < 2; ++cz)
        for (const auto& b : basis) {
          p.set_position(i, {a * (cx + b[0] + 0.25), a * (cy + b[1] + 0.25), a * (cz + b[2] + 0.25)});
          p.set_velocity(i, {0.02 * rng.uniform() - 0.01, 0.02 * rng.uniform() - 0.01, 0.02 * rng.uniform() - 0.01});
          ++i;
        }
  return Dynamics(std::move(p), Box::cubic(2.0 * a), undamped(scene, dt_factor));
}

/// 64 bidisperse particles started on a loose lattice with velocities in [-0.3, 0.3]:
/// a gas whose contacts open and close all the time.
Dynamics gas(double dt_factor) {
  const Scene scene = scene_of(64, 0.73, 0.3);
  Particles p = Particles::of_scene(scene);
  Random rng(7);
  const double a = 1.25;
  for (std::size_t i = 0; i < 64; ++i) {
    p.set_position(i, {a * (0.5 + static_cast<double>(i % 4)), a * (0.5 + static_cast<double>((i / 4) % 4)),
                       a * (0.5 + static_cast<double>(i / 16))});
    p.set_velocity(i, {0.6 * rng.uniform() - 0.3, 0.6 * rng.uniform() - 0.3, 0.6 * rng.uniform() - 0.3});
  }
  return Dynamics(std::move(p), Box::cubic(4.0 * a), undamped(scene, dt_factor));
}

}  // namespace

TEST(Conservation, EnergyErrorIsSecondOrderInDtWhileContactsPersist) {
  // No contact opens or closes, the force is smooth, and velocity Verlet's energy error
  // must scale as dt^2. Same physical time: 1e5 steps at dt = t_c/50, 2e5 at dt/2.
  double rel = 0.0, unused = 0.0;
  Dynamics a = compressed_crystal(50.0), b = compressed_crystal(100.0);
  const double e1 = energy_error(a, 100000, rel);
  const double e2 = energy_error(b, 200000, unused);
  EXPECT_LT(rel, 1e-4);
  EXPECT_GT(e1 / e2, 3.6) << e1 << " " << e2;
  EXPECT_LT(e1 / e2, 4.4) << e1 << " " << e2;
}

TEST(Conservation, EnergyErrorSmallAndShrinkingInAGas) {
  // Each switch-on of kappa alpha is a kink of the force, which leaves a single halving
  // of dt between about 2x and 7x (a 1-D leapfrog through a kink does the same at these
  // dt); the error stays small and falls with dt.
  double rel = 0.0, unused = 0.0;
  Dynamics a = gas(50.0), b = gas(100.0);
  const double e1 = energy_error(a, 100000, rel);
  const double e2 = energy_error(b, 200000, unused);
  EXPECT_LT(rel, 1e-3);
  EXPECT_GT(e1 / e2, 1.8) << e1 << " " << e2;
}

TEST(Conservation, MomentumToRoundOffWithContactDamping) {
  auto [p, box] = random_start(60, 0.41, 0.3, 0.5, 11, 0.3);
  // A net momentum to conserve, not just zero.
  for (std::size_t i = 0; i < p.size(); ++i) p.vx[i] += 0.05;
  const Scene scene = scene_of(60, 0.41, 0.3);
  DynamicsParams dp;
  dp.contact = make_contact_params(scene, {}, 50.0);  // gamma_n = 0.0136 on
  dp.gamma_b = 0.0;
  dp.skin = 0.1;
  Dynamics d(std::move(p), box, dp);
  auto momentum = [&](double& scale) {
    const auto& q = d.particles();
    Vec3 m{0.0, 0.0, 0.0};
    scale = 0.0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      m[0] += q.mass[i] * q.vx[i], m[1] += q.mass[i] * q.vy[i], m[2] += q.mass[i] * q.vz[i];
      scale += q.mass[i] * std::sqrt(q.vx[i] * q.vx[i] + q.vy[i] * q.vy[i] + q.vz[i] * q.vz[i]);
    }
    return m;
  };
  double s0 = 0.0;
  const Vec3 m0 = momentum(s0);
  double e_start = kinetic_energy(d.particles());
  for (int k = 0; k < 3000; ++k) d.step();
  double s1 = 0.0;
  const Vec3 m1 = momentum(s1);
  for (int a = 0; a < 3; ++a)
    EXPECT_LT(std::abs(m1[static_cast<std::size_t>(a)] - m0[static_cast<std::size_t>(a)]), 1e-13 * s0) << "axis " << a;
  // The dashpot did dissipate: the test is not vacuous.
  EXPECT_LT(kinetic_energy(d.particles()), e_start);
}
