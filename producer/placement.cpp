// placement: random start and the generator's state as text.
#include "producer/placement.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>
#include <fmt/core.h>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "producer/morton.hpp"

namespace jamlines::producer {

std::string Random::state() const {
  std::ostringstream os;
  os << engine_;
  return os.str();
}

void Random::set_state(const std::string& s) {
  std::istringstream is(s);
  std::mt19937_64 e;
  is >> e;
  if (!is) throw std::invalid_argument("malformed random generator state");
  engine_ = e;
}

void sort_spatially(Particles& p, double edge) {
  const std::size_t n = p.size();
  std::vector<std::pair<std::uint64_t, std::uint32_t>> key(n);
  for (std::size_t i = 0; i < n; ++i) key[i] = {morton_key(p.x[i], p.y[i], p.z[i], edge, edge, edge), static_cast<std::uint32_t>(i)};
  // Within a species only: radii and masses stay where they are, positions move.
  std::sort(key.begin(), key.begin() + static_cast<std::ptrdiff_t>(p.n_large));
  std::sort(key.begin() + static_cast<std::ptrdiff_t>(p.n_large), key.end());
  const std::vector<double> x = p.x, y = p.y, z = p.z;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t k = key[i].second;
    p.x[i] = x[k], p.y[i] = y[k], p.z[i] = z[k];
  }
}

Box place_randomly(Particles& p, const PlacementParams& params, Random& rng) {
  // The options are checked where they enter (run_setup.cpp).
  double solid = 0.0;
  for (double r : p.radius) solid += (4.0 / 3.0) * std::numbers::pi * r * r * r;
  const Box box = Box::cubic(std::cbrt(solid / params.phi_ini));
  const double l = box.edge(0);
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    p.x[i] = rng.uniform() * l;
    p.y[i] = rng.uniform() * l;
    p.z[i] = rng.uniform() * l;
  }
  sort_spatially(p, l);
  double px = 0.0, py = 0.0, pz = 0.0, m = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    p.vx[i] = params.v_ini * (2.0 * rng.uniform() - 1.0);
    p.vy[i] = params.v_ini * (2.0 * rng.uniform() - 1.0);
    p.vz[i] = params.v_ini * (2.0 * rng.uniform() - 1.0);
    px += p.mass[i] * p.vx[i], py += p.mass[i] * p.vy[i], pz += p.mass[i] * p.vz[i];
    m += p.mass[i];
  }
  for (std::size_t i = 0; i < n; ++i) p.vx[i] -= px / m, p.vy[i] -= py / m, p.vz[i] -= pz / m;
  return box;
}

}  // namespace jamlines::producer
