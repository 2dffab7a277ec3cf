// particles: construction of the structure-of-arrays state from a scene.
#include "producer/particles.hpp"

#include <stdexcept>

namespace jamlines::producer {

Particles Particles::custom(const std::vector<double>& radius, const std::vector<double>& mass,
                            std::size_t n_large) {
  if (radius.size() != mass.size() || n_large > radius.size())
    throw std::invalid_argument("Particles::custom: radius and mass sizes differ or n_large > n");
  Particles p;
  const std::size_t n = radius.size();
  p.n_large = n_large;
  for (auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.fx, &p.fy, &p.fz}) v->assign(n, 0.0);
  p.radius = radius;
  p.mass = mass;
  p.inv_mass.resize(n);
  p.species.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(radius[i] > 0.0 && mass[i] > 0.0)) throw std::invalid_argument("Particles::custom: radius and mass must be > 0");
    p.inv_mass[i] = 1.0 / mass[i];
    p.species[i] = i < n_large ? 0 : 1;
  }
  return p;
}

Particles Particles::of_scene(const Scene& scene) {
  const auto nl = static_cast<std::size_t>(scene.n_large);
  const auto n = static_cast<std::size_t>(scene.n());
  std::vector<double> radius(n), mass(n);
  for (std::size_t i = 0; i < n; ++i) {
    radius[i] = i < nl ? scene.r_large : scene.r_small;
    mass[i] = i < nl ? scene.m_large : scene.m_small;
  }
  return custom(radius, mass, nl);
}

Particles Particles::permuted(const std::vector<std::uint32_t>& from) const {
  Particles q;
  q.n_large = n_large;
  auto gather = [&](const auto& a, auto& b) {
    b.resize(from.size());
    for (std::size_t k = 0; k < from.size(); ++k) b[k] = a[from[k]];
  };
  gather(x, q.x), gather(y, q.y), gather(z, q.z);
  gather(vx, q.vx), gather(vy, q.vy), gather(vz, q.vz);
  gather(fx, q.fx), gather(fy, q.fy), gather(fz, q.fz);
  gather(radius, q.radius), gather(mass, q.mass), gather(inv_mass, q.inv_mass), gather(species, q.species);
  return q;
}

}  // namespace jamlines::producer
