// neighbor_grid: counting-sort binning of one species into a periodic cell grid.
#include "producer/neighbor_grid.hpp"

#include <algorithm>
#include <cmath>

namespace jamlines::producer {

void CellGrid::build(const double* x, const double* y, const double* z, const double* r, std::size_t first,
                     std::size_t last, const Box& box, double min_cell) {
  const std::size_t count = last > first ? last - first : 0;
  // Cap the cell count near 4 per particle (plus a floor) by enlarging the cells.
  const double max_cells = 4.0 * static_cast<double>(count) + 64.0;
  double cell = min_cell;
  const double v = box.volume();
  if (v / (cell * cell * cell) > max_cells) cell = std::cbrt(v / max_cells);
  std::size_t total = 1;
  for (std::size_t a = 0; a < 3; ++a) {
    const double len = box.edges()[a];
    n_[a] = std::max(1, static_cast<int>(std::floor(len / cell)));
    edge_[a] = len / n_[a];
    inv_edge_[a] = 1.0 / edge_[a];
    total *= static_cast<std::size_t>(n_[a]);
  }
  start_.assign(total + 1, 0);
  items_.resize(count);
  cell_of_.resize(count);
  const double* pos[3] = {x, y, z};
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t i = first + k;
    const std::size_t c = flat(coord(0, pos[0][i]), coord(1, pos[1][i]), coord(2, pos[2][i]));
    cell_of_[k] = static_cast<std::uint32_t>(c);
    ++start_[c + 1];
  }
  for (std::size_t c = 0; c < total; ++c) start_[c + 1] += start_[c];
  // Stable fill: ascending particle index within each cell (the list build relies on it).
  std::vector<std::uint32_t>& fill = cell_of_;  // reuse: becomes the running offsets' target
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint32_t c = fill[k];
    items_[start_[c]++] = static_cast<std::uint32_t>(first + k);
  }
  // start_[c] now holds the end of cell c: shift back by one cell.
  for (std::size_t c = total; c > 0; --c) start_[c] = start_[c - 1];
  start_[0] = 0;
  pos_.resize(4 * count);
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint32_t i = items_[k];
    pos_[4 * k] = x[i], pos_[4 * k + 1] = y[i], pos_[4 * k + 2] = z[i], pos_[4 * k + 3] = r[i];
  }
}

int CellGrid::reach(int axis, double cutoff) const {
  const auto a = static_cast<std::size_t>(axis);
  return std::max(1, static_cast<int>(std::ceil(cutoff * inv_edge_[a])));
}

int CellGrid::axis_stencil(int axis, int c, int reach_cells, int* out) const {
  const int n = n_[static_cast<std::size_t>(axis)];
  if (2 * reach_cells + 1 >= n) {
    for (int k = 0; k < n; ++k) out[k] = k;
    return n;
  }
  int m = 0;
  for (int d = -reach_cells; d <= reach_cells; ++d) out[m++] = ((c + d) % n + n) % n;
  return m;
}

}  // namespace jamlines::producer
