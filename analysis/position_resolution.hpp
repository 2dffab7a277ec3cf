// position_resolution: whether the coordinates a run was written with are fine enough for
// its overlaps. A text dump with LAMMPS's default %g keeps 6 significant digits; near
// jamming the overlaps are a small fraction of a diameter, and rounding the positions moves
// contacts in and out (n_S, Z~ change in the third digit).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "analysis/series.hpp"

namespace jamlines::analysis {

/// Rounding of a coordinate by a step q moves an overlap by about q / sqrt(6) (two
/// positions, each off by up to q / 2, uniform): above 1 % of the mean overlap, q is not
/// small against it.
inline constexpr double kResolutionLimit = 0.01;

struct ResolutionCheck {
  double resolution = 0.0;           ///< coarsest over the frames, units of 2 r_L; 0 = exact
  double worst_ratio = 0.0;          ///< largest resolution / mean overlap (over frames and contact types)
  std::optional<std::size_t> worst;  ///< index into the rows of that ratio
  std::size_t frames_over = 0;       ///< frames whose ratio exceeds kResolutionLimit
  bool too_coarse() const { return frames_over > 0; }
};

/// Compares each row's position_resolution with its smallest mean overlap alpha_LL/LS/SS.
ResolutionCheck check_resolution(const std::vector<SnapshotRow>& rows);

/// One line for the series header: the resolution and its ratio to the overlaps.
std::string resolution_note(const ResolutionCheck& c);
/// The warning when too_coarse(): how many frames, the worst, and what to write instead.
std::string resolution_warning(const ResolutionCheck& c, const std::vector<SnapshotRow>& rows);

}  // namespace jamlines::analysis
