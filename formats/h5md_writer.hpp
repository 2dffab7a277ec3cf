// h5md_writer: writes a run as H5MD 1.1 (schema in formats/SCHEMA.md), frame by frame,
// into storage allocated up front, so that a SIGKILL at any moment leaves a file that
// every HDF5 tool reads (SCHEMA.md, "Crash safety").
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "formats/snapshot.hpp"

namespace jamlines {

struct H5mdWriterOptions {
  bool overwrite = false;  ///< replace an existing file (else FormatError)
  std::string author = "jamlines";
  bool write_velocities = true;
  /// Frames and trace samples the file has room for (the protocol's counts, or upper
  /// bounds of them). 0: a small room. Going beyond it rewrites the file with twice the
  /// room (crash-safe, but a copy of everything written so far).
  std::size_t frame_capacity = 0;
  std::size_t trace_capacity = 0;
  /// Observables and trace columns created with the file; a name first seen later is
  /// added by a rewrite of the file, as for more room.
  std::vector<std::string> observables;
  std::vector<std::string> trace_columns;
};

/// Creates the file (complete before it appears under its name), then appends one frame
/// per append(). Every append() ends with a flush that publishes the frame; a writer
/// killed at any moment leaves a file whose complete frames all read back.
class H5mdWriter {
 public:
  H5mdWriter(const std::string& path, const RunInfo& info, const H5mdWriterOptions& options = {});
  /// Re-opens an existing jamlines file for appending (used by --resume): frames beyond
  /// `keep_frames` and trace samples after the last kept frame are dropped, so that the
  /// file ends exactly where the checkpoint was. `room` gives capacities and column names
  /// the file must have at least (its other fields are ignored).
  static std::unique_ptr<H5mdWriter> reopen(const std::string& path, std::size_t keep_frames,
                                            const H5mdWriterOptions& room = {});
  ~H5mdWriter();
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  /// Appends a snapshot (positions, velocities, box, phase, its observables) and flushes.
  void append(const Frame& frame);
  /// Appends one sample of the fine time series /jamlines/trace/<name> (phi, E_kin,
  /// E_pot, P for the protocol figure), independent of the snapshot frames; written with
  /// the next append() or flush().
  void append_trace(std::int64_t step, double time, const std::map<std::string, double>& values);
  void flush();
  std::size_t frames_written() const;
  const std::string& path() const;

  struct Impl;  ///< opaque (public so that the writer's file-local helpers can name it)

 private:
  explicit H5mdWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace jamlines
