// mercury_data: reader of MercuryDPM .data files (3D xballs format) as a TrajectoryReader.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "formats/trajectory_reader.hpp"

namespace jamlines {

/// Reads a 3D MercuryDPM .data file (DPMBase::outputXBallsData), one frame at a time.
///
/// Layout of a frame: one header line `N t xmin ymin zmin xmax ymax zmax`, then N lines
/// of 14 columns `x y z vx vy vz r ax ay az wx wy wz info` (position, velocity, radius,
/// three orientation angles, three angular velocities, an info value).
///
/// Choices (what the file does not say, jamlines decides here):
/// - Box: the file does not record boundary conditions; the domain [min, max] is assumed
///   periodic on every axis. The origin is shifted to 0 (Box is [0, max - min)) and
///   positions are wrapped into it.
/// - Only the 3D format: a header with another number of fields (the 2D variant has 6)
///   is rejected. Angles, angular velocities and info are read past, not used.
/// - Particles keep the file's line order (the format has no ids), which must be the same
///   in every frame: a radius that changes between frames is an error.
/// - Species from the radius (species_from_radius: two radii, larger = Large; one radius:
///   all Large; more than two: error). ReadOptions::type_species/type_radius do not apply
///   (no type column; a warning says so when they are given).
/// - Time: the header's t. Step: round(t / ReadOptions::dt) when dt > 0, else the frame
///   index (the file stores no step). Lengths and velocities keep the file's units.
///
/// On construction the file is indexed in one pass (frame byte offsets; frames are not
/// kept in memory) and frame 0 is parsed for RunInfo. A truncated last frame is dropped
/// with a warning naming file and frame; anything else that is wrong (N that changes, a
/// wrong number of fields, a non-number, NaN/inf, an empty file, a directory) throws
/// FormatError naming file, frame and line.
class MercuryDataReader : public TrajectoryReader {
 public:
  explicit MercuryDataReader(const std::string& path, const ReadOptions& options = {});

  const RunInfo& info() const override { return info_; }
  std::size_t frame_count() const override { return index_.size(); }
  Frame read_frame(std::size_t k) override;

  /// True when the first line of `head` is a 3D header: 8 numbers, the first an integer.
  static bool looks_like(std::string_view head);
  /// True when the first line of `head` looks like a 2D header (6 numbers, integer
  /// first): used to say why such a file is not read.
  static bool looks_like_2d(std::string_view head);

  static constexpr std::size_t kHeaderFields = 8;
  static constexpr std::size_t kParticleFields = 14;

 private:
  struct FrameIndex {
    std::uint64_t offset = 0, size = 0;  ///< byte range of the frame in the file
    std::int64_t first_line = 0;         ///< 1-based line number of its header
    std::uint64_t body = 0;              ///< byte offset of its first particle line
  };
  struct Parsed {
    double time = 0.0;
    double position_resolution = 0.0;  ///< from the digits written (text::DecimalResolution)
    Box box;
    std::vector<double> radius;
    std::vector<Vec3> position, velocity;
  };
  void build_index();
  void refuse_swallowed_header(const FrameIndex& fi, std::int64_t k, std::int64_t n) const;
  void refuse_garbage(const FrameIndex& fi, std::int64_t k, std::uint64_t end) const;
  void parse(std::size_t k, Parsed& out);

  std::string path_;
  ReadOptions options_;
  RunInfo info_;
  std::vector<FrameIndex> index_;
  std::string buffer_;  ///< text of the frame being parsed, reused between frames
};

}  // namespace jamlines
