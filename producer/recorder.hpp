// recorder: a run's output file with the bookkeeping a resume needs (the last frame's step
// and the trace samples after it), shared by both protocol drivers.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "formats/h5md_writer.hpp"
#include "formats/snapshot.hpp"
#include "producer/checkpoint.hpp"

namespace jamlines::producer {

class Recorder {
 public:
  /// A new file `output` (overwritten when `overwrite`) with room `room`.
  static Recorder create(const std::string& output, const RunInfo& info, H5mdWriterOptions room, bool overwrite);
  /// The file as checkpoint `c` left it (reopen_output()); takes c's trace samples.
  static Recorder reopen(const std::string& output, Checkpoint& c, const H5mdWriterOptions& room);

  /// Appends a trace sample, kept until the next frame: the writer keeps on reopen only
  /// the samples up to the last frame.
  void trace(std::int64_t step, double time, const std::map<std::string, double>& values);
  void frame(const Frame& f);
  void flush() { writer_->flush(); }
  std::size_t frames_written() const { return writer_->frames_written(); }
  /// Flushes and puts the output bookkeeping into `c` (frames written, last frame, samples since).
  void store(Checkpoint& c);
  /// Flushes and closes the file.
  void close() { writer_.reset(); }

 private:
  explicit Recorder(std::unique_ptr<H5mdWriter> w) : writer_(std::move(w)) {}
  std::unique_ptr<H5mdWriter> writer_;
  std::int64_t last_frame_step_ = -1;
  std::vector<TraceSample> trace_since_frame_;
};

}  // namespace jamlines::producer
