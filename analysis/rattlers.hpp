// rattlers: non-rattlers as the k-core of the contact graph (docs/conventions.md §4, paper Sec. IV),
// with Boost.Graph's core_numbers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "analysis/contact_network.hpp"

namespace jamlines::analysis {

struct RattlerOptions {
  /// Particles with fewer than k contacts are removed recursively; survivors (the k-core)
  /// are the non-rattlers. The paper's frictionless 3D value is 4. Must be >= 1.
  int k = 4;
  /// Throws std::invalid_argument naming the option when k < 1.
  void validate() const;
};

/// Rattler analysis of one contact network. The graph is a directed CSR graph holding both
/// arcs of every contact: core_numbers counts the degree of a vertex from the arcs that
/// point to it, so with one arc per contact the cores would be wrong.
class Rattlers {
 public:
  explicit Rattlers(RattlerOptions options = {});

  void compute(const ContactNetwork& network) { compute(network.particle_count(), network.contacts()); }
  /// `n` particles, contacts between indices < n.
  void compute(std::size_t n, std::span<const Contact> contacts);
  /// The same from a plain edge list (pairs of particle indices, each undirected edge once).
  void compute(std::size_t n, std::span<const std::pair<std::uint32_t, std::uint32_t>> edges);

  const RattlerOptions& options() const { return options_; }
  bool computed() const { return computed_; }
  /// Core number of every particle (the largest c such that it belongs to the c-core).
  const std::vector<int>& core_number() const;
  /// True for non-rattlers (core number >= k).
  const std::vector<std::uint8_t>& non_rattler() const;
  bool is_rattler(std::size_t i) const { return non_rattler()[i] == 0; }
  std::size_t non_rattler_count() const;

 private:
  void run(std::size_t n);
  RattlerOptions options_;
  bool computed_ = false;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> arcs_;
  std::vector<std::uint32_t> offset_;
  std::vector<int> core_;
  std::vector<std::uint8_t> keep_;
  std::size_t kept_ = 0;
};

}  // namespace jamlines::analysis
