// periodic: the branch-free minimum image and wrap used inside the kernels.
#pragma once

#include "formats/box.hpp"

namespace jamlines::producer {

/// Minimum image for separations of positions that lie in [0, L] (|d| <= L, so one
/// shift by L suffices). Symmetric: image(-d) == -image(d) exactly, which makes pair
/// forces exactly antisymmetric. Avoids nearbyint (a libm call without SSE4.1).
struct MinimumImage {
  explicit MinimumImage(const Box& box)
      : lx(box.edge(0)), ly(box.edge(1)), lz(box.edge(2)), hx(0.5 * lx), hy(0.5 * ly), hz(0.5 * lz) {}
  double x(double d) const { return shift(d, lx, hx); }
  double y(double d) const { return shift(d, ly, hy); }
  double z(double d) const { return shift(d, lz, hz); }
  static double shift(double d, double l, double h) {
    d = d > h ? d - l : d;
    return d < -h ? d + l : d;
  }
  double lx, ly, lz, hx, hy, hz;
};

/// Wraps a coordinate that left [0, L) by less than L back into [0, L).
inline double wrap_once(double x, double l) {
  x = x >= l ? x - l : x;
  x = x < 0.0 ? x + l : x;
  return x >= l ? 0.0 : x;  // x + l may round up to l for a tiny negative x
}

}  // namespace jamlines::producer
