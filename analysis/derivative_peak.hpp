// derivative_peak: the geometry of a maximum of a sampled derivative curve dn/dphi (Sec. III,
// Fig. 3): its position refined between grid points, height, prominence above its bases,
// and half-widths at half prominence. The peak's noise and significance are filled in by
// peak_noise.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace jamlines::analysis {

/// A maximum of a derivative curve.
struct DerivativePeak {
  std::size_t index = 0;       ///< grid index (branch sorted by phi)
  double phi = 0.0;            ///< position: vertex of the parabola through the top three points
  double phi_grid = 0.0;       ///< the grid point of the maximum
  double height = 0.0;         ///< dn/dphi there
  double prominence = 0.0;     ///< height above the higher of its two bases (within the window)
  std::optional<double> fwhm;  ///< full width at half prominence (absent if a side never falls)
  std::optional<double> left_half, right_half;  ///< the two half-widths
  /// Grid indices of the lowest points on either side within the window (the bases), absent
  /// when the curve rises at once or the window holds no point on that side.
  std::optional<std::size_t> left_base, right_base;
  double noise_n = 0.0;       ///< noise of n around the peak, the peak left out (never below the branch's)
  double noise = 0.0;         ///< standard deviation of the prominence from that noise of n
  double significance = 0.0;  ///< prominence / noise
  bool at_edge = false;       ///< within two points of an end of the branch

  /// The base the prominence is measured from: the higher of the two (either if one is absent).
  std::optional<std::size_t> base(std::span<const double> d) const;
};

/// The geometry of the maximum of d at grid index i on the grid phi (ascending): every field
/// but noise_n, noise and significance. Bases are searched within +-window in phi (units of
/// phi) and stop at the first point higher than the peak, so that a broad smooth rise or a
/// far-away peak does not count as part of this one.
DerivativePeak peak_geometry(std::span<const double> phi, std::span<const double> d, std::size_t i,
                             double window);

/// Interior strict local maxima (d_i > d_{i-1} and d_i >= d_{i+1}), ascending.
std::vector<std::size_t> local_maxima(std::span<const double> d);

/// Index of the global maximum (the first, if repeated); d must not be empty.
std::size_t global_maximum(std::span<const double> d);

}  // namespace jamlines::analysis
