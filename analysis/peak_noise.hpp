// peak_noise: the noise of a fraction n(phi) along a branch and of its five-point derivative,
// and the significance of a derivative peak against the noise around it (Sec. III: a jump of
// n_L or n_S must stand out from the rearrangements beside it to count as a transition).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "analysis/derivative.hpp"
#include "analysis/derivative_peak.hpp"

namespace jamlines::analysis {

/// Robust noise of y on a grid x from the residuals r_i = (y_i - linear interpolation of its
/// neighbours) / sqrt(1 + a^2 + b^2): the RMS of the smallest 90 % of |r|, scaled to a
/// Gaussian standard deviation; insensitive to a few jumps, non-zero for quantised data;
/// never below `floor`.
double estimate_noise(std::span<const double> x, std::span<const double> y, double floor);

/// The noise of one fraction n on a branch (phi ascending) and what it implies for dn/dphi.
class BranchNoise {
 public:
  /// stencils: the five-point stencils dn/dphi is computed with on phi; floor: the lowest
  /// noise of n believed (e.g. the quantisation 1/(N sqrt 12) of a fraction of N particles).
  BranchNoise(std::span<const double> phi, std::span<const double> n, std::vector<FivePointStencil> stencils,
              double floor);

  /// Standard deviation of the white noise of n over the whole branch (estimate_noise).
  double level() const { return level_; }
  /// Standard deviation of dn/dphi per grid point for white noise of n of that level.
  std::vector<double> derivative_noise() const;
  /// Fills p.noise_n, p.noise and p.significance of a peak of d = dn/dphi whose geometry is
  /// set: the noise of n within +-window in phi of the peak with the whole peak left out
  /// (from its left to its right base, at least +-max(half-widths, 3 points)), never below
  /// level(), and level() itself when fewer than 8 residuals remain; propagated exactly to
  /// the prominence d_peak - d_base through the two stencils.
  void assess(DerivativePeak& p, std::span<const double> d, double window) const;

 private:
  double local_level(std::size_t i, double window, double exclude_lo, double exclude_hi) const;
  double difference_noise(std::size_t i, std::size_t b, double noise_n) const;

  std::vector<double> phi_;
  std::vector<FivePointStencil> stencils_;
  std::vector<double> residual_;  // normalised residuals of n, index i - 1 for grid point i
  double level_ = 0.0;
};

}  // namespace jamlines::analysis
