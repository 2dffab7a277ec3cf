// Helpers shared by the producer tests: small random scenes and brute-force references.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <utility>
#include <vector>

#include "formats/box.hpp"
#include "producer/contact_model.hpp"
#include "producer/integrator.hpp"
#include "producer/placement.hpp"
#include "producer/scene.hpp"

namespace jamlines::producer::testing {

/// A random start of scene (n, delta, x_s) at phi with velocities uniform in [-v, v].
inline std::pair<Particles, Box> random_start(std::int64_t n, double delta, double x_s, double phi, std::uint64_t seed,
                                              double v = 0.1) {
  SceneParams sp;
  sp.n = n;
  sp.delta = delta;
  sp.x_s = x_s;
  const Scene scene = make_scene(sp);
  Particles p = Particles::of_scene(scene);
  Random rng(seed);
  PlacementParams pl;
  pl.phi_ini = phi;
  pl.v_ini = v;
  const Box box = place_randomly(p, pl, rng);
  return {std::move(p), box};
}

inline Scene scene_of(std::int64_t n, double delta, double x_s) {
  SceneParams sp;
  sp.n = n;
  sp.delta = delta;
  sp.x_s = x_s;
  return make_scene(sp);
}

/// Every pair (i > j) with alpha > -margin by brute force over the minimum image.
inline std::vector<std::pair<std::size_t, std::size_t>> touching_pairs(const Particles& p, const Box& box,
                                                                       double margin = 0.0) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      const Vec3 d = box.minimum_image({p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]});
      const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (r < p.radius[i] + p.radius[j] + margin) out.emplace_back(i, j);
    }
  return out;
}

/// Whether the list holds pair (i, j), i > j.
inline bool listed(const NeighborList& list, std::size_t i, std::size_t j) {
  const std::uint32_t* nb = list.neighbors(i);
  for (std::uint32_t k = 0; k < list.count(i); ++k)
    if (nb[k] == j) return true;
  return false;
}

/// The same doubles to the bit (trajectories that must not depend on a speed-only choice).
inline bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

inline double kinetic_energy(const Particles& p) {
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) e += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
  return e;
}

inline double potential_energy(const Particles& p, const Box& box, double kappa = 1.0) {
  double e = 0.0;
  for (const auto& [i, j] : touching_pairs(p, box)) {
    const Vec3 d = box.minimum_image({p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]});
    const double a = p.radius[i] + p.radius[j] - std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    e += 0.5 * kappa * a * a;
  }
  return e;
}

}  // namespace jamlines::producer::testing
