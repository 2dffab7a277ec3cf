// progress: see progress.hpp.
#include "producer/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace jamlines::producer {

ProgressLine::ProgressLine(bool quiet, double interval)
    : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0), interval_(interval) {}

double ProgressLine::due(bool last) const {
  if (quiet_) return -1.0;
  const double since = std::chrono::duration<double>(clock::now() - last_).count();
  return last || since >= (tty_ ? interval_ : 30.0 * interval_) ? since : -1.0;
}

void ProgressLine::show(const std::string& line) {
  if (tty_) {
    std::fprintf(stderr, "\r%-100s", line.c_str());
    open_ = true;
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
  last_ = clock::now();
}

void ProgressLine::end() {
  if (open_) std::fputc('\n', stderr);
  open_ = false;
}

}  // namespace jamlines::producer
