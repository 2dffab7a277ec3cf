// box: the periodic orthorhombic simulation box shared by producer and analysis.
#pragma once

#include <array>
#include <cmath>

namespace jamlines {

using Vec3 = std::array<double, 3>;

/// Periodic cuboid [0, L_x) x [0, L_y) x [0, L_z), double precision throughout
/// (near phi_J overlaps are ~1e-6 of a diameter). Edges in units of 2 r_L.
/// Readers of foreign dumps shift their origin to 0.
class Box {
 public:
  Box() = default;
  /// Throws std::invalid_argument unless every edge is finite and > 0.
  explicit Box(const Vec3& edges);
  static Box cubic(double edge) { return Box({edge, edge, edge}); }

  const Vec3& edges() const { return edges_; }
  double edge(int axis) const { return edges_[static_cast<std::size_t>(axis)]; }
  /// Volume V = L_x L_y L_z, in units of (2 r_L)^3.
  double volume() const { return edges_[0] * edges_[1] * edges_[2]; }
  /// True once constructed with valid edges (a default Box is empty).
  bool valid() const { return edges_[0] > 0.0; }

  /// The periodic image of a separation vector closest to zero (|d_a| <= L_a / 2).
  Vec3 minimum_image(Vec3 d) const {
    for (std::size_t a = 0; a < 3; ++a) d[a] -= edges_[a] * std::nearbyint(d[a] * inv_[a]);
    return d;
  }
  /// The image of a position inside [0, L_a) on every axis.
  Vec3 wrap(Vec3 x) const {
    for (std::size_t a = 0; a < 3; ++a) {
      x[a] -= edges_[a] * std::floor(x[a] * inv_[a]);
      if (x[a] >= edges_[a]) x[a] -= edges_[a];  // round-off can leave x == L
      if (x[a] < 0.0) x[a] = 0.0;
    }
    return x;
  }
  /// The same box with every edge multiplied by `factor` (> 0).
  Box scaled(double factor) const { return Box({edges_[0] * factor, edges_[1] * factor, edges_[2] * factor}); }

  friend bool operator==(const Box& a, const Box& b) { return a.edges_ == b.edges_; }

 private:
  Vec3 edges_{0.0, 0.0, 0.0};
  Vec3 inv_{0.0, 0.0, 0.0};
};

}  // namespace jamlines
