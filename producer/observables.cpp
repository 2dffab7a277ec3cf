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

namespace {

/// One pass over the list; Pos(i, a) and Vel(i, a) give component a of particle i.
template <class Pos, class Vel>
Observables observe(const Box& box, std::size_t n, Pos pos, Vel vel, const double* radius, const double* mass,
                    const NeighborList& list, const ContactModel::Params& model, double strain_rate) {
  const MinimumImage mi(box);
  Sums t;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = radius[i];
    t.solid += (4.0 / 3.0) * std::numbers::pi * r * r * r;
    const double vx = vel(i, 0), vy = vel(i, 1), vz = vel(i, 2);
    t.ekin += 0.5 * mass[i] * (vx * vx + vy * vy + vz * vz);
    // Each pair once: the half list's row of i (partners below i, ascending).
    const std::uint32_t* nb = list.neighbors(i);
    const double xi = pos(i, 0), yi = pos(i, 1), zi = pos(i, 2);
    for (std::uint32_t k = 0; k < list.count(i); ++k) {
      const std::size_t j = nb[k];
      const double lx = mi.x(xi - pos(j, 0)), ly = mi.y(yi - pos(j, 1)), lz = mi.z(zi - pos(j, 2));
      const double d2 = lx * lx + ly * ly + lz * lz;
      const double rsum = r + radius[j];
      // A cheap pre-filter (slightly wide, so that rounding cannot drop a pair with
      // alpha > 0), then exactly the analysis' test alpha = r_i + r_j - |l| > 0.
      if (!(d2 < rsum * rsum * (1.0 + 1e-12))) continue;
      const double dist = std::sqrt(d2);
      const double alpha = rsum - dist;
      if (!(alpha > 0.0)) continue;
      ++t.contacts;
      t.epot += ContactModel::spring_energy(model, alpha);
      t.virial += ContactModel::spring_force(model, alpha) * dist;  // f . l = kappa alpha |l| for a central force
      if (dist > 0.0) {
        const double vn = ((vx - vel(j, 0)) * lx + (vy - vel(j, 1)) * ly + (vz - vel(j, 2)) * lz) / dist;
        t.virial_damp += ContactModel::dashpot_force(model, -vn - strain_rate * dist) * dist;
      }
    }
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

}  // namespace

Observables compute_observables(const Box& box, const std::vector<Vec3>& position, const std::vector<Vec3>& velocity,
                                const std::vector<double>& radius, const std::vector<double>& mass,
                                const NeighborList& list, const ContactModel::Params& model, double strain_rate) {
  return observe(
      box, position.size(), [&](std::size_t i, int a) { return position[i][static_cast<std::size_t>(a)]; },
      [&](std::size_t i, int a) { return velocity[i][static_cast<std::size_t>(a)]; }, radius.data(), mass.data(), list,
      model, strain_rate);
}

Observables compute_observables(const Box& box, const Particles& p, const NeighborList& list,
                                const ContactModel::Params& model, double strain_rate) {
  const double* x[3] = {p.x.data(), p.y.data(), p.z.data()};
  const double* v[3] = {p.vx.data(), p.vy.data(), p.vz.data()};
  return observe(
      box, p.size(), [&](std::size_t i, int a) { return x[a][i]; }, [&](std::size_t i, int a) { return v[a][i]; },
      p.radius.data(), p.mass.data(), list, model, strain_rate);
}

}  // namespace jamlines::producer
