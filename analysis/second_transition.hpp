// second_transition: the criterion for a second jamming transition (Sec. III, Fig. 4(a), Fig. 5's
// solid symbols). A second transition is small particles jamming onto a structure that the
// large particles already carry: at the first transition (the n_L peak) most small particles
// are still rattlers, they stay rattlers while the large particles alone carry the packing,
// and a later n_S peak, standing out from the noise and resolved from the first, carries most
// of the rise of n_S that follows. Where both species jam together (delta >= 0.41, or X_S
// above X_S*), n_S is high already at the first transition or rises from it on, gradually, as
// the jammed packing is compressed: its later n_S peaks are rearrangements, not a transition.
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
  /// not beyond half-way to the candidate peak), of which n_L and n_S are taken as medians,
  /// so that the few mid-jump frames at phi_J1 do not count.
  double first_probe = 0.01;
  /// At most this share of the rise of n_S that follows the first transition (from just
  /// above it to the top of the branch) may have happened half-way from the first transition
  /// to the n_S peak: the small particles stay rattlers while the large particles alone carry
  /// the packing, unlike a gradual filling in from the first transition on.
  double max_rise_before = 0.25;
  /// The n_S peak must carry at least this share of that rise, n_S rising across the peak
  /// from half-way (phi_S - g/2, g = phi_S - phi_J1) to phi_S + g/2, each level the median of
  /// the three nearest frames: a jump of the small particles into the network, not one step
  /// of a gradual filling in or a blip before the real rise. The span scales with g since a
  /// rise made of many rearrangements is broad and its derivative ragged (the peak's own
  /// half-widths lie inside it).
  double min_rise_share = 0.5;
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
  double rise_after_first = 0.0;   ///< n_S at the top of the branch minus n_s_at_first
  double rise_before_share = 0.0;  ///< share of that rise reached half-way to the peak (0 if no later rise)
  double rise = 0.0;               ///< n_S at phi_S + g/2 minus at phi_S - g/2 (min_rise_share)
  double rise_share = 0.0;         ///< rise / rise_after_first (0 if there is no later rise)
  bool significant = false, resolved = false, small_rattlers_at_first = false;
  bool rattlers_half_way = false, carries_rise = false;
  bool accepted() const {
    return significant && resolved && small_rattlers_at_first && rattlers_half_way && carries_rise;
  }
};

/// The criterion's outcome.
struct SecondTransitionCheck {
  /// The candidate the verdict is about: the accepted peak of largest prominence if any, else
  /// the one that came closest (resolved from the first, the most tests passed, the largest
  /// significance);
  /// absent when dn_S/dphi has no local maximum above phi_J1.
  std::optional<SecondTransitionCandidate> candidate;
  std::vector<SecondTransitionCandidate> candidates;  ///< every candidate judged, ascending phi
  bool found = false;   ///< candidate is accepted: a second transition
  std::string verdict;  ///< the outcome and the rule, in words
};

/// Judges the candidates. Throws std::invalid_argument for bad options or mismatched lengths.
SecondTransitionCheck judge_second_transition(const SecondTransitionInput& in,
                                              const SecondTransitionOptions& options = {});

}  // namespace jamlines::analysis
