// quasistatic: the state schedule and its options.
#include "producer/quasistatic.hpp"

#include <cmath>
#include <fmt/core.h>
#include <stdexcept>

namespace jamlines::producer {

void QuasistaticOptions::validate() const {
  fire.validate();
  if (!(refine_phi_j == 0.0 || (refine_phi_j > 0.0 && refine_phi_j < 0.1)))
    throw std::invalid_argument(fmt::format("--refine-phi-j must be 0 (off) or in (0, 0.1), got {}", refine_phi_j));
}

std::vector<QuasistaticState> quasistatic_states(const Protocol& protocol) {
  const ProtocolParams& p = protocol.params();
  std::vector<QuasistaticState> s;
  s.push_back({Phase::Initial, p.phi_ini, false, true});
  s.push_back({Phase::Initial, p.phi_ini, true, true});
  const auto steps = static_cast<int>(std::ceil((p.phi0 - p.phi_ini) / QuasistaticOptions::kCompressionStep - 1e-9));
  for (int j = 1; j <= steps; ++j) {
    const double phi = j == steps ? p.phi0 : p.phi_ini + (p.phi0 - p.phi_ini) * j / steps;
    s.push_back({Phase::Compression, phi, true, j == steps});
  }
  s.push_back({Phase::Relaxation, p.phi0, true, true});
  const std::int64_t k_max = protocol.frame_targets();
  for (std::int64_t k = 1; k <= k_max; ++k)
    s.push_back({Phase::Loading, p.phi0 + static_cast<double>(k) * p.dphi, true, true});
  s.push_back({Phase::Loading, p.phimax, true, true});
  for (std::int64_t k = 1; k <= k_max; ++k)
    s.push_back({Phase::Unloading, p.phimax - static_cast<double>(k) * p.dphi, true, true});
  s.push_back({Phase::Unloading, p.phi0, true, true});
  return s;
}

}  // namespace jamlines::producer
