// placement: the random start of docs/conventions.md §3 step 1: uniform positions at phi_ini (overlaps
// allowed) and uniform random velocities, from a seeded, serialisable generator.
#pragma once

#include <cstdint>
#include <random>
#include <string>

#include "formats/box.hpp"
#include "producer/particles.hpp"

namespace jamlines::producer {

/// A 64-bit Mersenne Twister with a portable double in [0, 1): the same seed gives the
/// same start on every platform (std::uniform_real_distribution is not specified
/// bit-exactly). Its state serialises to text for checkpoints.
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  std::string state() const;
  void set_state(const std::string& s);  ///< throws std::invalid_argument on a malformed state

 private:
  std::mt19937_64 engine_;
};

struct PlacementParams {
  double phi_ini = 0.3;  ///< volume fraction of the cubic box
  /// Each velocity component uniform in [-v_ini, v_ini], units of 2 r_L / t_u, then the
  /// mean (centre-of-mass) velocity removed. 0.1 is ~7 % of the speed sqrt(kappa/m_L) 2 r_L
  /// that compresses a large-large contact by one diameter, so the start is a warm gas
  /// whose energy comes mostly from the random overlaps (as in the paper).
  double v_ini = 0.1;
};

/// Relabels the positions within each species (large, then small) in Morton (Z) order of
/// a 2^21 grid on the cube of `edge`: particles close in space get close indices, so the
/// pair loop finds a particle's partners in nearby memory. Done once: particles move
/// little relative to their neighbours once the packing is dense. It is meant for N whose
/// state exceeds a core's caches; at N = 6000 the whole state fits in one core's L2, so
/// the order matters little there. Radii and masses stay with their index.
void sort_spatially(Particles& p, double edge);

/// Places the particles uniformly in a cube of volume sum(4/3 pi r^3) / phi_ini and
/// returns that box. Positions first (x, y, z per particle in order), relabelled by
/// sort_spatially(), then velocities. phi_ini in (0, 1) and v_ini >= 0 (the options are
/// checked in run_setup.cpp).
Box place_randomly(Particles& p, const PlacementParams& params, Random& rng);

}  // namespace jamlines::producer
