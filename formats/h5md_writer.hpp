// h5md_writer: writes a run as H5MD 1.1 (schema in formats/SCHEMA.md), frame by frame.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "formats/snapshot.hpp"

namespace jamlines {

struct H5mdWriterOptions {
  bool overwrite = false;          ///< replace an existing file (else FormatError)
  int deflate_level = 4;           ///< 0 = no compression, 1..9 gzip level
  std::string author = "jamlines";
  bool write_velocities = true;
  /// HDF5 single-writer/multiple-reader mode (file format of HDF5 1.10): its ordered
  /// metadata writes are what make a file survive a SIGKILL of the writer, and readers
  /// may follow a running writer. false writes the oldest format (readable by HDF5 1.8)
  /// without that guarantee. See formats/SCHEMA.md, "Crash consistency".
  bool swmr = true;
};

/// Creates the file, writes /h5md, /parameters and the time-independent particle data on
/// construction, then appends one frame per append(). Every append() ends with a flush, so
/// a writer killed at any moment leaves a file whose complete frames all read back.
class H5mdWriter {
 public:
  H5mdWriter(const std::string& path, const RunInfo& info, const H5mdWriterOptions& options = {});
  /// Re-opens an existing jamlines file for appending (used by --resume); frames beyond
  /// `keep_frames` are dropped so that the file ends exactly where the checkpoint was.
  static std::unique_ptr<H5mdWriter> reopen(const std::string& path, std::size_t keep_frames);
  ~H5mdWriter();
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  /// Appends a snapshot (positions, velocities, box, phase, its observables) and flushes.
  void append(const Frame& frame);
  /// Appends one sample of the fine time series /jamlines/trace/<name> (phi, E_kin,
  /// E_pot, P for the protocol figure), independent of the snapshot frames; flushed with
  /// the next append() or flush().
  void append_trace(std::int64_t step, double time, const std::map<std::string, double>& values);
  void flush();
  std::size_t frames_written() const;
  const std::string& path() const;

 private:
  struct Impl;
  explicit H5mdWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace jamlines
