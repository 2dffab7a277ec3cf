// particles: the structure-of-arrays particle state the kernels work on.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/box.hpp"
#include "producer/scene.hpp"

namespace jamlines::producer {

/// One array per component so that the pair loop and the integrator stream through
/// memory. Particle order is fixed for a run: the n_large large particles first, then the
/// small ones (the neighbour list relies on it, see neighbor_list.hpp). Lengths in units
/// of 2 r_L, time in t_u, mass in m_u.
struct Particles {
  std::size_t n_large = 0;
  std::vector<double> x, y, z;     ///< positions, wrapped into [0, L) every step
  std::vector<double> vx, vy, vz;  ///< velocity relative to the affine flow of the box
  std::vector<double> fx, fy, fz;  ///< total force at the current positions (contacts + background)
  std::vector<double> radius;      ///< units of 2 r_L
  std::vector<double> mass;        ///< units of m_u
  std::vector<double> inv_mass;
  std::vector<std::uint8_t> species;  ///< 0 large, 1 small (formats' Species codes)

  std::size_t size() const { return x.size(); }
  std::size_t n_small() const { return size() - n_large; }
  /// n_large large then n_small small particles of `scene`, at the origin, at rest.
  static Particles of_scene(const Scene& scene);
  /// Particles with the given radii/masses (tests): the caller keeps large ones first.
  static Particles custom(const std::vector<double>& radius, const std::vector<double>& mass, std::size_t n_large);
  /// The particles in another order: particle k of the result is particle from[k] of this
  /// one (from must be a permutation that keeps the large ones first).
  Particles permuted(const std::vector<std::uint32_t>& from) const;
  Vec3 position(std::size_t i) const { return {x[i], y[i], z[i]}; }
  Vec3 velocity(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
  void set_position(std::size_t i, const Vec3& p) { x[i] = p[0], y[i] = p[1], z[i] = p[2]; }
  void set_velocity(std::size_t i, const Vec3& v) { vx[i] = v[0], vy[i] = v[1], vz[i] = v[2]; }
};

}  // namespace jamlines::producer
