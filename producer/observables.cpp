// observables: energies and pressures of one written state (serial: a frame is rare).
#include "producer/observables.hpp"

#include <cmath>
#include <numbers>

namespace jamlines::producer {

Observables compute_observables(const Box& box, const std::vector<Vec3>& position, const std::vector<Vec3>& velocity,
                                const std::vector<double>& radius, const std::vector<double>& mass,
                                const NeighborList& list, const ContactModel::Params& model, double strain_rate) {
  Observables o;
  const std::size_t n = position.size();
  double solid = 0.0, ekin = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = radius[i];
    solid += (4.0 / 3.0) * std::numbers::pi * r * r * r;
    const Vec3& v = velocity[i];
    ekin += 0.5 * mass[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }
  const double vol = box.volume();
  o.volume_fraction = solid / vol;
  o.kinetic_energy = ekin;
  double epot = 0.0, virial = 0.0, virial_damp = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t* nb = list.neighbors(i);
    for (std::uint32_t k = 0; k < list.count(i); ++k) {
      const std::size_t j = nb[k];
      const Vec3 l = box.minimum_image(
          {position[i][0] - position[j][0], position[i][1] - position[j][1], position[i][2] - position[j][2]});
      const double dist = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
      const double alpha = radius[i] + radius[j] - dist;
      if (!(alpha > 0.0)) continue;
      ++o.contacts;
      epot += 0.5 * model.kappa_n * alpha * alpha;
      virial += model.kappa_n * alpha * dist;  // f . l = kappa alpha |l| for a central force
      if (dist > 0.0) {
        const double vn = ((velocity[i][0] - velocity[j][0]) * l[0] + (velocity[i][1] - velocity[j][1]) * l[1] +
                           (velocity[i][2] - velocity[j][2]) * l[2]) /
                          dist;
        virial_damp += model.gamma_n * (-vn - strain_rate * dist) * dist;
      }
    }
  }
  o.potential_energy = epot;
  o.pressure = virial / (3.0 * vol);
  o.pressure_damping = virial_damp / (3.0 * vol);
  return o;
}

}  // namespace jamlines::producer
