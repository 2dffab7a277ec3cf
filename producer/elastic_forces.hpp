// elastic_forces: the conservative part of the contact law for given positions and box,
// the one force entry point of the quasi-static protocol's minimiser (fire.hpp).
#pragma once

#include <cstddef>
#include <vector>

#include "formats/box.hpp"
#include "producer/contact_model.hpp"
#include "producer/neighbor_list.hpp"
#include "producer/pair_forces.hpp"
#include "producer/particles.hpp"

namespace jamlines::producer {

/// What one evaluation saw over the touching pairs (alpha > 0).
struct ElasticSums {
  double energy = 0.0;     ///< E = sum kappa_n alpha^2 / 2, units of kappa_u (2 r_L)^2
  double virial = 0.0;     ///< sum kappa_n alpha |l|, units of kappa_u (2 r_L)^2 (P = virial / 3V)
  std::size_t contacts = 0;
  /// Root-mean-square contact force sqrt(2 kappa_n E / contacts), units of kappa_u 2 r_L:
  /// the force scale of the minimiser's tolerance (0 without contacts).
  double rms_contact_force = 0.0;
};

/// F_i = sum_j kappa_n alpha_ij n_ij (paper eq. 2 without the dashpot) on every particle,
/// from the producer's pair loop (pair_forces.hpp) with zero velocities and no affine
/// rate, so that the DEM and the quasi-static protocols share one contact law. Keeps its own Verlet list, rebuilt when
/// a particle has moved further than the list allows since its build, or after
/// invalidate() (the box changed).
class ElasticForces {
 public:
  /// skin: Verlet skin, units of 2 r_L (> 0).
  ElasticForces(const ContactModel::Params& model, double skin);

  /// Forces into p.fx, p.fy, p.fz. The positions may leave the box between list builds
  /// (the pair loop reads wrapped copies); a build wraps them in place.
  ElasticSums evaluate(Particles& p, const Box& box);
  /// The next evaluate() rebuilds the list: call after the box or every position changed.
  void invalidate() { stale_ = true; }
  /// The list of the last evaluation: complete for its positions (observables.hpp).
  const NeighborList& list() const { return list_; }
  std::int64_t builds() const { return list_.builds(); }

 private:
  bool moved_too_far(const Particles& p, const Box& box) const;
  void rebuild(Particles& p, const Box& box);
  void pack(const Particles& p, const Box& box);

  ContactModel::Params model_;
  NeighborList list_;
  bool stale_ = true;
  Packed4Array pos4_, vel4_;
  Packed4Array out_;
};

}  // namespace jamlines::producer
