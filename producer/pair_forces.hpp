// pair_forces: the one pair loop over the Verlet list, templated on the contact evaluator.
#pragma once

#include <cstddef>
#include <vector>

#include "formats/box.hpp"
#include "producer/contact_model.hpp"
#include "producer/neighbor_list.hpp"

namespace jamlines::producer {

class NearList;  // near_list.hpp

/// Four doubles per particle, 32-byte aligned: what the pair loop reads of one partner
/// (x, y, z, radius or vx, vy, vz, 0) or writes (fx, fy, fz, 0), in one cache-line half.
/// The integrator keeps the state itself as structure-of-arrays (particles.hpp) and fills
/// these packed copies in its drift loop, where they cost one store per component.
struct alignas(32) Packed4 {
  double v[4];
};
using Packed4Array = std::vector<Packed4>;

/// Inputs of one force evaluation: positions wrapped into [0, L) with the radius as 4th
/// component, and the velocities (relative to the affine flow) the dashpot should see.
struct PairForceInput {
  const Packed4* position = nullptr;  ///< (x, y, z, r), units of 2 r_L
  const Packed4* velocity = nullptr;  ///< (vx, vy, vz, 0), units of 2 r_L / t_u
  std::size_t n = 0;
  double r_max = 0.0;  ///< largest radius (for the interior test)
  Box box;
  double strain_rate = 0.0;  ///< (dL/dt) / L, units of 1/t_u (affine flow u = rate * x)
  /// Pairs with alpha > -touch_margin are evaluated (ContactModel::normal_force handles a
  /// pair that touches during part of the step); the integrator passes a bound of
  /// |alpha_dot| dt / 2, units of 2 r_L.
  double touch_margin = 0.0;
};

/// Sums over the touching pairs (alpha > 0) of one force evaluation, for the trace: they
/// come with the forces at the cost of a few additions instead of a pass of their own.
/// Energies in kappa_u (2 r_L)^2; the virials are sums of f . l (divide by 3V for P).
struct ContactSums {
  double potential_energy = 0.0;  ///< sum kappa alpha^2 / 2
  double virial = 0.0;            ///< sum kappa alpha |l|
  double virial_damping = 0.0;    ///< sum of the dashpot force times |l|
  std::size_t contacts = 0;
};

/// Contact forces (no background damping) into out (resized to in.n records): particle
/// i's force is out[i]. Each force is accumulated in the half list's order over the
/// touching pairs only (neighbor_list.hpp), so it depends only on the set of touching
/// pairs, not on which extra pairs the list holds. d(alpha)/dt includes the affine part:
/// -(v_i - v_j + rate x_ij) . n. With `sums` (not null), also the ContactSums of the
/// touching pairs (each pair once, in its larger index's row; the rows' sums added in index
/// order). With `near` (built from `list` at these positions or complete for them,
/// near_list.hpp), the pairs are taken from the near list instead: the same forces and
/// sums to the bit, fewer pairs tested.
void contact_forces(const PairForceInput& in, const NeighborList& list, const ContactModel::Params& model,
                    Packed4Array& out, ContactSums* sums = nullptr, const NearList* near = nullptr);

/// contact_forces() for the integrator's step: out holds in.n records, zero already when
/// `zeroed` (the kick zeroes them as it reads them), and row_sums (in.n entries, or null)
/// gets each particle's ContactSums of the pairs in its own row (zero without any), which
/// sum_rows() adds in index order.
void contact_forces_rows(const PairForceInput& in, const NeighborList& list, const ContactModel::Params& model,
                         Packed4* out, ContactSums* row_sums, const NearList* near, bool zeroed);
ContactSums sum_rows(const ContactSums* row_sums, std::size_t n);

}  // namespace jamlines::producer
