// box: the periodic orthorhombic simulation box shared by producer and analysis.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace jamlines {

using Vec3 = std::array<double, 3>;

/// Periodic cuboid [0, L_x) x [0, L_y) x [0, L_z), double precision throughout
/// (near phi_J overlaps are ~1e-6 of a diameter). Edges in units of 2 r_L.
/// Readers of foreign dumps shift their origin to 0.
class Box;
/// For the readers' error: "position (x, y, z) lies A box edges outside the box ...".
std::string far_outside_message(const Box& box, const std::array<double, 3>& x);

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
  /// Readers refuse a position more than this many edges away from the box: wrapping it
  /// would leave an error above ~2e-10 of an edge (ulp of 1e6 edges), and such a value is a
  /// broken coordinate (1e300), not a periodic image.
  static constexpr double kMaxEdgesAway = 1e6;
  /// The largest distance of `x` from the box along an axis, in units of that axis' edge
  /// (0 inside [0, L)); +inf for a non-finite coordinate.
  double edges_away(const Vec3& x) const {
    double worst = 0.0;
    for (std::size_t a = 0; a < 3; ++a) {
      if (!std::isfinite(x[a])) return HUGE_VAL;
      const double away = x[a] < 0.0 ? -x[a] : x[a] - edges_[a];
      worst = std::max(worst, away * inv_[a]);
    }
    return worst;
  }
  /// The same box with every edge multiplied by `factor` (> 0).
  Box scaled(double factor) const { return Box({edges_[0] * factor, edges_[1] * factor, edges_[2] * factor}); }

  friend bool operator==(const Box& a, const Box& b) { return a.edges_ == b.edges_; }

 private:
  Vec3 edges_{0.0, 0.0, 0.0};
  Vec3 inv_{0.0, 0.0, 0.0};
};

}  // namespace jamlines
