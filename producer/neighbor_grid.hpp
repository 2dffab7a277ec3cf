// neighbor_grid: a periodic cell grid over one species, sized for that species' own
// cutoff, searched with a stencil sized for each pair type ("neighbor multi" style).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/box.hpp"

namespace jamlines::producer {

/// Bins the particles [first, last) into cells of edge >= min_cell (capped so that there
/// are at most about 4 cells per particle: a few small particles in a large box must not
/// allocate millions of empty cells). Within a cell, particle indices are ascending.
/// Positions must lie in [0, L] on every axis.
class CellGrid {
 public:
  void build(const double* x, const double* y, const double* z, const double* r, std::size_t first, std::size_t last,
             const Box& box, double min_cell);

  int cells(int axis) const { return n_[static_cast<std::size_t>(axis)]; }
  double cell_edge(int axis) const { return edge_[static_cast<std::size_t>(axis)]; }
  std::size_t size() const { return items_.size(); }
  /// Cell coordinate of a position along `axis` (clamped into the grid).
  int coord(int axis, double pos) const {
    const auto a = static_cast<std::size_t>(axis);
    int c = static_cast<int>(pos * inv_edge_[a]);
    return c < 0 ? 0 : (c >= n_[a] ? n_[a] - 1 : c);
  }
  /// Distinct cells along `axis` within `reach` cells of `c` (each once, periodic): reach
  /// = ceil(cutoff / cell_edge) covers every particle within `cutoff`. Writes into `out`,
  /// returns how many.
  int axis_stencil(int axis, int c, int reach, int* out) const;
  /// Reach along `axis` for a search of radius `cutoff`.
  int reach(int axis, double cutoff) const;
  /// Slots [first_slot, end_slot) of cell (cx, cy, cz): particle indices ascending.
  std::uint32_t first_slot(int cx, int cy, int cz) const { return start_[flat(cx, cy, cz)]; }
  std::uint32_t end_slot(int cx, int cy, int cz) const { return start_[flat(cx, cy, cz) + 1]; }
  /// Particle index and (x, y, z, r) of a slot: positions in cell order, so that a cell's
  /// candidates are read contiguously.
  std::uint32_t index(std::uint32_t slot) const { return items_[slot]; }
  const double* packed(std::uint32_t slot) const { return pos_.data() + 4 * static_cast<std::size_t>(slot); }
  const std::uint32_t* indices() const { return items_.data(); }  ///< index(slot) for every slot
  /// Number of cells and particles per cell (for the search-cost estimate).
  std::size_t cell_count() const { return start_.size() - 1; }
  double cell_volume() const { return edge_[0] * edge_[1] * edge_[2]; }

 private:
  std::size_t flat(int cx, int cy, int cz) const {
    return (static_cast<std::size_t>(cz) * static_cast<std::size_t>(n_[1]) + static_cast<std::size_t>(cy)) *
               static_cast<std::size_t>(n_[0]) +
           static_cast<std::size_t>(cx);
  }
  std::array<int, 3> n_{1, 1, 1};
  std::array<double, 3> edge_{1.0, 1.0, 1.0}, inv_edge_{1.0, 1.0, 1.0};
  std::vector<std::uint32_t> start_;  // cell -> first item, size cells + 1
  std::vector<std::uint32_t> items_;  // particle indices grouped by cell
  std::vector<double> pos_;           // (x, y, z, r) per slot
  std::vector<std::uint32_t> cell_of_;  // scratch: cell of each binned particle
};

}  // namespace jamlines::producer
