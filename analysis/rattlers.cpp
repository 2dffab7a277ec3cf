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

void Rattlers::compute(std::size_t n, std::span<const Contact> contacts) {
  computed_ = false;
  arcs_.clear();
  arcs_.reserve(2 * contacts.size());
  for (const auto& c : contacts) {
    if (c.i >= n || c.j >= n) throw std::invalid_argument("rattlers: contact index out of range");
    arcs_.emplace_back(c.i, c.j);  // both arcs of every contact (see class comment)
    arcs_.emplace_back(c.j, c.i);
  }
  run(n);
}

void Rattlers::compute(std::size_t n, std::span<const std::pair<std::uint32_t, std::uint32_t>> edges) {
  computed_ = false;
  arcs_.clear();
  arcs_.reserve(2 * edges.size());
  for (const auto& [a, b] : edges) {
    if (a >= n || b >= n) throw std::invalid_argument("rattlers: edge index out of range");
    if (a == b) throw std::invalid_argument("rattlers: self-loop at vertex " + std::to_string(a));
    arcs_.emplace_back(a, b);
    arcs_.emplace_back(b, a);
  }
  run(n);
}

void Rattlers::run(std::size_t n) {
  using Graph = boost::compressed_sparse_row_graph<boost::directedS, boost::no_property, boost::no_property,
                                                   boost::no_property, std::uint32_t, std::uint32_t>;
  const Graph g(boost::edges_are_unsorted_multi_pass, arcs_.begin(), arcs_.end(), n);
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
