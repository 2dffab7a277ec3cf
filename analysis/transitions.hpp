// transitions: jamming transitions on the unloading branch from the peaks of dn_L/dphi and
// dn_S/dphi (Sec. III, Figs. 3-5): the first transition (the n_L peak) and, where the
// second-transition criterion holds (second_transition.hpp), the second (an n_S peak); the
// quantities at each transition taken from the jammed side; E_kin/E_pot at the transitions
// (Fig. 2 arrows). Peak geometry is derivative_peak.hpp, the noise peak_noise.hpp.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "analysis/derivative_peak.hpp"
#include "analysis/peak_noise.hpp"
#include "analysis/second_transition.hpp"

namespace jamlines::analysis {

struct TransitionOptions {
  /// Quantities at a transition come from the frames with phi_J < phi <= phi_J + window,
  /// the peak's own frame excluded, extrapolated linearly back to phi_J: below phi_J the
  /// packing is not jammed, and the peak's frame is mid-jump. Units of volume fraction.
  double jammed_side_window = 0.005;
  /// A derivative peak is significant when its prominence is at least this many standard
  /// deviations of its own noise (BranchNoise::assess: the noise of n around the peak, the
  /// peak itself left out, so that a broad jump made of many rearrangements is not its own
  /// noise while a staircase of rearrangements beside a peak still is). 5 keeps false alarms
  /// on pure noise rare (the PureNoise test holds it to that).
  double significance = 5.0;
  /// The bases of a peak (for its prominence) are searched within +- this in phi, so that a
  /// broad smooth rise or far-away noise does not count as part of the peak.
  double prominence_window = 0.02;
  /// The criterion for a second transition besides the significance above.
  SecondTransitionOptions second;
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
  SecondTransitionCheck second_check;  ///< the criterion's tests on the nearest candidate
  std::string second_verdict;          ///< the criterion's outcome, in words
  std::size_t duplicates_dropped = 0;
};

/// Runs the analysis. Throws std::invalid_argument for fewer than 5 distinct frames, NaN in
/// phi or in a present n column, mismatched lengths, or no species at all.
TransitionResult find_transitions(const TransitionInput& in, const TransitionOptions& options = {});

/// The value of y at phi_j from the jammed side (see TransitionOptions::jammed_side_window):
/// frames with max(phi_j, exclude_up_to) < phi <= phi_j + window, fitted linearly and
/// evaluated at phi_j. `exclude_up_to` keeps the peak's own (mid-jump) frame out when the
/// refined phi_j lies just below it. NaN entries of y are skipped; nullopt when no frame
/// lies in the window. When every frame's y is >= 0 the value is too (clamped at 0).
std::optional<JammedSideValue> jammed_side_value(std::span<const double> phi, std::span<const double> y,
                                                 double phi_j, double window, double exclude_up_to = -1.0);

}  // namespace jamlines::analysis
