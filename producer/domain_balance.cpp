// domain_balance: the thread domains' shares from their busy time (see domain_balance.hpp).
#include "producer/domain_balance.hpp"

#include <algorithm>
#include <cmath>

namespace jamlines::producer {

DomainBalancer::DomainBalancer(std::size_t domains) : busy_(std::max<std::size_t>(1, domains)) {}

std::vector<double> DomainBalancer::next_shares(const std::vector<double>& shares) {
  const std::size_t nd = busy_.size();
  std::vector<double> out = shares;
  bool timed = steps_ >= kMinSteps && shares.size() == nd && nd > 1;
  for (std::size_t t = 0; timed && t < nd; ++t) timed = busy_[t].seconds > 0.0 && shares[t] > 0.0;
  if (timed) {
    // Speeds a_t / T_t; the balanced shares are proportional to them.
    double total = 0.0;
    std::vector<double> target(nd);
    for (std::size_t t = 0; t < nd; ++t) total += target[t] = shares[t] / busy_[t].seconds;
    const double equal = 1.0 / static_cast<double>(nd);
    double moved = 0.0, sum = 0.0;
    for (std::size_t t = 0; t < nd; ++t) {
      const double want = shares[t] + kGain * (target[t] / total - shares[t]);
      out[t] = std::clamp(want, kMinShare * equal, kMaxShare * equal);
      moved = std::max(moved, std::abs(out[t] - shares[t]));
      sum += out[t];
    }
    if (moved < kDeadband) {
      out = shares;
    } else {
      for (double& w : out) w /= sum;
      ++changes_;
    }
  }
  for (Busy& b : busy_) b.seconds = 0.0;
  steps_ = 0;
  return out;
}

}  // namespace jamlines::producer
