// observables: the scalars written with every frame and trace sample, computed from the
// positions and velocities exactly as they are written (docs/conventions.md §3-§4).
#pragma once

#include <cstddef>
#include <vector>

#include "formats/box.hpp"
#include "producer/contact_model.hpp"
#include "producer/neighbor_list.hpp"
#include "producer/particles.hpp"

namespace jamlines::producer {

/// All dimensionless. Energies in units of kappa_u (2 r_L)^2, pressures in kappa_u / (2 r_L).
struct Observables {
  double volume_fraction = 0.0;   ///< phi = sum (4/3) pi r^3 / V
  double kinetic_energy = 0.0;    ///< sum m v^2 / 2, v relative to the affine flow
  double potential_energy = 0.0;  ///< sum over contacts kappa_n alpha^2 / 2
  double pressure = 0.0;          ///< static elastic P = (1/3V) sum kappa_n alpha |l| (docs/conventions.md §4)
  double pressure_damping = 0.0;  ///< dashpot part (1/3V) sum gamma_n d(alpha)/dt |l|
  std::size_t contacts = 0;       ///< pairs with alpha > 0
};

/// Evaluates the observables of the given (wrapped, as written) positions: l = x_i - x_j
/// shifted once by an edge where |l_a| > L_a / 2 (what Box::minimum_image gives for wrapped
/// positions) and |l| = sqrt(l_x^2 + l_y^2 + l_z^2), the same arithmetic the analysis uses
/// on the snapshot, so that both pressures agree to round-off of the sum. The sums run in
/// index order.
/// `list` supplies candidate pairs (it must be complete for these positions: the
/// integrator's list is). d(alpha)/dt = -(v_i - v_j + rate l) . n, as in the force loop.
Observables compute_observables(const Box& box, const std::vector<Vec3>& position, const std::vector<Vec3>& velocity,
                                const std::vector<double>& radius, const std::vector<double>& mass,
                                const NeighborList& list, const ContactModel::Params& model, double strain_rate);
/// The same from the integrator's own arrays (positions in [0, L]), without copies: for
/// the trace, whose samples are not snapshots and need no agreement with a file.
Observables compute_observables(const Box& box, const Particles& particles, const NeighborList& list,
                                const ContactModel::Params& model, double strain_rate);

}  // namespace jamlines::producer
