// signal_guard: SIGINT and SIGTERM caught as a flag for the lifetime of a run, so that
// the driver can write its checkpoint and stop between two steps or states.
#pragma once

#include <csignal>

namespace jamlines::producer {

class SignalGuard {
 public:
  SignalGuard();   ///< installs the handlers and clears the flag
  ~SignalGuard();  ///< restores the handlers that were there before
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;
  /// The signal caught since construction (0: none).
  static int caught();

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

}  // namespace jamlines::producer
