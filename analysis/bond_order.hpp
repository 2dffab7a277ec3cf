// bond_order: Steinhardt's bond-orientational order over the contacts of one pair type, to
// tell a crystallised packing from an amorphous one. A species that is almost alone in its
// own network (the large particles of delta = 0.15 at small X_S, a few dozen of them at
// N = 2000) can order during the protocol, and then jams and unjams at other densities.
#pragma once

#include <cstddef>
#include <optional>
#include <span>

#include "analysis/contact_network.hpp"

namespace jamlines::analysis {

struct BondOrderOptions {
  int l = 6;  ///< the harmonic degree (6: the icosahedral and cubic orders of spheres)
  /// A contact is ordered when the normalised q_l vectors of its two ends agree this much
  /// (Re q^_i . q^_j*), and a particle is crystal-like with at least `min_ordered`
  /// ordered contacts: ten Wolde, Ruiz-Montero, Frenkel, J. Chem. Phys. 104, 9932 (1996).
  double ordered_above = 0.7;
  int min_ordered = 7;
  void validate() const;  ///< throws std::invalid_argument naming the field
};

struct BondOrder {
  std::size_t bonds = 0;  ///< contacts of the type
  /// Q_l = sqrt(4 pi / (2l + 1) sum_m |<Y_lm>|^2), the average over every contact's
  /// direction: ~0.575 for a single fcc crystal (l = 6), ~N_bonds^-1/2 for an amorphous one.
  std::optional<double> Q_global;
  /// Fraction of the species' particles that are crystal-like (see BondOrderOptions).
  std::optional<double> crystal_fraction;
};

/// The order of the contacts of `type` among the particles of `species` (LL with Large,
/// SS with Small). `species` is per particle, as the network was computed with.
BondOrder bond_order(const ContactNetwork& network, std::span<const Species> species, PairType type,
                     Species of, const BondOrderOptions& options = {});

}  // namespace jamlines::analysis
