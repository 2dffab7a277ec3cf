// trajectory_reader: the interface every reader (H5MD, LAMMPS dump, MercuryDPM .data) implements.
#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "formats/snapshot.hpp"

namespace jamlines {

/// Options of the readers of foreign dumps, validated once by open_any().
struct ReadOptions {
  /// LAMMPS: atom type -> species, for dumps whose radius column is absent or has more
  /// than two values. Empty: species from the radius (two distinct radii; larger = Large).
  std::map<int, Species> type_species;
  /// LAMMPS: atom type -> radius, used when the dump has no radius/diameter column.
  std::map<int, double> type_radius;
  /// Time step (dimensionless, units of t_u) for dumps that store the step but no time
  /// (LAMMPS without ITEM: TIME): time = step * dt. 0 = unknown (time 0, with a warning).
  double dt = 0.0;
};

/// A sequence of frames of one run. Frames are read on demand (read_frame) so that long
/// runs need not fit in memory. Not thread-safe: read frames from one thread.
class TrajectoryReader {
 public:
  virtual ~TrajectoryReader() = default;
  virtual const RunInfo& info() const = 0;
  virtual std::size_t frame_count() const = 0;
  /// Frame k in [0, frame_count()); throws FormatError naming file and frame on bad data,
  /// std::out_of_range for k >= frame_count().
  virtual Frame read_frame(std::size_t k) = 0;
  /// Non-fatal problems found while opening (e.g. "truncated last frame ignored").
  const std::vector<std::string>& warnings() const { return warnings_; }

 protected:
  std::vector<std::string> warnings_;
};

/// Opens `path` with the reader its content calls for (HDF5 signature -> H5MD; "ITEM:
/// TIMESTEP" -> LAMMPS dump; a MercuryDPM header line -> .data), never by its name.
/// Throws FormatError for a missing, empty or unrecognised file, or a directory.
std::unique_ptr<TrajectoryReader> open_any(const std::string& path, const ReadOptions& options = {});

}  // namespace jamlines
