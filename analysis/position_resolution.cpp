// position_resolution: the coordinates' rounding step against the mean overlaps.
#include "analysis/position_resolution.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace jamlines::analysis {

ResolutionCheck check_resolution(const std::vector<SnapshotRow>& rows) {
  ResolutionCheck c;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const double q = rows[r].position_resolution;
    c.resolution = std::max(c.resolution, q);
    if (!(q > 0.0)) continue;
    double ratio = 0.0;
    for (const auto& alpha : rows[r].q.alpha_mean)
      if (alpha && *alpha > 0.0) ratio = std::max(ratio, q / *alpha);
    if (ratio > kResolutionLimit) ++c.frames_over;
    if (ratio > c.worst_ratio) {
      c.worst_ratio = ratio;
      c.worst = r;
    }
  }
  return c;
}

std::string resolution_note(const ResolutionCheck& c) {
  if (!(c.resolution > 0.0)) return "coordinate resolution: exact (binary doubles)";
  std::string s = fmt::format(
      "coordinate resolution: {:.3g} (units of 2 r_L; the step of the digits written, coarsest frame)", c.resolution);
  if (c.worst_ratio > 0.0)
    s += fmt::format("; at most {:.3g} of a mean overlap ({} frame(s) above {:g})", c.worst_ratio, c.frames_over,
                     kResolutionLimit);
  return s;
}

std::string resolution_warning(const ResolutionCheck& c, const std::vector<SnapshotRow>& rows) {
  const SnapshotRow& w = rows.at(*c.worst);
  return fmt::format(
      "coordinates written with a resolution of {:.3g} (2 r_L), not small against the mean overlap on {} frame(s) "
      "(frame {}: {:.3g} of it): contacts and pressures near jamming are unreliable; write the dump with full "
      "precision (LAMMPS: dump_modify ID format float %.17g)",
      w.position_resolution, c.frames_over, w.frame, c.worst_ratio);
}

}  // namespace jamlines::analysis
