// near_list: the filter of the Verlet list into the near list (near_list.hpp).
#include "producer/near_list.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/core.h>

#include "producer/avx512_lanes.hpp"
#include "producer/periodic.hpp"

namespace jamlines::producer {

NearList::NearList(double shell) : shell_(shell), built_shell_(shell) {}  // --near-shell: run_setup.cpp

void NearList::prepare(std::size_t n, double shell) {
  if (shell == 0.0) shell = shell_;
  if (!(shell >= shell_ && std::isfinite(shell)))
    throw std::invalid_argument(fmt::format("a near-list build's shell must be at least {}, got {}", shell_, shell));
  built_shell_ = shell;
  if (x1_.size() != n) x1_.assign(n, 0.0), y1_.assign(n, 0.0), z1_.assign(n, 0.0);
}

namespace {

/// Appends particle i's listed pairs within r_i + r_j + shell to owner/partner[m..] and
/// returns the new count (both arrays need 8 entries of room past the list's length).
/// Always with the minimum image: correct for every particle, and the filter runs once in
/// several steps.
#if defined(__AVX512F__) && defined(__AVX512VL__)
JAMLINES_AVX512_BEGIN  // GCC 12 header warnings (avx512_lanes.hpp)
inline std::size_t filter_particle(const Packed4* records, const MinimumImage& mi, double shell, std::uint32_t i,
                                   const std::uint32_t* __restrict nb, std::uint32_t cnt,
                                   std::uint32_t* __restrict owner, std::uint32_t* __restrict partner, std::size_t m) {
  const double* base = records[0].v;
  const double* pi = records[i].v;
  const __m512d pix = _mm512_set1_pd(pi[0]), piy = _mm512_set1_pd(pi[1]), piz = _mm512_set1_pd(pi[2]);
  const __m512d pir = _mm512_set1_pd(pi[3]), sh = _mm512_set1_pd(shell);
  const __m512d lx = _mm512_set1_pd(mi.lx), ly = _mm512_set1_pd(mi.ly), lz = _mm512_set1_pd(mi.lz);
  const __m512d hx = _mm512_set1_pd(mi.hx), hy = _mm512_set1_pd(mi.hy), hz = _mm512_set1_pd(mi.hz);
  const __m512d nhx = _mm512_set1_pd(-mi.hx), nhy = _mm512_set1_pd(-mi.hy), nhz = _mm512_set1_pd(-mi.hz);
  const __m256i own = _mm256_set1_epi32(static_cast<int>(i));
  for (std::uint32_t k = 0; k < cnt; k += 8) {
    const std::uint32_t left = cnt - k;
    const __mmask8 live = left >= 8 ? static_cast<__mmask8>(0xff) : static_cast<__mmask8>((1u << left) - 1u);
    const __m256i jj = _mm256_maskz_loadu_epi32(live, nb + k);  // dead lanes: index 0, a valid record
    alignas(32) std::uint32_t idx[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(idx), jj);
    const lanes::Records pj = lanes::load_records(base, idx);
    const __m512d dx = lanes::min_image(_mm512_sub_pd(pix, pj.x), lx, hx, nhx);
    const __m512d dy = lanes::min_image(_mm512_sub_pd(piy, pj.y), ly, hy, nhy);
    const __m512d dz = lanes::min_image(_mm512_sub_pd(piz, pj.z), lz, hz, nhz);
    const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
    const __m512d cut = _mm512_add_pd(_mm512_add_pd(pir, pj.r), sh);
    const __mmask8 keep = _mm512_mask_cmp_pd_mask(live, r2, _mm512_mul_pd(cut, cut), _CMP_LT_OQ);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(partner + m), _mm256_maskz_compress_epi32(keep, jj));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(owner + m), own);
    m += static_cast<std::size_t>(__builtin_popcount(keep));
  }
  return m;
}
JAMLINES_AVX512_END
#else
inline std::size_t filter_particle(const Packed4* records, const MinimumImage& mi, double shell, std::uint32_t i,
                                   const std::uint32_t* __restrict nb, std::uint32_t cnt,
                                   std::uint32_t* __restrict owner, std::uint32_t* __restrict partner, std::size_t m) {
  const double* pi = records[i].v;
  for (std::uint32_t k = 0; k < cnt; ++k) {
    const std::uint32_t j = nb[k];
    const double* pj = records[j].v;
    const double dx = mi.x(pi[0] - pj[0]), dy = mi.y(pi[1] - pj[1]), dz = mi.z(pi[2] - pj[2]);
    const double cut = (pi[3] + pj[3]) + shell;
    owner[m] = i, partner[m] = j;  // written always, kept when it counts (no branch)
    m += (dx * dx + dy * dy) + dz * dz < cut * cut ? 1u : 0u;
  }
  return m;
}
#endif

}  // namespace

void NearList::build(const PairForceInput& in, const NeighborList& list) {
  const std::size_t n = in.n;
  if (owner_.size() < list.pairs() + 8) owner_.resize(list.pairs() + list.pairs() / 4 + 16), partner_.resize(owner_.size());
  chunk_end_.clear();
  chunk_seg_end_.clear();
  seg_owner_.clear();
  seg_end_.clear();
  const MinimumImage mi(in.box);
  std::uint32_t* owner = owner_.data();
  std::uint32_t* partner = partner_.data();
  std::size_t m = 0, chunk_begin = 0;
  // The rows in the half list's order, so that the pair loop adds in the same order
  // whichever list it runs over.
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t before = m;
    const auto row = static_cast<std::uint32_t>(i);
    m = filter_particle(in.position, mi, built_shell_, row, list.neighbors(i), list.count(i), owner, partner, m);
    if (m > before) {
      seg_owner_.push_back(row);
      seg_end_.push_back(static_cast<std::uint32_t>(m));
    }
    if (m - chunk_begin >= kChunkPairs) {
      chunk_end_.push_back(static_cast<std::uint32_t>(m));
      chunk_seg_end_.push_back(static_cast<std::uint32_t>(seg_end_.size()));
      chunk_begin = m;
    }
  }
  take_reference(in, list);
  if (m > chunk_begin || chunk_end_.empty()) {
    chunk_end_.push_back(static_cast<std::uint32_t>(m));
    chunk_seg_end_.push_back(static_cast<std::uint32_t>(seg_end_.size()));
  }
  pairs_ = m;
  // Readable (valid particle 0) past the end, for the pair loop's last vector.
  for (std::size_t k = m; k < m + 8; ++k) owner[k] = 0, partner[k] = 0;
  edges1_ = in.box.edges();
  ++builds_;
}

void NearList::take_reference(const PairForceInput& in, const NeighborList& list) {
  const MinimumImage mi(in.box);
  const Vec3& e = in.box.edges();
  const Vec3& e0 = list.ref_edges();
  const double ax = e[0] / e0[0], ay = e[1] / e0[1], az = e[2] / e0[2];
  const double* x0 = list.ref_x().data();
  const double* y0 = list.ref_y().data();
  const double* z0 = list.ref_z().data();
  double offset2 = 0.0;
  for (std::size_t i = 0; i < in.n; ++i) {
    const double px = in.position[i].v[0], py = in.position[i].v[1], pz = in.position[i].v[2];
    x1_[i] = px, y1_[i] = py, z1_[i] = pz;
    const double ox = mi.x(px - ax * x0[i]), oy = mi.y(py - ay * y0[i]), oz = mi.z(pz - az * z0[i]);
    offset2 = std::max(offset2, ox * ox + oy * oy + oz * oz);
  }
  offset2_ = offset2;
}

}  // namespace jamlines::producer
