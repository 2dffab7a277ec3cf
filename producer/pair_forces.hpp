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

/// Contact forces (no background damping) over the thread domains of `list` (one per
/// thread, neighbor_list.hpp; one domain: the half list). in.position and in.velocity hold
/// n + list.ghosts() records with the ghost slots filled (copy_ghosts / fill_ghosts).
/// out[d] (resized to n + ghosts records) gets the forces on domain d's particles and zero
/// on every other particle (scratch in the ghost slots): particle i's force is
/// out[domain of i][i], or the sum over all out[d][i] in domain order. Each force is
/// accumulated in the half list's order over the touching pairs only (the domain rows keep
/// it, neighbor_list.hpp), so it has the same bits for every split of the same particle
/// order and whatever OpenMP does, and depends only on the set of touching pairs, not on
/// which extra pairs the list holds. d(alpha)/dt includes the affine part:
/// -(v_i - v_j + rate x_ij) . n. With `sums` (not null), also the ContactSums of the
/// touching pairs (each pair once, in its larger index's row; the rows' sums added in index
/// order, so these too are the same for every split). With `near` (built from `list` at
/// these positions or complete for them, near_list.hpp), the pairs are taken from the
/// near list instead: the same forces and sums to the bit, fewer pairs tested.
void contact_forces(const PairForceInput& in, const NeighborList& list, const ContactModel::Params& model,
                    std::vector<Packed4Array>& out, ContactSums* sums = nullptr, const NearList* near = nullptr);

/// The pieces of contact_forces() for a caller that runs them inside its own parallel
/// region: size the buffers (outside the region; at least `records` each, entries outside
/// every domain's own particles and ghost slots zero), one domain (its particles' records and
/// the ghost slots of out zeroed first, nothing else touched; with own_zeroed, the caller has
/// left its particles' records zero, and only the ghost slots are zeroed), and the sums.
/// row_sums (n entries, or null): each of the domain's particles gets the ContactSums of
/// the pairs in its own row (zero without any); sum_rows() adds them in index order.
void prepare_force_buffers(std::size_t records, std::size_t domains, std::vector<Packed4Array>& out);
void contact_forces_domain(const PairForceInput& in, const NeighborList& list, const ContactModel::Params& model,
                           std::size_t domain, Packed4Array& out, ContactSums* row_sums,
                           const NearList* near = nullptr, bool own_zeroed = false);
ContactSums sum_rows(const ContactSums* row_sums, std::size_t n);

/// Copies domain d's exported records (list.exports(d)) of `records` (n particles, then
/// the ghost slots) into their ghost slots. The integrator runs it in the thread that owns
/// domain d after a list build, before a barrier (in the other steps the slots are
/// advanced in place by a thread that reads them, integrator.cpp: drift_ghosts).
void copy_ghosts(const NeighborList& list, std::size_t d, std::size_t n, Packed4* records);
/// Prefetches domain d's ghost slots of `records` into this core's cache: called after the
/// barrier by each thread for the slots that another thread wrote, so that they arrive as
/// one sequential block instead of a miss at each partner's first read.
void prefetch_ghosts(const NeighborList& list, std::size_t d, std::size_t n, const Packed4* records);
/// Resizes records (n particles) to n + list.ghosts() and copies every domain's ghosts
/// (set-up and tests; the step loop calls copy_ghosts per thread).
void fill_ghosts(const NeighborList& list, std::size_t n, Packed4Array& records);

}  // namespace jamlines::producer
