// derivative_peak: position, prominence and widths of a maximum of a sampled derivative.
#include "analysis/derivative_peak.hpp"

#include <algorithm>
#include <cmath>

namespace jamlines::analysis {

std::optional<std::size_t> DerivativePeak::base(std::span<const double> d) const {
  if (left_base && right_base) return d[*left_base] >= d[*right_base] ? left_base : right_base;
  return left_base ? left_base : right_base;
}

namespace {

// Vertex of the parabola through (x_{i-1}, x_i, x_{i+1}) on a non-uniform grid, kept between
// the outer two; the grid point itself where the three are not concave.
double refined_position(std::span<const double> x, std::span<const double> d, std::size_t i) {
  if (i == 0 || i + 1 >= d.size()) return x[i];
  const double h1 = x[i] - x[i - 1], h2 = x[i + 1] - x[i];
  const double s1 = (d[i] - d[i - 1]) / h1, s2 = (d[i + 1] - d[i]) / h2;
  const double curv = (s2 - s1) / (h1 + h2);  // half the second derivative
  if (!(curv < 0.0)) return x[i];
  const double mid1 = x[i] - 0.5 * h1;  // where the slope s1 applies
  return std::clamp(mid1 - s1 / (2.0 * curv), x[i - 1], x[i + 1]);
}

// The lowest point walking from i in direction step (-1 or +1) until a point higher than the
// peak or the window's edge.
std::optional<std::size_t> lowest_before_higher(std::span<const double> x, std::span<const double> d,
                                                std::size_t i, int step, double window) {
  std::optional<std::size_t> low;
  for (std::size_t j = i; ;) {
    if (step < 0 ? j == 0 : j + 1 >= d.size()) break;
    j = step < 0 ? j - 1 : j + 1;
    if (std::abs(x[i] - x[j]) > window || d[j] > d[i]) break;
    if (!low || d[j] < d[*low]) low = j;
  }
  return low;
}

// Distance from x_i to where d first falls below level walking in direction step, the
// crossing interpolated linearly; nullopt when it never does.
std::optional<double> half_width(std::span<const double> x, std::span<const double> d, std::size_t i, int step,
                                 double level) {
  for (std::size_t j = i; ;) {
    if (step < 0 ? j == 0 : j + 1 >= d.size()) return std::nullopt;
    const std::size_t prev = j;
    j = step < 0 ? j - 1 : j + 1;
    if (d[j] < level) {
      const double t = (d[prev] - level) / (d[prev] - d[j]);
      return std::abs(x[prev] + t * (x[j] - x[prev]) - x[i]);
    }
  }
}

}  // namespace

DerivativePeak peak_geometry(std::span<const double> x, std::span<const double> d, std::size_t i,
                             double window) {
  DerivativePeak p;
  p.index = i;
  p.phi_grid = x[i];
  p.phi = refined_position(x, d, i);
  p.height = d[i];
  p.at_edge = i < 2 || i + 2 >= d.size();
  p.left_base = lowest_before_higher(x, d, i, -1, window);
  p.right_base = lowest_before_higher(x, d, i, +1, window);
  const auto b = p.base(d);
  p.prominence = b ? d[i] - d[*b] : 0.0;
  if (p.prominence > 0.0) {
    const double level = d[i] - 0.5 * p.prominence;
    p.left_half = half_width(x, d, i, -1, level);
    p.right_half = half_width(x, d, i, +1, level);
    if (p.left_half && p.right_half) p.fwhm = *p.left_half + *p.right_half;
  }
  return p;
}

std::vector<std::size_t> local_maxima(std::span<const double> d) {
  std::vector<std::size_t> m;
  for (std::size_t i = 1; i + 1 < d.size(); ++i)
    if (d[i] > d[i - 1] && d[i] >= d[i + 1]) m.push_back(i);
  return m;
}

std::size_t global_maximum(std::span<const double> d) {
  return static_cast<std::size_t>(std::max_element(d.begin(), d.end()) - d.begin());
}

}  // namespace jamlines::analysis
