// lammps_dump: reader of LAMMPS text dumps (`dump custom`) as a TrajectoryReader.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "formats/trajectory_reader.hpp"

namespace jamlines {

/// Reads a LAMMPS text dump of orthogonal periodic boxes, one frame at a time.
///
/// Layout of a frame (LAMMPS's own order; items before ATOMS may come in any order):
///   ITEM: UNITS (optional)  ITEM: TIME (optional, `dump_modify time yes`)
///   ITEM: TIMESTEP          ITEM: NUMBER OF ATOMS
///   ITEM: BOX BOUNDS pp pp pp  (three "lo hi" lines)
///   ITEM: ATOMS <columns>   (NUMBER OF ATOMS lines)
///
/// Choices (what the dump does not say, jamlines decides here):
/// - Box: every axis must be periodic ("pp"); "ff", "fm", "ss", ... and triclinic bounds
///   ("xy xz yz") are rejected. A header without flags (very old LAMMPS) is taken as
///   periodic, with a warning. The origin is shifted to 0: Box is [0, hi - lo).
/// - Positions: x y z, or xu yu zu (unwrapped), or xs ys zs / xsu ysu zsu (scaled by the
///   edges), in that order of preference; all are shifted and wrapped into [0, L).
///   ix iy iz and every other extra column are ignored.
/// - Particles are ordered by atom id (particle i has the i-th smallest id); a frame may
///   list atoms in any order; the set of ids must be the same in every frame; duplicate
///   ids are an error. An `id` column is required (it is what matches atoms across frames).
/// - Radius: `radius`, else `diameter` / 2, else ReadOptions::type_radius[type]. It is
///   time-independent in RunInfo, so a radius that changes between frames is an error.
/// - Species: ReadOptions::type_species[type] when given (every type present must be
///   mapped), else from the radius (species_from_radius: two radii, larger = Large).
/// - Time: ITEM: TIME when present; else step * ReadOptions::dt when dt > 0; else 0 for
///   every frame, with a warning that the time is unknown. Lengths and velocities keep
///   the dump's units (RunInfo documents that foreign dumps keep their length unit).
/// - Velocities: vx vy vz when all three are present; else Frame::velocity is empty.
/// - RunInfo::parameters holds "lammps_units" when the dump has ITEM: UNITS, and "dt"
///   when ReadOptions::dt was given; a dump stores nothing else.
///
/// On construction the file is indexed in one pass (each frame's byte offset; frames are
/// not kept in memory) and frame 0 is parsed for RunInfo. A truncated last frame (fewer
/// atom lines than NUMBER OF ATOMS, a cut line, a cut header) is dropped with a warning
/// naming file and frame; the complete frames stay readable. Everything else that is
/// wrong (N that changes, wrong column count, a non-number, NaN/inf, an empty file, a
/// directory) throws FormatError naming file, frame and line.
class LammpsDumpReader : public TrajectoryReader {
 public:
  explicit LammpsDumpReader(const std::string& path, const ReadOptions& options = {});

  const RunInfo& info() const override { return info_; }
  std::size_t frame_count() const override { return index_.size(); }
  Frame read_frame(std::size_t k) override;

  /// Atom id of each particle (sorted ascending).
  const std::vector<std::int64_t>& atom_ids() const { return ids_; }
  /// LAMMPS atom type of each particle (empty when the dump has no type column).
  const std::vector<int>& atom_types() const { return types_; }
  /// Step of frame k from the index, without parsing the frame.
  std::int64_t step(std::size_t k) const { return index_.at(k).step; }

  /// True when the first line of `head` (the start of a file) opens a LAMMPS dump frame.
  static bool looks_like(std::string_view head);

 private:
  struct FrameIndex {
    std::uint64_t offset = 0, size = 0;  ///< byte range of the frame in the file
    std::int64_t first_line = 0;         ///< 1-based line number of its first line
    std::int64_t step = 0;
  };
  struct Parsed;
  void build_index();
  void parse(std::size_t k, Parsed& out);
  void init_run_info(const Parsed& frame0);

  std::string path_;
  ReadOptions options_;
  RunInfo info_;
  std::vector<FrameIndex> index_;
  std::vector<std::int64_t> ids_;
  std::vector<int> types_;
  std::string buffer_;  ///< text of the frame being parsed, reused between frames
};

}  // namespace jamlines
