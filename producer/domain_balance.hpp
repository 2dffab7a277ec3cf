// domain_balance: the split of the particles between the thread domains, from the
// threads' measured busy time, so that a slower CPU gets a smaller domain.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace jamlines::producer {

/// The cores of a shared or virtual machine may run at unequal speeds for minutes at a
/// time, and with equal domains a 2-thread step runs at the slower one's pace. This
/// balancer sets the domains' shares of the particles (NeighborList::set_shares) from the
/// busy time each thread spent in the
/// steps since the last list build (drift, ghost slots, forces and kick; not the waits):
/// thread t did share a_t of the particles at speed a_t / T_t, and the shares that would
/// have finished together are proportional to those speeds. The new shares move half way
/// there (the timings are noisy), each between kMinShare and kMaxShare of an equal share.
/// The split changes no result: every force and sum is added in the same order for every
/// split of the same particle order (neighbor_list.hpp), so the timing decides only which
/// thread does which part of the work.
class DomainBalancer {
 public:
  static constexpr double kMinShare = 0.5, kMaxShare = 1.5;  // of 1 / domains
  static constexpr double kGain = 0.5;
  static constexpr int kMinSteps = 16;  // fewer timed steps since the last build: no change
  /// Shares that would move by less than this stay (units of a whole, 1): with the gain,
  /// an imbalance below ~3 % of the step is left alone. The timings of ~100-200 steps
  /// between builds scatter by a few per cent, and with a dead band of 0.004 the shares
  /// chased that noise (0.48-0.52 on equal CPUs), which cost 1-3 % of a 2-thread run
  /// (bench/producer/balance_ab.sh).
  static constexpr double kDeadband = 0.015;

  explicit DomainBalancer(std::size_t domains = 1);
  /// Thread t's busy seconds in one step (every thread of the step calls it once, for its
  /// own t; different threads may call at once).
  void record(std::size_t t, double seconds) { busy_[t].seconds += seconds; }
  /// One more timed step (after all threads recorded theirs).
  void count_step() { ++steps_; }
  /// The shares for the next build, given those of the last (sum 1); clears the timings.
  /// Unchanged when too few steps were timed or a thread recorded no time.
  std::vector<double> next_shares(const std::vector<double>& shares);
  /// Shares changed so far (diagnostics and tests).
  std::int64_t changes() const { return changes_; }

 private:
  struct alignas(64) Busy {  // one cache line per thread
    double seconds = 0.0;
  };
  std::vector<Busy> busy_;
  int steps_ = 0;
  std::int64_t changes_ = 0;
};

}  // namespace jamlines::producer
