// h5md_reader: reads H5MD 1.1 files (jamlines' own, schema in formats/SCHEMA.md, and
// what other H5MD writers produce) as a TrajectoryReader.
#pragma once

#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "formats/trajectory_reader.hpp"

namespace jamlines {

/// The jamlines schema version this build writes (attribute
/// /parameters/jamlines_schema_version); readers reject any version above it.
inline constexpr int kH5mdSchemaVersion = 1;

/// Opens the file on construction (throws FormatError naming the file for anything that
/// is not a usable H5MD trajectory), reads the time-independent data into info(), and
/// reads frames on demand. Accepts: edges as [3] or [3][3], time-independent or
/// time-dependent with their own step/time; float32 data; positions outside the box
/// (wrapped); no velocity (Frame::velocity empty); no species (derived from radius);
/// the first subgroup of /particles when "all" is absent. A file left behind by a
/// killed writer is opened too: its complete frames are the ones it reports.
class H5mdReader : public TrajectoryReader {
 public:
  explicit H5mdReader(const std::string& path);
  ~H5mdReader() override;
  H5mdReader(const H5mdReader&) = delete;
  H5mdReader& operator=(const H5mdReader&) = delete;

  const RunInfo& info() const override;
  std::size_t frame_count() const override;
  Frame read_frame(std::size_t k) override;

  /// True when the file holds the fine time series /jamlines/trace/ (SCHEMA.md).
  bool has_trace() const;
  /// The fine time series: one vector per name, all of one length, plus the keys "step"
  /// and "time" (step as double). Empty map when has_trace() is false.
  std::map<std::string, std::vector<double>> read_trace();

  /// /parameters/jamlines_schema_version, or 0 for a file jamlines did not write.
  int schema_version() const;
  /// The particle group read: "all", or the first subgroup of /particles.
  const std::string& particle_group() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace jamlines
