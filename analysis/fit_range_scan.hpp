// fit_range_scan: the power-law fit repeated over growing fit ranges (Appendix C,
// Figs. 15-16) and the plateau criterion that chooses one.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/power_law_fit.hpp"

namespace jamlines::analysis {

struct RangeScanOptions {
  /// Lower edge: only points with phi > phi_start (e.g. phi_J of the transitions). The
  /// fitted points are further restricted to those above the last point with P <= 0 (or
  /// below p_floor), since pressure is positive all the way up from jamming on the jammed side.
  std::optional<double> phi_start;
  std::size_t n_min = 3;  ///< first fit: the first 3 points above phi_start
  std::size_t n_max = 0;  ///< last fit (0: all points)
  /// Points with P <= p_floor x max(P) (over the points above phi_start, phi_max_limit
  /// ignored) count as unjammed, like P <= 0:
  /// rattler or transient pressures below a part's own jamming, not a power law.
  double p_floor = 1e-6;
  /// Plateau: the window of fits n' in [n, max(n + min_fits - 1, floor(ratio n))] whose
  /// parameters vary least: S = range(a)/|median a| + range(phi_J)/median(phi_max - phi_J)
  /// + range(ln P0), over converged fits with dof >= 1; the chosen fit is the one in the
  /// best window nearest n sqrt(ratio). A window in log(range), so that the natural 1/n
  /// settling of long fits does not masquerade as a plateau.
  double plateau_ratio = 1.5;
  std::size_t plateau_min_fits = 3;
  /// Only fits whose points span this phi (phi_min <= it <= phi_max) may be chosen, so that
  /// a quantity read there (K at phi_J + 0.01) is never an extrapolation of the fit.
  std::optional<double> must_cover;
  /// Only points with phi <= this enter the fits (a narrow range near jamming).
  std::optional<double> phi_max_limit;
  std::optional<std::size_t> forced_n;   ///< force the fit with this many points
  std::optional<double> forced_phi_max;  ///< force the fit of all points up to this phi
  /// Lower-edge cleaning (phi_J free only): the first point is skipped while a fit of the
  /// next max(2 n_min, 8) points puts phi_J at or above it, i.e. while it lies below
  /// jamming (a rattler pressure, or a mid-jump frame); at most this many points. 0: off.
  std::size_t max_skipped = 10;
  PowerLawFitOptions fit{};
  void validate() const;
};

struct RangeScanRow {
  std::size_t n = 0;     ///< number of points
  double phi_max = 0.0;  ///< largest phi in the fit
  PowerLawFit fit;
  std::optional<double> sensitivity;  ///< S of the window starting here (when defined)
};

/// The fit-range systematic of a chosen fit: half the range, (max - min)/2, of each
/// parameter over the usable fits (converged, dof >= 1) of its window. The window is the
/// plateau window for a plateau choice; otherwise (forced or fallback choices) the fits
/// whose number of points lies within a factor sqrt(plateau_ratio) of the chosen one's.
/// Half the range rather than a standard deviation: the fits of a window share most of
/// their points, so their scatter is not that of independent samples.
struct RangeSystematic {
  std::size_t first = 0, last = 0;  ///< rows of the window (indices into RangeScan::rows)
  std::size_t n_fits = 0;           ///< usable fits in it (the spread is 0 when only one)
  PowerLawParams half_range;        ///< of phi_J, a, P0 (units of each)
};

/// Statistical (covariance) and systematic (fit range) parts of an error, and their
/// combination in quadrature, sqrt(stat^2 + sys^2): the two come from independent causes
/// (the noise of the data, the choice of the range).
struct ErrorParts {
  std::optional<double> stat;  ///< absent when the fit has no covariance (dof = 0)
  double sys = 0.0;
  std::optional<double> total() const;
};
struct ParameterErrors {
  ErrorParts phi_j, a, p0;
};

struct RangeScan {
  std::vector<RangeScanRow> rows;
  std::optional<std::size_t> chosen;  ///< index into rows
  std::string choice;                 ///< how the fit was chosen, in words
  double phi_first = 0.0;             ///< smallest phi that may enter a fit
  std::size_t n_available = 0;        ///< points available to the scan
  std::vector<double> skipped;        ///< phi of the points skipped as below jamming
  /// The last point above the lower edge (phi_max_limit ignored) with P <= p_floor max P: the
  /// data are unjammed there, and the jammed side starts after it. Absent when P > floor
  /// throughout.
  std::optional<double> last_unjammed_phi;
  std::optional<RangeSystematic> systematic;  ///< with the chosen fit
  /// Errors of the chosen fit's parameters: covariance and fit range (absent without a choice).
  std::optional<ParameterErrors> errors() const;
  /// Indices of the usable fits of the systematic window (the chosen fit's neighbours).
  std::vector<std::size_t> window_fits() const;
};

/// Fits the first n points above the lower edge for n = n_min, n_min + 1, ..., each warm
/// started from the previous fit and seeded afresh, then applies the plateau criterion
/// (or the forced range) among the fits that cover `must_cover`, and measures the
/// fit-range systematic around the chosen fit. Throws std::invalid_argument for bad input.
RangeScan scan_fit_range(std::span<const double> phi, std::span<const double> p,
                         const RangeScanOptions& options = {});

}  // namespace jamlines::analysis
