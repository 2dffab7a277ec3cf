// second_transition: the criterion for a second jamming transition (Sec. III, Fig. 4(a), Fig. 5's
// solid symbols). A second transition is small particles jamming onto a structure that the
// large particles already carry: at the first transition (the n_L peak) most small particles
// are still rattlers, they stay rattlers while the large particles alone carry the packing
// (n_S rises far more slowly just above the first transition than at the second), and a later
// n_S peak, resolved from the first, carries most of the rise of n_S that follows, a rise
// standing out from the noise. Where both species jam together (delta >= 0.41, or X_S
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
  /// Just above the first transition the small particles may join (n_S rise per unit phi) at
  /// most this fraction of their rate at the n_S peak: they stay rattlers while the large
  /// particles alone carry the packing, unlike a filling in that starts at the first
  /// transition (delta >= 0.41). Both rates are over first_probe: just above the first, the
  /// change between the medians of n_S over (phi_J1, phi_J1 + p] and (phi_J1 + p, phi_J1 + 2p]
  /// (p shrunk to a quarter of the gap if that is less); at the peak, n_S at phi_S + p minus at
  /// phi_S - p (3-frame medians), so that neither rests on one ragged derivative value.
  double max_rate_ratio = 0.25;
  /// The n_S peak must carry at least this share of the rise of n_S after the first
  /// transition (from just above it to the top of the branch): n_S at phi_S + rise_window
  /// minus at phi_S - rise_window (not below half-way from phi_J1 to phi_S), 3-frame medians,
  /// and the peak must be the steepest point of n_S in that span (to within its noise): a jump of the small
  /// particles into the network, not one step of a gradual filling in, a blip before the real
  /// rise, or a noise maximum beside the real peak.
  double min_rise_share = 0.5;
  /// Half the span of that rise: a fixed span, not the peak's own width, since a rise made of
  /// many rearrangements is broad and its derivative ragged (the peak's half-widths lie inside
  /// it).
  double rise_window = 0.03;
  /// The top of the branch for that rise: the median of n_S over phi >= phi_max - this.
  double top_probe = 0.005;
  void validate() const;  ///< throws std::invalid_argument naming the field
};

/// The branch (phi ascending) and the peaks the criterion judges.
struct SecondTransitionInput {
  std::span<const double> phi, n_l, n_s;  ///< volume fraction; non-rattler fractions
  std::span<const double> dn_s;           ///< dn_S/dphi on phi
  DerivativePeak first;                   ///< the n_L peak (the first transition)
  /// Local maxima of dn_S/dphi above the first transition, geometry and noise set.
  std::vector<DerivativePeak> candidates;
  /// The rise a peak carries (min_rise_share) must be at least this many standard deviations
  /// of its noise (from the noise of n_S around the peak): the small particles' rise is broad
  /// and ragged, so the derivative peak's own significance says little about it.
  double significance = 5.0;
};

/// One candidate n_S peak against each test of the criterion: (1) significant, (2) resolved,
/// (3) small_rattlers_at_first, (4) joins_late, (5) carries_rise.
struct SecondTransitionCandidate {
  DerivativePeak peak;
  double separation_ratio = 0.0;   ///< (phi_S - phi_J1) / (right half-width L + left half-width S); 0 if a width is absent
  double n_l_at_first = 0.0;       ///< median n_L just above the first transition
  double n_s_at_first = 0.0;       ///< median n_S there
  double small_ratio_at_first = 0.0;  ///< n_s_at_first / n_l_at_first
  double rate_first = 0.0;         ///< rise of n_S per unit phi just above the first transition
  double rate_peak = 0.0;          ///< ... and across the peak (SecondTransitionOptions::max_rate_ratio)
  double rate_ratio = 0.0;         ///< rate_first / rate_peak (infinite when rate_peak <= 0)
  double rise_after_first = 0.0;   ///< n_S at the top of the branch minus n_s_at_first
  double rise = 0.0;               ///< n_S across phi_S +- rise_window (min_rise_share)
  bool steepest = false;           ///< no dn_S/dphi in that span exceeds the peak's by more than its noise
  double rise_significance = 0.0;  ///< rise / its standard deviation
  double rise_share = 0.0;         ///< rise / rise_after_first (0 if there is no later rise)
  bool significant = false, resolved = false, small_rattlers_at_first = false;
  bool joins_late = false, carries_rise = false;
  bool accepted() const { return significant && resolved && small_rattlers_at_first && joins_late && carries_rise; }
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
