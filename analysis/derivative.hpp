// derivative: finite-difference weights on non-uniform grids (Fornberg) and the five-point
// first derivative used for dn/dphi (Sec. III, Fig. 3) and K = phi dP/dphi (Sec. V).
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <vector>

namespace jamlines::analysis {

/// Weights w_j with f^(order)(z) ~ sum_j w_j f(x_j), from the derivatives of the Lagrange
/// interpolant through the nodes x (Fornberg's recursion, Math. Comp. 51, 699 (1988)).
/// Exact for polynomials of degree < x.size(). Nodes must be distinct; throws
/// std::invalid_argument otherwise or when order >= x.size().
std::vector<double> finite_difference_weights(double z, std::span<const double> x, int order);

/// The five nodes x[first .. first+4] and the first-derivative weights at one grid point.
struct FivePointStencil {
  std::size_t first = 0;      ///< index of the first node
  std::array<double, 5> w{};  ///< weights, units of 1/[x]
};

/// One stencil per grid point: centred (i-2 .. i+2) inside, one-sided (the first or last
/// five nodes) at the two points next to each end. x must be finite and strictly
/// increasing with at least 5 points (std::invalid_argument otherwise, naming the index).
/// On a uniform grid the centred weights are (1, -8, 0, 8, -1) / (12 h), error O(h^4).
std::vector<FivePointStencil> five_point_stencils(std::span<const double> x);

/// dy/dx at every x_i with the stencils above: exact for polynomials up to degree 4.
/// y must be finite and as long as x (std::invalid_argument otherwise).
std::vector<double> five_point_derivative(std::span<const double> x, std::span<const double> y);

/// Apply precomputed stencils to y (same length as the grid they were built for).
std::vector<double> apply_stencils(const std::vector<FivePointStencil>& stencils, std::span<const double> y);

}  // namespace jamlines::analysis
