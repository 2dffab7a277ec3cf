// morton: the Morton (Z-order) key of a position, for orders in which particles close in
// space get close indices.
#pragma once

#include <cmath>
#include <cstdint>

namespace jamlines::producer {

/// Spreads the low 21 bits of v to every third bit (for a 63-bit Morton code).
inline std::uint64_t spread3(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

/// The key of (x, y, z) on a 2^21 grid per axis over [0, lx) x [0, ly) x [0, lz)
/// (coordinates outside are clamped to the first or last cell).
inline std::uint64_t morton_key(double x, double y, double z, double lx, double ly, double lz) {
  auto cell = [](double c, double l) {
    const double q = std::floor(c * (static_cast<double>(1u << 21) / l));
    return static_cast<std::uint64_t>(q < 0.0 ? 0.0 : (q > 2097151.0 ? 2097151.0 : q));
  };
  return spread3(cell(x, lx)) | spread3(cell(y, ly)) << 1 | spread3(cell(z, lz)) << 2;
}

}  // namespace jamlines::producer
