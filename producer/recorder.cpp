// recorder: see recorder.hpp.
#include "producer/recorder.hpp"

#include "producer/run_setup.hpp"

namespace jamlines::producer {

Recorder Recorder::create(const std::string& output, const RunInfo& info, H5mdWriterOptions room, bool overwrite) {
  room.overwrite = overwrite;
  return Recorder(std::make_unique<H5mdWriter>(output, info, room));
}

Recorder Recorder::reopen(const std::string& output, Checkpoint& c, const H5mdWriterOptions& room) {
  Recorder r(reopen_output(output, c, room));
  r.last_frame_step_ = c.last_frame_step;
  r.trace_since_frame_ = std::move(c.trace_since_frame);
  return r;
}

void Recorder::trace(std::int64_t step, double time, const std::map<std::string, double>& values) {
  writer_->append_trace(step, time, values);
  trace_since_frame_.push_back({step, time, values});
}

void Recorder::frame(const Frame& f) {
  writer_->append(f);
  last_frame_step_ = f.step;
  trace_since_frame_.clear();
}

void Recorder::store(Checkpoint& c) {
  writer_->flush();
  c.frames_written = writer_->frames_written();
  c.last_frame_step = last_frame_step_;
  c.trace_since_frame = trace_since_frame_;
}

}  // namespace jamlines::producer
