// thread_domains: one domain of particles per thread, and the internal order that keeps
// each domain's particles contiguous.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/box.hpp"
#include "producer/particles.hpp"

namespace jamlines::producer {

/// Domain d of `domains` owns the index range [begin, end) of one species (0 large, 1
/// small) of n particles with n_large large ones first: equal shares of every species, so
/// that the domains carry the same work.
inline void domain_range(std::size_t d, std::size_t domains, std::size_t n, std::size_t n_large, int species,
                         std::size_t& begin, std::size_t& end) {
  const std::size_t base = species == 0 ? 0 : n_large;
  const std::size_t count = species == 0 ? n_large : n - n_large;
  begin = base + count * d / domains;
  end = base + count * (d + 1) / domains;
}

/// Thin slabs per domain in slab_order().
inline constexpr std::size_t kSlabsPerDomain = 8;

/// The order that makes the domains slabs of the current positions: from[k] is the index
/// of the particle that goes to place k. Each species (large ones first, as they are) is
/// sorted by x (ties by index) and cut into `domains` x kSlabsPerDomain equal thin slabs
/// (domain_range); within one, Morton order of the positions, so that neighbours in space
/// are neighbours in memory. Equal shares of the domains are then whole thin slabs, and a
/// domain of another share (NeighborList::set_shares) ends inside one thin slab. Slabs across x: at N = 6000, delta = 0.41 in the loading cycle, 6 % of the
/// pairs cross between two slabs and 22 % of the particles have a partner across, against
/// 17 % and 51 % for halves of the Morton order of the random start (bench
/// step_from_checkpoint), after the compression has mixed it.
std::vector<std::uint32_t> slab_order(const Particles& p, const Box& box, std::size_t domains);

}  // namespace jamlines::producer
