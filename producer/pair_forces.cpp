// pair_forces: the contact force loop over the half list's rows (neighbor_list.hpp) or the
// near list's chunks (near_list.hpp), in the same order of additions either way.
#include "producer/pair_forces.hpp"

#include <cstring>
#include <type_traits>

#include "producer/avx512_lanes.hpp"
#include "producer/near_list.hpp"
#include "producer/periodic.hpp"

namespace jamlines::producer {

namespace {

// One pair's arithmetic, written once for 4-wide vectors (GCC/Clang vector extensions:
// one AVX instruction per line where the target has AVX, two SSE2 ones otherwise). The
// order of every operation is fixed, so the result does not depend on the target.
typedef double v4d __attribute__((vector_size(32)));
typedef long long v4l __attribute__((vector_size(32)));

inline v4d load(const Packed4& p) {
  v4d a;
  std::memcpy(&a, p.v, sizeof a);
  return a;
}
inline void store(Packed4& p, v4d a) { std::memcpy(p.v, &a, sizeof a); }

/// Touching pairs of a batch of particles, as columns: the force pass runs over them as
/// vectors (8 pairs per AVX-512 instruction). A particle has only 2-4 touching pairs in
/// its half list, too few for a vector; a batch collects ~256 over consecutive particles.
/// One for the process (the producer runs one thread), grown when a longer list needs it:
/// no allocation in the step loop.
struct TouchBatch {
  static constexpr std::size_t kLanes = 8;
  static constexpr std::size_t kTarget = 256;  // pairs that trigger the force pass
  void reserve(std::size_t stride) {
    const std::size_t c = kTarget + stride + kLanes;  // a whole list always fits after a flush
    if (j.size() >= c) return;
    for (auto* col : {&dx, &dy, &dz, &rs, &r2, &dvx, &dvy, &dvz, &fx, &fy, &fz, &alpha, &fn, &r}) col->assign(c, 0.0);
    f4.assign(c, Packed4{});
    j.assign(c, 0u);
    i.assign(c, 0u);
    owner.assign(c, 0u);  // a near-list chunk (collect_flat) may have an owner per pair
    owner_end.assign(c, 0u);
  }
  std::vector<double> dx, dy, dz, rs, r2;  // separation x_i - x_j (minimum image), r_i + r_j, |x_ij|^2
  std::vector<double> dvx, dvy, dvz;       // v~_i - v~_j
  std::vector<double> fx, fy, fz;          // force on i
  Packed4Array f4;                         // the same as records (fx, fy, fz, 0), for pass 3
  std::vector<double> alpha, fn, r;        // for the trace sums
  std::vector<std::uint32_t> j, i;         // partner and owner of each pair
  std::vector<std::uint32_t> owner, owner_end;  // the batch's particles and the end of their pairs
  std::size_t pairs = 0, owners = 0;

  /// Pass 1's output columns, as pointers taken once per call (stores through them cannot
  /// move the vectors, which the compiler could not assume of b.dx.data() in a loop).
  struct Columns {
    double *dx, *dy, *dz, *rs, *r2;
    std::uint32_t *j, *i;
  };
  Columns columns() { return {dx.data(), dy.data(), dz.data(), rs.data(), r2.data(), j.data(), i.data()}; }

  /// Ends pass 1 over a near-list chunk (collect_flat) whose touching pairs end at m: the
  /// owners from the pairs' owner column, as close() would have recorded them particle by
  /// particle (pairs of one owner are consecutive), without a branch.
  void close_flat(std::size_t m) {
    std::uint32_t* __restrict bi = i.data();
    std::uint32_t* __restrict ow = owner.data();
    std::uint32_t* __restrict oe = owner_end.data();
    bi[m] = UINT32_MAX;  // a sentinel: the last pair ends its owner (room: reserve())
    std::size_t o = owners;
    for (std::size_t q = pairs; q < m; ++q) {
      ow[o] = bi[q];
      oe[o] = static_cast<std::uint32_t>(q + 1);
      o += bi[q + 1] != bi[q] ? 1u : 0u;
    }
    owners = o;
    pairs = m;
  }

  /// Ends pass 1 of a particle whose touching pairs now end at m: records it as an owner
  /// when it added any.
  void close(std::uint32_t particle, std::size_t m) {
    if (m == pairs) return;
    pairs = m;
    owner[owners] = particle;
    owner_end[owners] = static_cast<std::uint32_t>(m);
    ++owners;
  }
};

/// Pass 1's test of one pair (i, j) with records pi, pj: the separation x_i - x_j (with
/// Periodic, the minimum image; H's 4th lane keeps r_i - r_j unshifted) and the pair's
/// columns written at m without a branch (a branch on "touching" is mispredicted for a
/// third to half of the pairs); returns m + 1 when the pair touches during this step.
template <bool Periodic>
inline std::size_t append_pair(const TouchBatch::Columns& c, v4d pi, v4d pj, v4d L, v4d H, double margin,
                               std::uint32_t i, std::uint32_t j, std::size_t m) {
  v4d d = pi - pj;  // lanes: x_ij (3), r_i - r_j
  if constexpr (Periodic) {
    d = d - (v4d)((v4l)(d > H) & (v4l)L);
    d = d + (v4d)((v4l)(d < -H) & (v4l)L);
  }
  const v4d sq = d * d;
  const double r2 = (sq[0] + sq[1]) + sq[2];
  const double rsum = pi[3] + pj[3];
  const double cut = rsum + margin;
  c.dx[m] = d[0], c.dy[m] = d[1], c.dz[m] = d[2], c.rs[m] = rsum, c.r2[m] = r2, c.j[m] = j, c.i[m] = i;
  return m + (r2 < cut * cut ? 1u : 0u);
}

/// Pass 1 for particle i: every listed separation (i, j < i); the touching pairs are
/// appended to the batch's columns (append_pair). Periodic = false skips the minimum
/// image: valid when i lies at least r_i + r_max from every face, because then every
/// partner j that can touch i is its own nearest image (a pair that needed a shift is far
/// apart and contributes nothing), and the touching pairs get bit-identical separations
/// either way.
template <bool Periodic>
inline void collect(const PairForceInput& in, v4d L, v4d H, std::uint32_t i, const std::uint32_t* __restrict nb,
                    std::uint32_t cnt, TouchBatch& b) {
  const Packed4* __restrict P = in.position;
  const v4d pi = load(P[i]);
  const TouchBatch::Columns c = b.columns();
  std::size_t m = b.pairs;
  for (std::uint32_t k = 0; k < cnt; ++k)
    m = append_pair<Periodic>(c, pi, load(P[nb[k]]), L, H, in.touch_margin, i, nb[k], m);
  b.close(i, m);
}

#if defined(__AVX512F__) && defined(__AVX512VL__)
JAMLINES_AVX512_BEGIN  // GCC 12 header warnings (avx512_lanes.hpp)
/// Pass 1 with AVX-512, 8 listed pairs at a time: the partners' (x, y, z, r) loaded and
/// transposed into lanes, the same operations as collect() lane by lane (so the same
/// bits), and the touching pairs compressed into the batch's columns (in a register, then
/// a plain store: the columns have a vector of room past the last pair).
template <bool Periodic>
inline void collect_avx512(const PairForceInput& in, const Vec3& e, std::uint32_t i, const std::uint32_t* __restrict nb,
                           std::uint32_t cnt, TouchBatch& b) {
  const double* base = in.position[0].v;
  const double* pi = in.position[i].v;
  const __m512d pix = _mm512_set1_pd(pi[0]), piy = _mm512_set1_pd(pi[1]), piz = _mm512_set1_pd(pi[2]);
  const __m512d pir = _mm512_set1_pd(pi[3]), margin = _mm512_set1_pd(in.touch_margin);
  const __m512d lx = _mm512_set1_pd(e[0]), ly = _mm512_set1_pd(e[1]), lz = _mm512_set1_pd(e[2]);
  const __m512d hx = _mm512_set1_pd(0.5 * e[0]), hy = _mm512_set1_pd(0.5 * e[1]), hz = _mm512_set1_pd(0.5 * e[2]);
  const __m512d nhx = _mm512_set1_pd(-(0.5 * e[0])), nhy = _mm512_set1_pd(-(0.5 * e[1])), nhz = _mm512_set1_pd(-(0.5 * e[2]));
  const __m256i owner = _mm256_set1_epi32(static_cast<int>(i));
  std::size_t m = b.pairs;
  for (std::uint32_t k = 0; k < cnt; k += 8) {
    const std::uint32_t left = cnt - k;
    const __mmask8 live = left >= 8 ? static_cast<__mmask8>(0xff) : static_cast<__mmask8>((1u << left) - 1u);
    const __m256i jj = _mm256_maskz_loadu_epi32(live, nb + k);  // dead lanes: index 0, a valid particle
    // The partners' (x, y, z, r) as eight 32-byte loads, transposed into four vectors of
    // 8 lanes (lane l = partner k + l): cheaper than four gathers of the same data.
    alignas(32) std::uint32_t idx[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(idx), jj);
    const lanes::Records pj = lanes::load_records(base, idx);
    __m512d dx = _mm512_sub_pd(pix, pj.x), dy = _mm512_sub_pd(piy, pj.y), dz = _mm512_sub_pd(piz, pj.z);
    if constexpr (Periodic) {  // as collect()
      dx = lanes::min_image(dx, lx, hx, nhx), dy = lanes::min_image(dy, ly, hy, nhy), dz = lanes::min_image(dz, lz, hz, nhz);
    }
    const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
    const __m512d rsum = _mm512_add_pd(pir, pj.r);
    const __m512d cut = _mm512_add_pd(rsum, margin);
    const __mmask8 touch = _mm512_mask_cmp_pd_mask(live, r2, _mm512_mul_pd(cut, cut), _CMP_LT_OQ);
    if (touch == 0) continue;
    _mm512_storeu_pd(b.dx.data() + m, _mm512_maskz_compress_pd(touch, dx));
    _mm512_storeu_pd(b.dy.data() + m, _mm512_maskz_compress_pd(touch, dy));
    _mm512_storeu_pd(b.dz.data() + m, _mm512_maskz_compress_pd(touch, dz));
    _mm512_storeu_pd(b.rs.data() + m, _mm512_maskz_compress_pd(touch, rsum));
    _mm512_storeu_pd(b.r2.data() + m, _mm512_maskz_compress_pd(touch, r2));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(b.j.data() + m), _mm256_maskz_compress_epi32(touch, jj));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(b.i.data() + m), owner);
    m += static_cast<std::size_t>(__builtin_popcount(touch));
  }
  b.close(i, m);
}
JAMLINES_AVX512_END
#endif

/// Pass 1 over pairs [begin, end) of a near list (near_list.hpp): the same separations,
/// tests and columns as collect() for each pair (so the same bits), the owner's record
/// loaded per pair like the partner's, always with the minimum image (it leaves a
/// separation below half an edge unchanged, so an interior pair's bits are those of
/// collect<false>).
inline void collect_flat(const PairForceInput& in, v4d L, v4d H, const std::uint32_t* __restrict own,
                         const std::uint32_t* __restrict par, std::size_t begin, std::size_t end, TouchBatch& b) {
  const Packed4* __restrict P = in.position;
  const TouchBatch::Columns c = b.columns();
  std::size_t m = b.pairs;
  for (std::size_t k = begin; k < end; ++k)
    m = append_pair<true>(c, load(P[own[k]]), load(P[par[k]]), L, H, in.touch_margin, own[k], par[k], m);
  b.close_flat(m);
}

/// Pass 2's inputs that need the partners' records: dv = v~_i - v~_j of the batch's pairs
/// [q, m), as columns (one pair at a time; relative_velocities() below does 8).
inline void relative_velocities_from(const Packed4* __restrict V, TouchBatch& b, std::size_t q, std::size_t m) {
  for (; q < m; ++q) {
    const Packed4& vi = V[b.i[q]];
    const Packed4& vj = V[b.j[q]];
    b.dvx[q] = vi.v[0] - vj.v[0], b.dvy[q] = vi.v[1] - vj.v[1], b.dvz[q] = vi.v[2] - vj.v[2];
  }
}
/// Pass 2's force columns of pairs [q, m) as records (fx, fy, fz, 0) for pass 3 (one
/// 32-byte load per pair there instead of three scalar loads and two inserts).
inline void pack_forces_from(TouchBatch& b, std::size_t q, std::size_t m) {
  for (; q < m; ++q) b.f4[q] = Packed4{{b.fx[q], b.fy[q], b.fz[q], 0.0}};
}

/// relative_velocities_from(0, m); with AVX-512 8 pairs at a time: both velocities loaded
/// as 32-byte records and subtracted as 4-vectors, the 8 differences transposed into lanes
/// (the compiler turns pass 2's indexed loads into 6 scalar loads and inserts per pair,
/// where two record loads suffice). The same subtraction either way, so the same bits.
#if defined(__AVX512F__) && defined(__AVX512VL__)
JAMLINES_AVX512_BEGIN
inline void relative_velocities(const Packed4* __restrict V, TouchBatch& b, std::size_t m) {
  const std::uint32_t* __restrict bi = b.i.data();
  const std::uint32_t* __restrict bj = b.j.data();
  double* __restrict dvx = b.dvx.data();
  double* __restrict dvy = b.dvy.data();
  double* __restrict dvz = b.dvz.data();
  std::size_t q = 0;
  for (; q + 8 <= m; q += 8) {
    const lanes::Records t = lanes::load_differences(V[0].v, bi + q, bj + q);
    _mm512_storeu_pd(dvx + q, t.x);
    _mm512_storeu_pd(dvy + q, t.y);
    _mm512_storeu_pd(dvz + q, t.z);
  }
  relative_velocities_from(V, b, q, m);  // the last < 8 (lanes past m hold stale indices: not read)
}

/// pack_forces_from(0, m); with AVX-512 8 pairs at a time: unpacks and 128-bit shuffles
/// (the inverse of lanes::transpose without the 4th component).
/// Lanes x, y, z as eight records (x, y, z, 0) at out (32 doubles).
inline void store_records(__m512d x, __m512d y, __m512d z, double* __restrict out) {
  const __m512d zero = _mm512_setzero_pd();
  // 128-bit chunks: t0 = [x0 y0 | x2 y2 | x4 y4 | x6 y6], t1 = the same of 1, 3, 5, 7;
  // t2 = [z0 0 | z2 0 | ...], t3 = [z1 0 | ...]. Record k = [xy_k | z_k 0].
  const __m512d t0 = _mm512_unpacklo_pd(x, y), t1 = _mm512_unpackhi_pd(x, y);
  const __m512d t2 = _mm512_unpacklo_pd(z, zero), t3 = _mm512_unpackhi_pd(z, zero);
  const __m512d p04 = _mm512_shuffle_f64x2(t0, t2, 0x88), q15 = _mm512_shuffle_f64x2(t1, t3, 0x88);  // [xy0 xy4 z0 z4], [xy1 xy5 z1 z5]
  const __m512d p26 = _mm512_shuffle_f64x2(t0, t2, 0xdd), q37 = _mm512_shuffle_f64x2(t1, t3, 0xdd);  // [xy2 xy6 z2 z6], [xy3 xy7 z3 z7]
  _mm512_storeu_pd(out, _mm512_shuffle_f64x2(p04, q15, 0x88));       // records 0, 1
  _mm512_storeu_pd(out + 8, _mm512_shuffle_f64x2(p26, q37, 0x88));   // 2, 3
  _mm512_storeu_pd(out + 16, _mm512_shuffle_f64x2(p04, q15, 0xdd));  // 4, 5
  _mm512_storeu_pd(out + 24, _mm512_shuffle_f64x2(p26, q37, 0xdd));  // 6, 7
}

inline void pack_forces(TouchBatch& b, std::size_t m) {
  const double* __restrict fx = b.fx.data();
  const double* __restrict fy = b.fy.data();
  const double* __restrict fz = b.fz.data();
  double* __restrict out = b.f4.data()->v;
  std::size_t q = 0;
  for (; q + 8 <= m; q += 8) store_records(_mm512_loadu_pd(fx + q), _mm512_loadu_pd(fy + q), _mm512_loadu_pd(fz + q), out + 4 * q);
  pack_forces_from(b, q, m);
}
JAMLINES_AVX512_END
#else
inline void relative_velocities(const Packed4* __restrict V, TouchBatch& b, std::size_t m) {
  relative_velocities_from(V, b, 0, m);
}
inline void pack_forces(TouchBatch& b, std::size_t m) { pack_forces_from(b, 0, m); }
#endif

/// Passes 2 and 3 over the batch, then empties it. 2: the force of each touching pair, a
/// loop without dependences between pairs that the compiler turns into vector code (sqrt
/// and division, the expensive part, 8 pairs at a time with AVX-512); each lane does
/// exactly the scalar operations, so the result does not depend on the vector width.
/// Coincident centres (possible in the random start) get a fixed, antisymmetric direction
/// (1, 0, 0) by selects, so that pass 3 has no branch. 3: the sums, particle by particle
/// in the order of pass 1 and each particle's pairs in list order (ascending j): the same
/// sequence of additions as a loop over one pair at a time, which depends only on which
/// pairs touch. Forces on i are summed in registers and added to out[i]; each is
/// subtracted from out[j].
template <class Model, bool Observe>
inline void flush(const PairForceInput& in, const typename Model::Params& prm, TouchBatch& b, Packed4* __restrict out,
                  ContactSums* __restrict row_sums) {
  const std::size_t m = b.pairs;
  if (m == 0) return;
  relative_velocities(in.velocity, b, m);
  const double rate = in.strain_rate;
  const double* __restrict bx = b.dx.data();
  const double* __restrict by = b.dy.data();
  const double* __restrict bz = b.dz.data();
  const double* __restrict brs = b.rs.data();
  const double* __restrict br2 = b.r2.data();
  const double* __restrict dvx = b.dvx.data();
  const double* __restrict dvy = b.dvy.data();
  const double* __restrict dvz = b.dvz.data();
  const std::uint32_t* __restrict bj = b.j.data();
  double* __restrict ofx = b.fx.data();
  double* __restrict ofy = b.fy.data();
  double* __restrict ofz = b.fz.data();
  double* __restrict oal = b.alpha.data();
  double* __restrict ofn = b.fn.data();
  double* __restrict orr = b.r.data();
#pragma omp simd
  for (std::size_t q = 0; q < m; ++q) {
    const auto f = Model::pair_force(prm, bx[q], by[q], bz[q], brs[q], br2[q], dvx[q], dvy[q], dvz[q], rate);
    ofx[q] = f.fx, ofy[q] = f.fy, ofz[q] = f.fz;
    if constexpr (Observe) oal[q] = f.alpha, ofn[q] = f.fn, orr[q] = f.r;
  }
  // The direction (1, 0, 0) above is from the smaller index to the larger: every pair is
  // computed in the row of its larger index (neighbor_list.hpp).
  pack_forces(b, m);
  const Packed4* __restrict F = b.f4.data();
  std::size_t q = 0;
  for (std::size_t o = 0; o < b.owners; ++o) {
    const std::uint32_t i = b.owner[o];
    const std::size_t qe = b.owner_end[o];
    v4d fi = {0.0, 0.0, 0.0, 0.0};
    ContactSums rs;
    for (; q < qe; ++q) {
      const std::uint32_t j = bj[q];
      const v4d f = load(F[q]);
      if constexpr (Observe) {
        const double alpha = oal[q];
        if (alpha > 0.0) {
          const double elastic = Model::spring_force(prm, alpha);
          ++rs.contacts;
          rs.potential_energy += Model::spring_energy(prm, alpha);
          rs.virial += elastic * orr[q];
          rs.virial_damping += (ofn[q] - elastic) * orr[q];
        }
      }
      fi += f;
      store(out[j], load(out[j]) - f);
    }
    store(out[i], load(out[i]) + fi);
    if constexpr (Observe) row_sums[i] = rs;  // a pair is counted in the row of its larger index
  }
  b.pairs = 0;
  b.owners = 0;
}

/// The half list's rows, in index order.
template <class Model, bool Observe>
void pair_loop(const PairForceInput& in, const NeighborList& list, const typename Model::Params& prm,
               Packed4* __restrict out, ContactSums* __restrict row_sums) {
  static TouchBatch batch;
  TouchBatch& b = batch;
  b.reserve(list.stride());
  b.pairs = b.owners = 0;
  const Vec3& e = in.box.edges();
  const v4d L = {e[0], e[1], e[2], 0.0};
  const v4d H = {0.5 * e[0], 0.5 * e[1], 0.5 * e[2], 1e300};
  const Packed4* __restrict P = in.position;
  for (std::size_t i = 0; i < in.n; ++i) {
    // Interior particles (most of them) need no minimum image.
    const auto ii = static_cast<std::uint32_t>(i);
    const double c = P[ii].v[3] + in.r_max + in.touch_margin;
    const double* x = P[ii].v;
    const bool interior = x[0] >= c && x[0] <= e[0] - c && x[1] >= c && x[1] <= e[1] - c && x[2] >= c &&
                          x[2] <= e[2] - c;
#if defined(__AVX512F__) && defined(__AVX512VL__)
    (void)L, (void)H;
    if (interior)
      collect_avx512<false>(in, e, ii, list.neighbors(i), list.count(i), b);
    else
      collect_avx512<true>(in, e, ii, list.neighbors(i), list.count(i), b);
#else
    if (interior)
      collect<false>(in, L, H, ii, list.neighbors(i), list.count(i), b);
    else
      collect<true>(in, L, H, ii, list.neighbors(i), list.count(i), b);
#endif
    if (b.pairs >= TouchBatch::kTarget || b.owners == TouchBatch::kTarget)
      flush<Model, Observe>(in, prm, b, out, row_sums);
  }
  flush<Model, Observe>(in, prm, b, out, row_sums);
}

#if defined(__AVX512F__) && defined(__AVX512VL__)
JAMLINES_AVX512_BEGIN
/// One chunk of a near list (near_list.hpp) in one pass of 8 pairs per vector: pass 1's
/// separations and test, pass 2's force (relative velocity, overlap, dashpot: the
/// operations of flush(), lane by lane), zero for a pair that does not touch, packed into
/// records; then pass 3 over the chunk's owners as the near list segments them. A pair
/// that does not touch adds exactly +0 to its two sums, which changes no sum (a sum
/// started at +0 is never -0), so every force and sum has the bits of the batched loop.
template <bool Observe>
inline void near_chunk_avx512(const PairForceInput& in, const ContactModel::Params& prm, const NearList& near,
                              std::size_t c, TouchBatch& b, Packed4* __restrict out, ContactSums* __restrict row_sums) {
  const std::vector<std::uint32_t>& ends = near.chunk_ends();
  const std::size_t begin = c == 0 ? 0 : ends[c - 1], end = ends[c];
  const std::uint32_t* __restrict own = near.owner();
  const std::uint32_t* __restrict par = near.partner();
  const double* pos = in.position[0].v;
  const double* vel = in.velocity[0].v;
  const Vec3& e = in.box.edges();
  const __m512d margin = _mm512_set1_pd(in.touch_margin);
  using lanes::Lanes8;
  const Lanes8 rate(in.strain_rate);
  const __m512d lx = _mm512_set1_pd(e[0]), ly = _mm512_set1_pd(e[1]), lz = _mm512_set1_pd(e[2]);
  const __m512d hx = _mm512_set1_pd(0.5 * e[0]), hy = _mm512_set1_pd(0.5 * e[1]), hz = _mm512_set1_pd(0.5 * e[2]);
  const __m512d nhx = _mm512_set1_pd(-(0.5 * e[0])), nhy = _mm512_set1_pd(-(0.5 * e[1])), nhz = _mm512_set1_pd(-(0.5 * e[2]));
  double* __restrict f4 = b.f4.data()->v;
  double* __restrict oal = b.alpha.data();
  double* __restrict ofn = b.fn.data();
  double* __restrict orr = b.r.data();
  for (std::size_t k = begin; k < end; k += 8) {
    const std::size_t left = end - k;
    const __mmask8 live = left >= 8 ? static_cast<__mmask8>(0xff) : static_cast<__mmask8>((1u << left) - 1u);
    alignas(32) std::uint32_t ia[8], ja[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(ia), _mm256_maskz_loadu_epi32(live, own + k));  // dead lanes: record 0
    _mm256_store_si256(reinterpret_cast<__m256i*>(ja), _mm256_maskz_loadu_epi32(live, par + k));
    const lanes::Records pi = lanes::load_records(pos, ia), pj = lanes::load_records(pos, ja);
    const __m512d dx = lanes::min_image(_mm512_sub_pd(pi.x, pj.x), lx, hx, nhx);
    const __m512d dy = lanes::min_image(_mm512_sub_pd(pi.y, pj.y), ly, hy, nhy);
    const __m512d dz = lanes::min_image(_mm512_sub_pd(pi.z, pj.z), lz, hz, nhz);
    const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
    const __m512d rsum = _mm512_add_pd(pi.r, pj.r);
    const __m512d cut = _mm512_add_pd(rsum, margin);
    const __mmask8 touch = _mm512_mask_cmp_pd_mask(live, r2, _mm512_mul_pd(cut, cut), _CMP_LT_OQ);
    const lanes::Records v = lanes::load_differences(vel, ia, ja);  // v~_i - v~_j, as relative_velocities()
    // flush()'s pass 2, lane by lane.
    const auto f = ContactModel::pair_force(prm, Lanes8(dx), Lanes8(dy), Lanes8(dz), Lanes8(rsum), Lanes8(r2),
                                            Lanes8(v.x), Lanes8(v.y), Lanes8(v.z), rate);
    const __m512d fx = _mm512_maskz_mov_pd(touch, f.fx.v), fy = _mm512_maskz_mov_pd(touch, f.fy.v);
    const __m512d fz = _mm512_maskz_mov_pd(touch, f.fz.v);
    store_records(fx, fy, fz, f4 + 4 * (k - begin));
    if constexpr (Observe) {
      _mm512_storeu_pd(oal + (k - begin), _mm512_maskz_mov_pd(touch, f.alpha.v));
      _mm512_storeu_pd(ofn + (k - begin), f.fn.v);
      _mm512_storeu_pd(orr + (k - begin), f.r.v);
    }
  }
  // Pass 3 as in flush(), over the chunk's owners.
  const std::uint32_t* __restrict seg_owner = near.segment_owner();
  const std::uint32_t* __restrict seg_end = near.segment_end();
  const std::vector<std::uint32_t>& seg_ends = near.chunk_segment_ends();
  const std::size_t s0 = c == 0 ? 0 : seg_ends[c - 1], s1 = seg_ends[c];
  const Packed4* __restrict F = b.f4.data() - begin;
  std::size_t q = begin;
  for (std::size_t sg = s0; sg < s1; ++sg) {
    const std::uint32_t i = seg_owner[sg];
    const std::size_t qe = seg_end[sg];
    v4d fi = {0.0, 0.0, 0.0, 0.0};
    ContactSums rs;
    for (; q < qe; ++q) {
      const std::uint32_t j = par[q];
      const v4d f = load(F[q]);
      if constexpr (Observe) {
        const double a = oal[q - begin];  // 0 for a pair that does not touch
        if (a > 0.0) {
          const double elastic = ContactModel::spring_force(prm, a);
          ++rs.contacts;
          rs.potential_energy += ContactModel::spring_energy(prm, a);
          rs.virial += elastic * orr[q - begin];
          rs.virial_damping += (ofn[q - begin] - elastic) * orr[q - begin];
        }
      }
      fi += f;
      store(out[j], load(out[j]) - f);
    }
    store(out[i], load(out[i]) + fi);
    if constexpr (Observe) row_sums[i] = rs;  // flush()'s rule: counted in the row of the larger index
  }
}
JAMLINES_AVX512_END
#endif

/// pair_loop() over the near list instead, chunk by chunk: with AVX-512 each chunk
/// in one pass (near_chunk_avx512), otherwise pass 1 over the chunk into a batch and
/// flush(). Chunks end at particle boundaries, as pair_loop's flushes do, so each out[]
/// record sees the same sequence of additions.
template <class Model, bool Observe>
void pair_loop_near(const PairForceInput& in, const NeighborList& list, const NearList& near,
                    const typename Model::Params& prm, Packed4* __restrict out, ContactSums* __restrict row_sums) {
  static_assert(NearList::kChunkPairs <= TouchBatch::kTarget, "a chunk must fit a batch");
  static TouchBatch batch;
  TouchBatch& b = batch;
  b.reserve(list.stride());
  b.pairs = b.owners = 0;
  const Vec3& e = in.box.edges();
  const std::uint32_t* own = near.owner();
  const std::uint32_t* par = near.partner();
  const std::vector<std::uint32_t>& ends = near.chunk_ends();
  for (std::size_t c = 0; c < ends.size(); ++c) {
    const std::size_t begin = c == 0 ? 0 : ends[c - 1], end = ends[c];
#if defined(__AVX512F__) && defined(__AVX512VL__)
    if constexpr (std::is_same_v<Model, ContactModel>) {  // the one-pass kernel instantiates ContactModel's law in lanes
      near_chunk_avx512<Observe>(in, prm, near, c, b, out, row_sums);
      continue;
    }
#endif
    const v4d L = {e[0], e[1], e[2], 0.0};
    const v4d H = {0.5 * e[0], 0.5 * e[1], 0.5 * e[2], 1e300};
    collect_flat(in, L, H, own, par, begin, end, b);
    flush<Model, Observe>(in, prm, b, out, row_sums);
  }
}

}  // namespace

void contact_forces_rows(const PairForceInput& in, const NeighborList& list, const ContactModel::Params& model,
                         Packed4* out, ContactSums* row_sums, const NearList* near, bool zeroed) {
  if (!zeroed) std::memset(static_cast<void*>(out), 0, in.n * sizeof(Packed4));
  if (row_sums) std::fill(row_sums, row_sums + in.n, ContactSums{});  // a row without touching pairs writes none
  if (near) {
    if (row_sums)
      pair_loop_near<ContactModel, true>(in, list, *near, model, out, row_sums);
    else
      pair_loop_near<ContactModel, false>(in, list, *near, model, out, nullptr);
  } else if (row_sums) {
    pair_loop<ContactModel, true>(in, list, model, out, row_sums);
  } else {
    pair_loop<ContactModel, false>(in, list, model, out, nullptr);
  }
}

ContactSums sum_rows(const ContactSums* row_sums, std::size_t n) {
  ContactSums sums;
  for (std::size_t i = 0; i < n; ++i) {  // index order
    const ContactSums& s = row_sums[i];
    sums.potential_energy += s.potential_energy;
    sums.virial += s.virial;
    sums.virial_damping += s.virial_damping;
    sums.contacts += s.contacts;
  }
  return sums;
}

void contact_forces(const PairForceInput& in, const NeighborList& list, const ContactModel::Params& model,
                    Packed4Array& out, ContactSums* sums, const NearList* near) {
  out.resize(in.n);
  std::vector<ContactSums> rows(sums ? in.n : 0);
  contact_forces_rows(in, list, model, out.data(), sums ? rows.data() : nullptr, near, false);
  if (sums) *sums = sum_rows(rows.data(), in.n);
}

}  // namespace jamlines::producer
