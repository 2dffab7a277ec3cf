// scene: (N, delta, X_S) -> particle counts, radii and masses (docs/conventions.md §1).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace jamlines::producer {

/// What the user asks for.
struct SceneParams {
  std::int64_t n = 6000;  ///< total number of particles N = N_L + N_S (>= 2)
  double delta = 0.41;    ///< size ratio r_S / r_L, in (0, 1]
  double x_s = 0.3;       ///< volume concentration of small particles, in [0, 1]
  /// Throws std::invalid_argument naming the flag when N < 2, delta outside (0, 1] or
  /// X_S outside [0, 1] (NaN included).
  void validate() const;
};

/// What is realised after rounding the counts to integers. Dimensionless units:
/// length 2 r_L, density rho = 1, so m_L = pi/6 and m_S = m_L delta^3.
struct Scene {
  std::int64_t n_large = 0, n_small = 0;
  double delta = 1.0;
  double r_large = 0.5;  ///< units of 2 r_L
  double r_small = 0.5;  ///< units of 2 r_L
  double m_large = 0.0;  ///< units of m_u = 8 rho r_L^3
  double m_small = 0.0;
  double x_s = 0.0;  ///< realised X_S = N_S delta^3 / (N_L + N_S delta^3)
  std::vector<std::string> warnings;  ///< e.g. delta < 0.15, X_S changed by rounding
  std::int64_t n() const { return n_large + n_small; }
};

/// The counts, radii and masses of p, which must be valid (SceneParams::validate()).
Scene make_scene(const SceneParams& p);

}  // namespace jamlines::producer
