// thread_domains: the slab partition of the particles (see thread_domains.hpp).
#include "producer/thread_domains.hpp"

#include <algorithm>
#include <utility>

#include "producer/morton.hpp"

namespace jamlines::producer {

std::vector<std::uint32_t> slab_order(const Particles& p, const Box& box, std::size_t domains) {
  const std::size_t n = p.size(), nl = p.n_large;
  std::vector<std::uint32_t> from(n);
  for (std::size_t i = 0; i < n; ++i) from[i] = static_cast<std::uint32_t>(i);
  const double lx = box.edge(0), ly = box.edge(1), lz = box.edge(2);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> key;
  for (int sp = 0; sp < 2; ++sp) {
    const auto first = from.begin() + static_cast<std::ptrdiff_t>(sp == 0 ? 0 : nl);
    const auto last = sp == 0 ? from.begin() + static_cast<std::ptrdiff_t>(nl) : from.end();
    std::sort(first, last, [&](std::uint32_t a, std::uint32_t b) { return p.x[a] < p.x[b] || (p.x[a] == p.x[b] && a < b); });
    // kSlabsPerDomain thin slabs per domain, each in Morton order: a split that is not
    // at a share's end (domain_balance.hpp) then cuts one thin slab, not a share's
    // Morton order, and the boundary stays nearly a plane.
    const std::size_t slabs = domains * kSlabsPerDomain;
    for (std::size_t d = 0; d < slabs; ++d) {
      std::size_t b, e;
      domain_range(d, slabs, n, nl, sp, b, e);
      key.clear();
      for (std::size_t k = b; k < e; ++k) {
        const std::uint32_t i = from[k];
        key.emplace_back(morton_key(p.x[i], p.y[i], p.z[i], lx, ly, lz), i);
      }
      std::sort(key.begin(), key.end());
      for (std::size_t k = b; k < e; ++k) from[k] = key[k - b].second;
    }
  }
  return from;
}

}  // namespace jamlines::producer
