// rattlers: the k-core of the contact graph with boost::core_numbers (bucket algorithm, O(E)).
#include "analysis/rattlers.hpp"

#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/graph/core_numbers.hpp>
#include <stdexcept>
#include <string>

namespace jamlines::analysis {

void RattlerOptions::validate() const {
  if (k < 1) throw std::invalid_argument("--k must be >= 1, got " + std::to_string(k));
}

Rattlers::Rattlers(RattlerOptions options) : options_(options) { options_.validate(); }

const std::vector<int>& Rattlers::core_number() const {
  if (!computed_) throw std::logic_error("Rattlers::core_number() read before compute()");
  return core_;
}
const std::vector<std::uint8_t>& Rattlers::non_rattler() const {
  if (!computed_) throw std::logic_error("Rattlers::non_rattler() read before compute()");
  return keep_;
}
std::size_t Rattlers::non_rattler_count() const {
  if (!computed_) throw std::logic_error("Rattlers::non_rattler_count() read before compute()");
  return kept_;
}

namespace {
template <class Edges, class Ends>
void arcs_by_source(std::size_t n, const Edges& edges, Ends ends, std::vector<std::uint32_t>& offset,
                    std::vector<std::pair<std::uint32_t, std::uint32_t>>& arcs) {
  // Both arcs of every contact (see the class comment), grouped by source with a counting
  // sort, so that the CSR graph is built from sorted input.
  offset.assign(n + 1, 0);
  for (const auto& e : edges) {
    const auto [a, b] = ends(e);
    if (a >= n || b >= n) throw std::invalid_argument("rattlers: contact index out of range");
    if (a == b) throw std::invalid_argument("rattlers: self-loop at vertex " + std::to_string(a));
    ++offset[a + 1];
    ++offset[b + 1];
  }
  for (std::size_t v = 0; v < n; ++v) offset[v + 1] += offset[v];
  arcs.resize(offset[n]);
  for (const auto& e : edges) {
    const auto [a, b] = ends(e);
    arcs[offset[a]++] = {a, b};
    arcs[offset[b]++] = {b, a};
  }
}
}  // namespace

void Rattlers::compute(std::size_t n, std::span<const Contact> contacts) {
  computed_ = false;
  arcs_by_source(n, contacts, [](const Contact& c) { return std::pair<std::uint32_t, std::uint32_t>(c.i, c.j); },
                 offset_, arcs_);
  run(n);
}

void Rattlers::compute(std::size_t n, std::span<const std::pair<std::uint32_t, std::uint32_t>> edges) {
  computed_ = false;
  arcs_by_source(n, edges, [](const std::pair<std::uint32_t, std::uint32_t>& e) { return e; }, offset_, arcs_);
  run(n);
}

void Rattlers::run(std::size_t n) {
  using Graph = boost::compressed_sparse_row_graph<boost::directedS, boost::no_property, boost::no_property,
                                                   boost::no_property, std::uint32_t, std::uint32_t>;
  const Graph g(boost::edges_are_sorted, arcs_.begin(), arcs_.end(), n);
  core_.assign(n, 0);
  boost::core_numbers(g, boost::make_iterator_property_map(core_.begin(), boost::get(boost::vertex_index, g)));
  keep_.assign(n, 0);
  kept_ = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (core_[i] >= options_.k) {
      keep_[i] = 1;
      ++kept_;
    }
  computed_ = true;
}

}  // namespace jamlines::analysis
