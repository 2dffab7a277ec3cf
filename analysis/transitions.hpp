// transitions: jamming transitions on the unloading branch from the peaks of dn_L/dphi and
// dn_S/dphi (Sec. III, Fig. 3, SPEC.md 5): the first transition (n_L) and, where a separate
// later n_S peak exists, the second; peak heights and widths; quantities at each
// transition taken from the jammed side; E_kin/E_pot at the transitions (Fig. 2 arrows).
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace jamlines::analysis {

struct TransitionOptions {
  /// Quantities at a transition come from the frames with phi_J < phi <= phi_J + window,
  /// the peak's own frame excluded, extrapolated linearly back to phi_J (SPEC.md 5).
  /// Dimensionless (volume fraction).
  double jammed_side_window = 0.005;
  /// A derivative peak is significant when its prominence is at least this many standard
  /// deviations of the prominence's own noise (d_peak - d_base, exact for white noise of n of
  /// the level found around the peak: the trimmed RMS of the residuals of n (from the linear
  /// interpolation of the neighbours) within the prominence window, with the whole peak left
  /// out, from its left to its right base and at least +-max(half-widths, 3 points); never
  /// below the whole branch's level, which is used when fewer than 8 residuals remain). A
  /// broad jump of n made of many rearrangements thus is not its own noise (a real delta =
  /// 0.15 second transition), while steps beside a peak still are (delta = 0.41 staircase
  /// just above jamming). In pure-noise branches of 250 jittered frames (the PureNoise test's
  /// set-up, seeds 1..400) the largest noise peak reached 4.21 of these (median 2.96), so 5 is
  /// a false-alarm rate well below 1 in 400 branches.
  double significance = 5.0;
  /// The bases of a peak (for its prominence) are searched within +- this in phi, so that a
  /// broad smooth rise or far-away noise does not count as part of the peak.
  double prominence_window = 0.02;
  /// A second transition's n_S peak must lie above the first transition by at least
  /// separation x (right half-width of the n_L peak + left half-width of the n_S peak) ...
  double separation = 1.0;
  /// ... and by at least this many grid points.
  std::size_t min_separation_points = 3;
  /// Lower bounds on the noise (standard deviation) of n_L and n_S, e.g. the quantisation
  /// 1/(N sqrt 12) of a fraction of N particles; dimensionless.
  double noise_floor_l = 1e-6, noise_floor_s = 1e-6;
  /// Frames whose phi differ by at most this are one state (the later in the list is dropped).
  double duplicate_tol = 1e-12;
  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// The unloading branch, one entry per frame, in any order. n_s empty or all NaN when there
/// are no small particles (then n_l alone); n_l likewise when there are no large ones.
struct TransitionInput {
  std::vector<double> phi;           ///< volume fraction
  std::vector<double> n_l, n_s;      ///< non-rattler fractions N~_L/N_L, N~_S/N_S
  std::vector<double> time;          ///< optional: time of each frame (units of t_u)
  std::vector<double> e_kin, e_pot;  ///< optional: energies (units of kappa_n (2 r_L)^2)
  /// Reported at each transition from the jammed side (e.g. phi_tilde, Z_tilde_LL,
  /// alpha_LS); NaN marks a value that does not exist (NA).
  std::vector<std::pair<std::string, std::vector<double>>> quantities;
};

/// A maximum of a derivative curve.
struct DerivativePeak {
  std::size_t index = 0;       ///< grid index (branch sorted by phi)
  double phi = 0.0;            ///< position: vertex of the parabola through the top three points
  double phi_grid = 0.0;       ///< the grid point of the maximum
  double height = 0.0;         ///< dn/dphi there
  double prominence = 0.0;     ///< height above the higher of its two bases (within the window)
  std::optional<double> fwhm;  ///< full width at half prominence (absent if a side never falls)
  std::optional<double> left_half, right_half;  ///< the two half-widths
  double noise_n = 0.0;       ///< noise of n around the peak, the peak left out (never below the branch's)
  double noise = 0.0;         ///< standard deviation of the prominence from that noise of n
  double significance = 0.0;  ///< prominence / noise
  bool at_edge = false;       ///< within two points of an end of the branch
};

/// A value at a transition from the jammed side.
struct JammedSideValue {
  double value = 0.0;
  std::size_t frames = 0;     ///< frames used
  bool extrapolated = false;  ///< linear fit back to phi_J (>= 2 frames) or the one frame
};

struct Transition {
  std::string species;  ///< "L" (from n_L) or "S" (from n_S)
  DerivativePeak peak;
  double phi_j = 0.0;                                                      ///< = peak.phi
  std::vector<std::pair<std::string, std::optional<JammedSideValue>>> at;  ///< the quantities
  std::optional<double> time;  ///< time at phi_J, interpolated between the bracketing frames
  /// E_kin/E_pot at the first frame above phi_J (the arrows of Fig. 2): below phi_J E_pot
  /// vanishes, so neither the peak frame nor an extrapolation of the ratio is meaningful.
  std::optional<double> energy_ratio;
  std::optional<double> energy_ratio_phi;
  /// The peak's right half-width exceeds half the jammed-side window: frames in the window
  /// are still partly inside the jump, so the jammed-side values are too (a smooth transition).
  bool window_inside_jump = false;
};

struct TransitionResult {
  std::vector<double> phi;                       ///< the branch, sorted ascending, duplicates dropped
  std::vector<double> dn_l, dn_s;                ///< five-point derivatives (empty if the species is absent)
  std::vector<double> noise_dn_l, noise_dn_s;    ///< their noise (standard deviation) per point
  double noise_n_l = 0.0, noise_n_s = 0.0;       ///< noise of n_L, n_S (robust estimate, floored)
  std::vector<DerivativePeak> peaks_l, peaks_s;  ///< significant local maxima, ascending phi
  std::optional<DerivativePeak> main_l, main_s;  ///< global maxima (phi_J of each species)
  Transition first;
  std::optional<Transition> second;
  std::string second_verdict;  ///< the criterion's outcome, in words
  std::size_t duplicates_dropped = 0;
};

/// Runs the analysis. Throws std::invalid_argument for fewer than 5 distinct frames, NaN in
/// phi or in a present n column, mismatched lengths, or no species at all.
TransitionResult find_transitions(const TransitionInput& in, const TransitionOptions& options = {});

/// Robust noise of y on a grid x from the residuals r_i = (y_i - linear interpolation of its
/// neighbours) / sqrt(1 + a^2 + b^2): the RMS of the smallest 90 % of |r|, scaled to a
/// Gaussian standard deviation; insensitive to a few jumps, non-zero for quantised data;
/// never below `floor`.
double estimate_noise(std::span<const double> x, std::span<const double> y, double floor);

/// The value of y at phi_j from the jammed side (see TransitionOptions::jammed_side_window):
/// frames with max(phi_j, exclude_up_to) < phi <= phi_j + window, fitted linearly and
/// evaluated at phi_j. `exclude_up_to` keeps the peak's own (mid-jump) frame out when the
/// refined phi_j lies just below it. NaN entries of y are skipped; nullopt when no frame
/// lies in the window.
std::optional<JammedSideValue> jammed_side_value(std::span<const double> phi, std::span<const double> y,
                                                 double phi_j, double window, double exclude_up_to = -1.0);

}  // namespace jamlines::analysis
