// avx512_lanes: AVX-512 pieces shared by the pair loop (pair_forces.cpp) and the list
// search (neighbor_list.cpp): eight packed (x, y, z, r) records transposed into lanes, the
// minimum image per lane, and Lanes8, eight doubles with the operations the contact law
// (contact_model.hpp) is written in. Only with AVX-512F and VL (JAMLINES_NATIVE on such a
// machine).
#pragma once

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>

#include <cstddef>
#include <cstdint>

// GCC 12's own intrinsic headers pass _mm512_undefined_pd() (a variable initialised with
// itself) as the unused source of insertf64x4 and unpack*_pd; inlined into our code, that
// warns "may be used uninitialized" inside the header. Nothing of ours is uninitialised.
// Files that include this header keep the warning off around their AVX-512 functions.
#if defined(__GNUC__) && !defined(__clang__)
#define JAMLINES_AVX512_BEGIN _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic ignored \"-Wmaybe-uninitialized\"")
#define JAMLINES_AVX512_END _Pragma("GCC diagnostic pop")
#else
#define JAMLINES_AVX512_BEGIN
#define JAMLINES_AVX512_END
#endif

JAMLINES_AVX512_BEGIN
namespace jamlines::producer::lanes {

/// Eight records as lanes: lane l holds record l.
struct Records {
  __m512d x, y, z, r;
};

/// Two 4-double records as one 8-lane vector (lo in lanes 0-3, hi in 4-7).
inline __m512d join(__m256d lo, __m256d hi) { return _mm512_insertf64x4(_mm512_castpd256_pd512(lo), hi, 1); }

/// a01 holds records 0 and 1 (x0 y0 z0 r0 x1 y1 z1 r1), a23 records 2 and 3, and so on.
/// Four unpacks and four two-source permutes; loading the records and transposing them is
/// cheaper than four gathers: a gather fetches its eight elements one at a time (32 element
/// loads in all), the records come in eight 32-byte loads (producer/README_producer.md).
inline Records transpose(__m512d a01, __m512d a23, __m512d a45, __m512d a67) {
  const __m512d t0 = _mm512_unpacklo_pd(a01, a23);  // x0 x2 z0 z2 x1 x3 z1 z3
  const __m512d t1 = _mm512_unpackhi_pd(a01, a23);  // y0 y2 r0 r2 y1 y3 r1 r3
  const __m512d t2 = _mm512_unpacklo_pd(a45, a67);  // x4 x6 z4 z6 x5 x7 z5 z7
  const __m512d t3 = _mm512_unpackhi_pd(a45, a67);  // y4 y6 r4 r6 y5 y7 r5 r7
  const __m512i even = _mm512_setr_epi64(0, 4, 1, 5, 8, 12, 9, 13), odd = _mm512_setr_epi64(2, 6, 3, 7, 10, 14, 11, 15);
  return Records{_mm512_permutex2var_pd(t0, even, t2), _mm512_permutex2var_pd(t1, even, t3),
                 _mm512_permutex2var_pd(t0, odd, t2), _mm512_permutex2var_pd(t1, odd, t3)};
}

/// Records idx[0..7] of a packed (x, y, z, r) array (32-byte aligned records) as lanes:
/// eight 32-byte loads and transpose().
inline Records load_records(const double* base, const std::uint32_t* idx) {
  auto rec = [&](int l) { return _mm256_load_pd(base + 4 * static_cast<std::size_t>(idx[l])); };
  return transpose(join(rec(0), rec(1)), join(rec(2), rec(3)), join(rec(4), rec(5)), join(rec(6), rec(7)));
}

/// Record a[l] minus record b[l] of a packed array, l = 0..7, as lanes: each difference
/// taken as one 4-vector subtraction (the same bits as component by component), then
/// transposed.
inline Records load_differences(const double* base, const std::uint32_t* a, const std::uint32_t* b) {
  __m256d d[8];
  for (int l = 0; l < 8; ++l)
    d[l] = _mm256_sub_pd(_mm256_load_pd(base + 4 * static_cast<std::size_t>(a[l])),
                         _mm256_load_pd(base + 4 * static_cast<std::size_t>(b[l])));
  return transpose(join(d[0], d[1]), join(d[2], d[3]), join(d[4], d[5]), join(d[6], d[7]));
}

/// MinimumImage::shift (periodic.hpp) in every lane, with the same bits: d > h ? d - l : d,
/// then d < -h ? d + l : d. neg_h = -h.
inline __m512d min_image(__m512d d, __m512d l, __m512d h, __m512d neg_h) {
  d = _mm512_mask_sub_pd(d, _mm512_cmp_pd_mask(d, h, _CMP_GT_OQ), d, l);
  return _mm512_mask_add_pd(d, _mm512_cmp_pd_mask(d, neg_h, _CMP_LT_OQ), d, l);
}

/// Eight doubles as one value of the contact law's templates (contact_model.hpp): each
/// operator is the one IEEE operation of double in every lane, so an instantiation with
/// Lanes8 gives, lane by lane, the bits of the one with double (value_ops.hpp).
struct Lanes8 {
  __m512d v;
  Lanes8() = default;
  explicit Lanes8(__m512d x) : v(x) {}
  explicit Lanes8(double x) : v(_mm512_set1_pd(x)) {}
};
inline Lanes8 operator+(Lanes8 a, Lanes8 b) { return Lanes8(_mm512_add_pd(a.v, b.v)); }
inline Lanes8 operator-(Lanes8 a, Lanes8 b) { return Lanes8(_mm512_sub_pd(a.v, b.v)); }
inline Lanes8 operator*(Lanes8 a, Lanes8 b) { return Lanes8(_mm512_mul_pd(a.v, b.v)); }
inline Lanes8 operator/(Lanes8 a, Lanes8 b) { return Lanes8(_mm512_div_pd(a.v, b.v)); }
/// -a as a sign flip, as for double (0 - a would give +0 for +0).
inline Lanes8 operator-(Lanes8 a) { return Lanes8(_mm512_xor_pd(a.v, _mm512_set1_pd(-0.0))); }
inline Lanes8 sqrt(Lanes8 a) { return Lanes8(_mm512_sqrt_pd(a.v)); }
/// A comparison's result per lane (the bool of the double instantiation).
struct Mask8 {
  __mmask8 m;
};
inline Mask8 operator!(Mask8 a) { return Mask8{static_cast<__mmask8>(~a.m)}; }
/// Comparisons as double's: ordered and false for a NaN, except != (true for a NaN).
inline Mask8 operator>(Lanes8 a, Lanes8 b) { return Mask8{_mm512_cmp_pd_mask(a.v, b.v, _CMP_GT_OQ)}; }
inline Mask8 operator<(Lanes8 a, Lanes8 b) { return Mask8{_mm512_cmp_pd_mask(a.v, b.v, _CMP_LT_OQ)}; }
inline Mask8 operator==(Lanes8 a, Lanes8 b) { return Mask8{_mm512_cmp_pd_mask(a.v, b.v, _CMP_EQ_OQ)}; }
inline Mask8 operator!=(Lanes8 a, Lanes8 b) { return Mask8{_mm512_cmp_pd_mask(a.v, b.v, _CMP_NEQ_UQ)}; }
/// m ? a : b lane by lane.
inline Lanes8 select(Mask8 m, Lanes8 a, Lanes8 b) { return Lanes8(_mm512_mask_blend_pd(m.m, b.v, a.v)); }
/// max(x, 0), +0 for a NaN.
inline Lanes8 positive_part(Lanes8 x) {
  return Lanes8(_mm512_maskz_mov_pd(_mm512_cmp_pd_mask(x.v, _mm512_setzero_pd(), _CMP_GT_OQ), x.v));
}
/// |x| (clears the sign bit, as std::fabs).
inline Lanes8 magnitude(Lanes8 x) { return Lanes8(_mm512_abs_pd(x.v)); }

}  // namespace jamlines::producer::lanes
JAMLINES_AVX512_END

#endif
