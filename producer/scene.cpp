// scene: counts from N_S / N_L = X_S / ((1 - X_S) delta^3) and N_L + N_S = N (docs/conventions.md §1).
#include "producer/scene.hpp"

#include <cmath>
#include <fmt/core.h>
#include <numbers>
#include <stdexcept>

namespace jamlines::producer {

void SceneParams::validate() const {
  if (n < 2) throw std::invalid_argument(fmt::format("--n must be >= 2, got {}", n));
  if (!(delta > 0.0 && delta <= 1.0)) throw std::invalid_argument(fmt::format("--delta must be in (0, 1], got {}", delta));
  if (!(x_s >= 0.0 && x_s <= 1.0)) throw std::invalid_argument(fmt::format("--xs must be in [0, 1], got {}", x_s));
}

Scene make_scene(const SceneParams& p) {

  Scene s;
  s.delta = p.delta;
  s.r_small = 0.5 * p.delta;
  s.m_large = std::numbers::pi / 6.0;
  s.m_small = s.m_large * p.delta * p.delta * p.delta;
  const double d3 = p.delta * p.delta * p.delta;
  // Number fraction of large particles: N_L / N = (1 - X_S) d^3 / ((1 - X_S) d^3 + X_S).
  const double f_large = (1.0 - p.x_s) * d3 / ((1.0 - p.x_s) * d3 + p.x_s);
  s.n_large = static_cast<std::int64_t>(std::llround(f_large * static_cast<double>(p.n)));
  s.n_small = p.n - s.n_large;
  s.x_s = static_cast<double>(s.n_small) * d3 / (static_cast<double>(s.n_large) + static_cast<double>(s.n_small) * d3);
  if (p.delta < 0.15)
    s.warnings.push_back(fmt::format("delta = {} < 0.15: the time step shrinks as delta^(3/2)", p.delta));
  if (std::abs(s.x_s - p.x_s) > 1e-3)
    s.warnings.push_back(fmt::format("X_S = {} requested, {:.6f} realised with N_L = {}, N_S = {}", p.x_s, s.x_s,
                                     s.n_large, s.n_small));
  return s;
}

}  // namespace jamlines::producer
