// progress: the progress line on stderr, redrawn in place on a terminal and appended
// (30x less often) to a log, shared by both protocol drivers.
#pragma once

#include <chrono>
#include <string>

namespace jamlines::producer {

class ProgressLine {
 public:
  using clock = std::chrono::steady_clock;
  /// `interval`: wall-clock seconds between lines on a terminal; `quiet`: no lines.
  ProgressLine(bool quiet, double interval);
  /// Seconds since the last line (or the construction) when a line is due, always when
  /// `last`; negative when none is (or quiet).
  double due(bool last) const;
  /// Shows `line` and starts the next interval.
  void show(const std::string& line);
  /// Ends an open terminal line, before other output on stderr.
  void end();

 private:
  bool quiet_, tty_, open_ = false;
  double interval_;
  clock::time_point last_ = clock::now();
};

}  // namespace jamlines::producer
