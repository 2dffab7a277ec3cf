// value_ops: the few operations the contact law (contact_model.hpp) is written in, for
// double: selects as plain ternaries, so that the pair loop's `#pragma omp simd` vectorises
// them. avx512_lanes.hpp has the same operations on eight lanes (lanes::Lanes8).
#pragma once

#include <cmath>

namespace jamlines::producer {

/// m ? a : b (both computed: no branch).
inline double select(bool m, double a, double b) { return m ? a : b; }

/// max(x, 0), +0 for a NaN.
inline double positive_part(double x) { return x > 0.0 ? x : 0.0; }

/// |x|.
inline double magnitude(double x) { return std::fabs(x); }

}  // namespace jamlines::producer
