// second_transition: the criterion for a second jamming transition (Sec. III, Fig. 4(a), Fig. 5's
// solid symbols). A second transition is small particles jamming onto a structure that the
// large particles already carry: at the first transition (the n_L peak) most small particles
// are still rattlers, and a later n_S peak, standing out from the noise and resolved from the
// first, carries most of the rise of n_S that follows. Where both species jam together
// (delta >= 0.41, or X_S above X_S*) n_S is high already at the first transition and later
// n_S peaks are rearrangements of a jammed packing, not a transition.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/derivative_peak.hpp"

namespace jamlines::analysis {

/// The criterion's thresholds (all dimensionless; phi ranges in units of volume fraction).
struct SecondTransitionOptions {
  /// The n_S peak must lie above the first transition by at least separation x (right
  /// half-width of the n_L peak + left half-width of the n_S peak): two peaks closer than
  /// their widths are one jump seen through both species.
  double separation = 1.0;
  /// ... and by at least this many grid points (a five-point stencil spans four spacings).
  std::size_t min_separation_points = 3;
  /// n_S / n_L just above the first transition must not exceed this: most small particles
  /// are still rattlers in the structure the large ones carry (near 1 when both jam together).
  double max_small_ratio_at_first = 0.5;
  /// "Just above the first transition": the frames with phi_J1 < phi <= phi_J1 + this (and
  /// below where the candidate's rise is measured from), of which n_L and n_S are taken as medians,
  /// so that the few mid-jump frames at phi_J1 do not count.
  double first_probe = 0.01;
  /// The n_S peak must carry at least this share of the rise of n_S between just above the
  /// first transition and the top of the branch: a jump of the small particles into the
  /// network, not one step of a gradual filling in (rearrangements under compression).
  double min_rise_share = 0.5;
  /// The rise a peak carries: n_S at phi_S + this minus n_S at phi_S - this (but not below the
  /// end of the first jump), each the median of the three nearest frames. A fixed span, not the
  /// peak's own width, since a jump made of many rearrangements has a ragged derivative whose
  /// half-widths and bases lie inside it; 0.02 holds a whole jump of n_S at the paper's rates.
  double rise_window = 0.02;
  /// The top of the branch for that rise: the median of n_S over phi >= phi_max - this.
  double top_probe = 0.005;
  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// The branch (phi ascending) and the peaks the criterion judges.
struct SecondTransitionInput {
  std::span<const double> phi, n_l, n_s;  ///< volume fraction; non-rattler fractions
  DerivativePeak first;                   ///< the n_L peak (the first transition)
  /// Local maxima of dn_S/dphi above the first transition, geometry and significance set.
  std::vector<DerivativePeak> candidates;
  double significance = 5.0;  ///< least significance of a peak (TransitionOptions::significance)
};

/// One candidate n_S peak against each test of the criterion.
struct SecondTransitionCandidate {
  DerivativePeak peak;
  double separation_ratio = 0.0;   ///< (phi_S - phi_J1) / (right half-width L + left half-width S); 0 if a width is absent
  double n_l_at_first = 0.0;       ///< median n_L just above the first transition
  double n_s_at_first = 0.0;       ///< median n_S there
  double small_ratio_at_first = 0.0;  ///< n_s_at_first / n_l_at_first
  double rise = 0.0;               ///< n_S across the peak (SecondTransitionOptions::rise_window)
  double rise_after_first = 0.0;   ///< n_S at the top of the branch minus n_s_at_first
  double rise_share = 0.0;         ///< rise / rise_after_first (0 if there is no later rise)
  bool significant = false, resolved = false, small_rattlers_at_first = false, carries_rise = false;
  bool accepted() const { return significant && resolved && small_rattlers_at_first && carries_rise; }
};

/// The criterion's outcome.
struct SecondTransitionCheck {
  /// The candidate the verdict is about: the accepted peak of largest prominence if any, else
  /// the one that came closest (the most tests passed, then the largest significance);
  /// absent when dn_S/dphi has no local maximum above phi_J1.
  std::optional<SecondTransitionCandidate> candidate;
  bool found = false;   ///< candidate is accepted: a second transition
  std::string verdict;  ///< the outcome and the rule, in words
};

/// Judges the candidates. Throws std::invalid_argument for bad options or mismatched lengths.
SecondTransitionCheck judge_second_transition(const SecondTransitionInput& in,
                                              const SecondTransitionOptions& options = {});

}  // namespace jamlines::analysis
