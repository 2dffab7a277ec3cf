// observables: energies and pressures of one written state.
#include "producer/observables.hpp"

#include <cmath>
#include <numbers>
#include <vector>

#include "producer/periodic.hpp"

namespace jamlines::producer {

namespace {
struct Sums {
  double solid = 0.0, ekin = 0.0, epot = 0.0, virial = 0.0, virial_damp = 0.0;
  std::size_t contacts = 0;
};
}  // namespace

Observables compute_observables(const Box& box, const std::vector<Vec3>& position, const std::vector<Vec3>& velocity,
                                const std::vector<double>& radius, const std::vector<double>& mass,
                                const NeighborList& list, const ContactModel::Params& model, double strain_rate,
                                int chunks) {
  const std::size_t n = position.size();
  const auto nch = static_cast<std::size_t>(chunks < 1 ? 1 : chunks);
  std::vector<Sums> part(nch);
  const MinimumImage mi(box);
#pragma omp parallel for num_threads(static_cast<int>(nch)) schedule(static, 1)
  for (std::size_t c = 0; c < nch; ++c) {
    Sums s;
    for (std::size_t i = c * n / nch; i < (c + 1) * n / nch; ++i) {
      const double r = radius[i];
      s.solid += (4.0 / 3.0) * std::numbers::pi * r * r * r;
      const Vec3& v = velocity[i];
      s.ekin += 0.5 * mass[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      const std::uint32_t* nb = list.neighbors(i);
      const Vec3& xi = position[i];
      for (std::uint32_t k = 0; k < list.count(i); ++k) {
        const std::size_t j = nb[k];
        const Vec3& xj = position[j];
        const double lx = mi.x(xi[0] - xj[0]), ly = mi.y(xi[1] - xj[1]), lz = mi.z(xi[2] - xj[2]);
        const double dist = std::sqrt(lx * lx + ly * ly + lz * lz);
        const double alpha = r + radius[j] - dist;
        if (!(alpha > 0.0)) continue;
        ++s.contacts;
        s.epot += 0.5 * model.kappa_n * alpha * alpha;
        s.virial += model.kappa_n * alpha * dist;  // f . l = kappa alpha |l| for a central force
        if (dist > 0.0) {
          const Vec3& vj = velocity[j];
          const double vn = ((v[0] - vj[0]) * lx + (v[1] - vj[1]) * ly + (v[2] - vj[2]) * lz) / dist;
          s.virial_damp += model.gamma_n * (-vn - strain_rate * dist) * dist;
        }
      }
    }
    part[c] = s;
  }
  Sums t;
  for (const Sums& s : part) {  // chunk order: reproducible
    t.solid += s.solid, t.ekin += s.ekin, t.epot += s.epot;
    t.virial += s.virial, t.virial_damp += s.virial_damp, t.contacts += s.contacts;
  }
  Observables o;
  const double vol = box.volume();
  o.volume_fraction = t.solid / vol;
  o.kinetic_energy = t.ekin;
  o.potential_energy = t.epot;
  o.pressure = t.virial / (3.0 * vol);
  o.pressure_damping = t.virial_damp / (3.0 * vol);
  o.contacts = t.contacts;
  return o;
}

}  // namespace jamlines::producer
