// derivative: Fornberg weights and the five-point first derivative on non-uniform grids.
#include "analysis/derivative.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace jamlines::analysis {

std::vector<double> finite_difference_weights(double z, std::span<const double> x, int order) {
  const std::size_t n = x.size();
  if (order < 0 || static_cast<std::size_t>(order) >= n)
    throw std::invalid_argument("finite_difference_weights: need more nodes than the derivative order");
  const auto m = static_cast<std::size_t>(order);
  // c[j][k]: weight of node j for the k-th derivative, built by adding one node at a time
  // (Fornberg 1988, algorithm "weights"); stable for any distinct node placement.
  std::vector<std::vector<double>> c(n, std::vector<double>(m + 1, 0.0));
  double c1 = 1.0, c4 = x[0] - z;
  c[0][0] = 1.0;
  for (std::size_t i = 1; i < n; ++i) {
    const std::size_t mn = std::min(i, m);
    double c2 = 1.0;
    const double c5 = c4;
    c4 = x[i] - z;
    for (std::size_t j = 0; j < i; ++j) {
      const double c3 = x[i] - x[j];
      if (c3 == 0.0)
        throw std::invalid_argument("finite_difference_weights: nodes " + std::to_string(j) + " and " +
                                    std::to_string(i) + " coincide");
      c2 *= c3;
      if (j == i - 1) {
        for (std::size_t k = mn; k >= 1; --k)
          c[i][k] = c1 * (static_cast<double>(k) * c[i - 1][k - 1] - c5 * c[i - 1][k]) / c2;
        c[i][0] = -c1 * c5 * c[i - 1][0] / c2;
      }
      for (std::size_t k = mn; k >= 1; --k)
        c[j][k] = (c4 * c[j][k] - static_cast<double>(k) * c[j][k - 1]) / c3;
      c[j][0] = c4 * c[j][0] / c3;
    }
    c1 = c2;
  }
  std::vector<double> w(n);
  for (std::size_t j = 0; j < n; ++j) w[j] = c[j][m];
  return w;
}

std::vector<FivePointStencil> five_point_stencils(std::span<const double> x) {
  const std::size_t n = x.size();
  if (n < 5)
    throw std::invalid_argument("five-point derivative: need at least 5 points, got " + std::to_string(n));
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]))
      throw std::invalid_argument("five-point derivative: x[" + std::to_string(i) + "] is not finite");
    if (i > 0 && !(x[i] > x[i - 1]))
      throw std::invalid_argument("five-point derivative: x must be strictly increasing (x[" +
                                  std::to_string(i) + "] <= x[" + std::to_string(i - 1) + "])");
  }
  std::vector<FivePointStencil> s(n);
  for (std::size_t i = 0; i < n; ++i) {
    // Centred where possible; the two points at each end take the nearest five nodes, so
    // every stencil stays exact to degree 4 (one-sided stencils have a larger error constant).
    const std::size_t first = i < 2 ? 0 : (i + 2 >= n ? n - 5 : i - 2);
    const auto w = finite_difference_weights(x[i], x.subspan(first, 5), 1);
    s[i].first = first;
    for (std::size_t k = 0; k < 5; ++k) s[i].w[k] = w[k];
  }
  return s;
}

std::vector<double> apply_stencils(const std::vector<FivePointStencil>& stencils, std::span<const double> y) {
  if (y.size() != stencils.size())
    throw std::invalid_argument("five-point derivative: " + std::to_string(y.size()) +
                                " values for a grid of " + std::to_string(stencils.size()) + " points");
  std::vector<double> d(y.size());
  for (std::size_t i = 0; i < y.size(); ++i) {
    double sum = 0.0;
    for (std::size_t k = 0; k < 5; ++k) sum += stencils[i].w[k] * y[stencils[i].first + k];
    d[i] = sum;
  }
  return d;
}

std::vector<double> five_point_derivative(std::span<const double> x, std::span<const double> y) {
  if (y.size() != x.size())
    throw std::invalid_argument("five-point derivative: x has " + std::to_string(x.size()) + " points, y " +
                                std::to_string(y.size()));
  for (std::size_t i = 0; i < y.size(); ++i)
    if (!std::isfinite(y[i]))
      throw std::invalid_argument("five-point derivative: y[" + std::to_string(i) + "] is not finite");
  return apply_stencils(five_point_stencils(x), y);
}

}  // namespace jamlines::analysis
