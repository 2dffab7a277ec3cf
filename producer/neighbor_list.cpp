// neighbor_list: the size-aware Verlet list build and its rebuild criterion.
#include "producer/neighbor_list.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <fmt/core.h>
#include <stdexcept>

#include "producer/avx512_lanes.hpp"
#include "producer/periodic.hpp"

namespace jamlines::producer {

namespace {
constexpr int kMaxReach = 8;  // cells each way that a search stencil holds
}  // namespace

NeighborList::NeighborList(double skin, LargeSmallSide side) : skin_(skin), side_(side) {}  // --skin: run_setup.cpp

namespace {
/// The expected cost of one culled search of radius `cut` in grid g holding `count`
/// particles, from a particle at a cell centre: 4 per row of cells (one slot range) plus
/// 1 per candidate (see search_in below).
double search_cost(const CellGrid& g, double cut, double count) {
  double low2[3][2 * kMaxReach + 1];
  int m[3];
  for (int a = 0; a < 3; ++a) {
    const int reach = std::min(kMaxReach, g.reach(a, cut));
    const bool whole = 2 * reach + 1 >= g.cells(a);
    m[a] = whole ? g.cells(a) : 2 * reach + 1;
    for (int k = 0; k < m[a]; ++k) {
      const double d = whole ? 0.0 : (std::abs(k - reach) - 0.5) * g.cell_edge(a);
      low2[a][k] = d > 0.0 ? d * d : 0.0;
    }
  }
  double rows = 0.0, cells = 0.0;
  for (int c = 0; c < m[2]; ++c)
    for (int b = 0; b < m[1]; ++b) {
      const double yz = low2[2][c] + low2[1][b];
      if (!(yz < cut * cut)) continue;
      rows += 1.0;
      for (int k = 0; k < m[0]; ++k) cells += low2[0][k] + yz < cut * cut ? 1.0 : 0.0;
    }
  return 4.0 * rows + cells * count / static_cast<double>(g.cell_count());
}
}  // namespace

void NeighborList::build(const Particles& p, const Box& box) {
  const std::size_t n = p.size();
  const std::size_t nl = p.n_large;
  has_[0] = nl > 0;
  has_[1] = n > nl;
  rmax_[0] = rmax_[1] = 0.0;
  for (std::size_t i = 0; i < n; ++i) rmax_[i < nl ? 0 : 1] = std::max(rmax_[i < nl ? 0 : 1], p.radius[i]);
  // Minimum image needs every cutoff below half of every edge.
  const double rm = std::max(rmax_[0], rmax_[1]);
  for (int a = 0; a < 3; ++a)
    if (box.edge(a) < 2.0 * (2.0 * rm + skin_))
      throw std::invalid_argument(fmt::format(
          "box edge {:.4g} is below twice the contact cutoff {:.4g} (2 r_max + skin): too few particles "
          "(--n) for the minimum-image convention",
          box.edge(a), 2.0 * rm + skin_));
  const double* r = p.radius.data();
  if (has_[0]) grid_[0].build(p.x.data(), p.y.data(), p.z.data(), r, 0, nl, box, 2.0 * rmax_[0] + skin_);
  // Small cells no finer than the large-small cutoff over the stencil's reach (only
  // delta below ~0.06 with many small particles comes near it), so that a search from a
  // large particle never needs more cells than a stencil holds.
  if (has_[1])
    grid_[1].build(p.x.data(), p.y.data(), p.z.data(), r, nl, n, box,
                   std::max(2.0 * rmax_[1] + skin_, (rmax_[0] + rmax_[1] + skin_) / (kMaxReach - 0.5)));
  // Large-small pairs: search from the cheaper side. From each small particle, the 27
  // large cells around it; from each large particle, the small cells within
  // r_L + r_S + skin (many, but few large particles when delta is small).
  ls_from_large_ = false;
  if (has_[0] && has_[1]) {
    const double cut = rmax_[0] + rmax_[1] + skin_;
    // Cost in units of one candidate test (8 per vector instruction): a row of cells (one
    // slot range) costs ~4, a candidate ~1 from either side, a pair found from the large
    // side ~5 more (a count and a write into another particle's list), and the large
    // side's search 1.3x more again (the weights fit the build times that
    // bench/step_from_checkpoint --builds gives for both sides over delta = 0.15-0.73).
    const double c_large =
        1.3 * (static_cast<double>(nl) * search_cost(grid_[1], cut, static_cast<double>(n - nl)) +
               5.0 * static_cast<double>(nl) * static_cast<double>(n - nl) / box.volume() * (4.0 / 3.0) *
                   std::numbers::pi * (cut * cut * cut - rmax_[0] * rmax_[0] * rmax_[0]));
    const double c_small = static_cast<double>(n - nl) * search_cost(grid_[0], cut, static_cast<double>(nl));
    ls_from_large_ = side_ == LargeSmallSide::Auto ? c_large < c_small : side_ == LargeSmallSide::FromLarge;
  }
  count_.resize(n);
  if (nb_.size() < n * stride_) nb_.resize(n * stride_);
  for (;;) {
    const std::size_t need = fill(p, box);
    if (need <= stride_) break;
    stride_ = (need + 7) / 8 * 8 + 8;  // grow with some headroom; rare
    nb_.resize(n * stride_);
  }
  pairs_ = 0;
  for (std::size_t i = 0; i < n; ++i) pairs_ += count_[i];
  x0_ = p.x;
  y0_ = p.y;
  z0_ = p.z;
  edges0_ = box.edges();
  ++builds_;
}

namespace {

/// One axis of a search stencil: the cells within `reach` of coordinate p, in offset order
/// -reach .. reach around p's cell, each with the squared distance from p to the cell's
/// slab along the axis (0 for p's own cell). A stencil that would reach around the box
/// onto itself (2 reach + 1 >= cells) is the whole axis once, every distance 0.
struct AxisStencil {
  int m = 0;
  int cell[2 * kMaxReach + 1];
  double low2[2 * kMaxReach + 1];
};

/// Cells sx.cell[lo..hi] as runs of consecutive cells [rlo[u], rhi[u]]: at most two,
/// since the stencil's cells are consecutive but for one wrap around the box (or the
/// whole axis in order). Returns the number of runs.
int x_runs(const AxisStencil& sx, int lo, int hi, int* rlo, int* rhi) {
  int nr = 0;
  rlo[0] = rhi[0] = sx.cell[lo];
  for (int k = lo + 1; k <= hi; ++k) {
    if (sx.cell[k] == rhi[nr] + 1) {
      rhi[nr] = sx.cell[k];
    } else {
      ++nr;
      rlo[nr] = rhi[nr] = sx.cell[k];
    }
  }
  return nr + 1;
}

inline void axis_stencil(const CellGrid& g, int axis, double p, int reach, AxisStencil& s) {
  const int n = g.cells(axis);
  reach = std::min(kMaxReach, reach);
  if (2 * reach + 1 >= n) {
    s.m = n;
    for (int k = 0; k < n; ++k) s.cell[k] = k, s.low2[k] = 0.0;
    return;
  }
  const int c = g.coord(axis, p);
  const double e = g.cell_edge(axis);
  s.m = 0;
  for (int o = -reach; o <= reach; ++o) {
    // Distance to the near face of cell c + o (p may sit on the far face of its clamped
    // cell, which only underestimates: never culls a cell it needs).
    const double gap = o > 0 ? (c + o) * e - p : (o < 0 ? p - (c + o + 1) * e : 0.0);
    const double d = gap > 0.0 ? gap : 0.0;
    s.cell[s.m] = ((c + o) % n + n) % n;
    s.low2[s.m] = d * d;
    ++s.m;
  }
}

/// Which candidates j a search keeps besides the distance test: j < below (a half list's
/// row), or every j (below = UINT32_MAX).
struct Keep {
  std::uint32_t below = UINT32_MAX;
};

#if defined(__AVX512F__) && defined(__AVX512VL__)
JAMLINES_AVX512_BEGIN  // GCC 12 header warnings (avx512_lanes.hpp)
/// The candidates in slots [q, e) of g, 8 at a time with AVX-512: their packed (x, y, z,
/// r) (two slots per 64-byte load) transposed into lanes, the same tests as the scalar
/// loop, and the kept indices compressed into out[c..] (a masked store that never writes
/// at or past `stride`). Returns the new count, which may exceed `stride` like the scalar
/// loop's.
template <bool Periodic>
inline std::size_t scan_slots_avx512(const CellGrid& g, const MinimumImage& mi, std::uint32_t q, std::uint32_t e,
                                     double xi, double yi, double zi, double ri, double skin, const Keep& keep_if,
                                     std::uint32_t* out, std::size_t c, std::size_t stride) {
  static constexpr __mmask8 kHalves[4] = {0x00, 0x0f, 0xf0, 0xff};
  const __m512d pix = _mm512_set1_pd(xi), piy = _mm512_set1_pd(yi), piz = _mm512_set1_pd(zi);
  const __m512d ris = _mm512_set1_pd(ri), sk = _mm512_set1_pd(skin);
  const __m256i lim = _mm256_set1_epi32(static_cast<int>(keep_if.below));
  const double* pos = g.packed(0);
  const std::uint32_t* idx = g.indices();
  for (; q < e; q += 8) {
    const std::uint32_t left = e - q;
    const __mmask8 live = left >= 8 ? static_cast<__mmask8>(0xff) : static_cast<__mmask8>((1u << left) - 1u);
    const double* p = pos + 4 * static_cast<std::size_t>(q);
    const __m512d a01 = _mm512_maskz_loadu_pd(kHalves[live & 3u], p);
    const __m512d a23 = _mm512_maskz_loadu_pd(kHalves[(live >> 2) & 3u], p + 8);
    const __m512d a45 = _mm512_maskz_loadu_pd(kHalves[(live >> 4) & 3u], p + 16);
    const __m512d a67 = _mm512_maskz_loadu_pd(kHalves[(live >> 6) & 3u], p + 24);
    const lanes::Records pj = lanes::transpose(a01, a23, a45, a67);
    __m512d dx = _mm512_sub_pd(pix, pj.x), dy = _mm512_sub_pd(piy, pj.y), dz = _mm512_sub_pd(piz, pj.z);
    if constexpr (Periodic) {
      dx = lanes::min_image(dx, _mm512_set1_pd(mi.lx), _mm512_set1_pd(mi.hx), _mm512_set1_pd(-mi.hx));
      dy = lanes::min_image(dy, _mm512_set1_pd(mi.ly), _mm512_set1_pd(mi.hy), _mm512_set1_pd(-mi.hy));
      dz = lanes::min_image(dz, _mm512_set1_pd(mi.lz), _mm512_set1_pd(mi.hz), _mm512_set1_pd(-mi.hz));
    }
    const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
    const __m512d rc = _mm512_add_pd(_mm512_add_pd(ris, pj.r), sk);
    const __m256i jj = _mm256_maskz_loadu_epi32(live, idx + q);
    const __mmask8 index_ok = _mm256_cmplt_epu32_mask(jj, lim);
    const __mmask8 keep = _mm512_mask_cmp_pd_mask(live, d2, _mm512_mul_pd(rc, rc), _CMP_LT_OQ) & index_ok;
    const auto kept = static_cast<std::size_t>(__builtin_popcount(keep));
    if (c < stride) {
      const std::size_t room = stride - c;
      const std::size_t w = kept < room ? kept : room;
      _mm256_mask_storeu_epi32(out + c, static_cast<__mmask8>((1u << w) - 1u), _mm256_maskz_compress_epi32(keep, jj));
    }
    c += kept;
  }
  return c;
}
JAMLINES_AVX512_END
#endif

/// Appends to out[c..] every particle j of grid g in the cells within reach of (xi, yi,
/// zi) with |x_ij| < r_i + r_j + skin and j < keep_if.below. Returns the new count
/// (which may exceed `stride`: the caller grows the lists and tries again). Rows of x
/// cells are scanned as one range of slots (a cell holds about one particle, so the
/// per-cell bookkeeping cost more than the distance tests).
template <bool Periodic>
std::size_t search_in(const CellGrid& g, const MinimumImage& mi, double xi, double yi, double zi, double ri,
                      double reach_cut, double skin, const Keep& keep_if, std::uint32_t* out, std::size_t c,
                      std::size_t stride) {
  AxisStencil sx, sy, sz;
  axis_stencil(g, 0, xi, g.reach(0, reach_cut), sx);
  axis_stencil(g, 1, yi, g.reach(1, reach_cut), sy);
  axis_stencil(g, 2, zi, g.reach(2, reach_cut), sz);
  // Culled to the sphere of radius reach_cut: a row of cells (fixed y, z) is skipped when
  // its y-z distance alone exceeds it, and within a row only the x cells within the rest
  // are scanned (at delta = 0.15 the large-small stencil of 9^3 cells becomes ~half as
  // many). The slack keeps round-off from culling a cell that holds a pair of the list.
  const double cut2 = reach_cut * reach_cut * (1.0 + 1e-10);
#if !(defined(__AVX512F__) && defined(__AVX512VL__))
  std::uint32_t scratch = 0;
#endif
  // Consecutive cells of a row are one contiguous range of slots (x varies fastest): at
  // most two ranges, where the stencil wraps around the box. Rows of 3 cells are scanned
  // whole (culling them cost more than it saved at delta = 0.41-0.73).
  const bool cull_x = sx.m > 3;
  int rlo[2], rhi[2];
  const int whole_runs = cull_x ? 0 : x_runs(sx, 0, sx.m - 1, rlo, rhi);
  for (int a = 0; a < sz.m; ++a)
    for (int b = 0; b < sy.m; ++b) {
      const double yz2 = sz.low2[a] + sy.low2[b];
      if (!(yz2 < cut2)) continue;
      int lo = 0, hi = sx.m - 1;
      if (cull_x) {
        const double w2 = cut2 - yz2;
        while (!(sx.low2[lo] < w2)) ++lo;  // the own cell (distance 0) always stays
        while (!(sx.low2[hi] < w2)) --hi;
      }
      const int nr = cull_x ? x_runs(sx, lo, hi, rlo, rhi) : whole_runs;
      for (int u = 0; u < nr; ++u) {
        const std::uint32_t q0 = g.first_slot(rlo[u], sy.cell[b], sz.cell[a]);
        const std::uint32_t e = g.end_slot(rhi[u], sy.cell[b], sz.cell[a]);
#if defined(__AVX512F__) && defined(__AVX512VL__)
        c = scan_slots_avx512<Periodic>(g, mi, q0, e, xi, yi, zi, ri, skin, keep_if, out, c, stride);
#else
        for (std::uint32_t q = q0; q < e; ++q) {
          const std::uint32_t j = g.index(q);
          const double* pj = g.packed(q);
          double dx = xi - pj[0], dy = yi - pj[1], dz = zi - pj[2];
          if constexpr (Periodic) dx = mi.x(dx), dy = mi.y(dy), dz = mi.z(dz);
          const double rc = ri + pj[3] + skin;
          // Without a branch (about a third of the candidates are kept, so a branch would
          // be mispredicted often): the next slot is written always and kept when it counts.
          // A full list writes to a scratch word instead (the caller then grows the lists
          // and searches again).
          std::uint32_t* dst = c < stride ? out + c : &scratch;
          *dst = j;
          const bool index_ok = j < keep_if.below;
          c += (dx * dx + dy * dy + dz * dz < rc * rc) & index_ok ? 1u : 0u;
        }
#endif
      }
    }
  return c;
}

/// search_in() without the minimum image when i lies at least reach_cut from every face:
/// then every candidate within its cutoff (<= reach_cut) is its own nearest image, and any
/// other image is farther than the cutoff either way, so the list is the same and the
/// shifts are saved for most particles.
std::size_t search(const CellGrid& g, const MinimumImage& mi, double xi, double yi, double zi, double ri,
                   double reach_cut, double skin, const Keep& keep_if, std::uint32_t* out, std::size_t c,
                   std::size_t stride) {
  const bool interior = xi >= reach_cut && xi <= mi.lx - reach_cut && yi >= reach_cut && yi <= mi.ly - reach_cut &&
                        zi >= reach_cut && zi <= mi.lz - reach_cut;
  return interior ? search_in<false>(g, mi, xi, yi, zi, ri, reach_cut, skin, keep_if, out, c, stride)
                  : search_in<true>(g, mi, xi, yi, zi, ri, reach_cut, skin, keep_if, out, c, stride);
}

/// Sorts a short list of distinct indices by rank: each element's place is the number of
/// elements below it. Branch-free: these lists are runs in cell order, on which an
/// insertion sort mispredicts a branch for most elements.
void sort_short(std::uint32_t* a, std::size_t n) {
  constexpr std::size_t kMax = 128;
  if (n < 2) return;
  if (n > kMax) {
    std::sort(a, a + n);
    return;
  }
  std::uint32_t tmp[kMax];
  for (std::size_t k = 0; k < n; ++k) tmp[k] = a[k];
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t v = tmp[k];
    std::uint32_t rank = 0;
    for (std::size_t m = 0; m < n; ++m) rank += tmp[m] < v ? 1u : 0u;
    a[rank] = v;
  }
}

}  // namespace

std::size_t NeighborList::fill(const Particles& p, const Box& box) {
  const std::size_t n = p.size();
  const std::size_t nl = p.n_large;
  const double* __restrict x = p.x.data();
  const double* __restrict y = p.y.data();
  const double* __restrict z = p.z.data();
  const double* __restrict rad = p.radius.data();
  const MinimumImage mi(box);
  const double skin = skin_;
  std::uint32_t* __restrict nb = nb_.data();
  std::uint32_t* __restrict cnt = count_.data();
  const std::size_t stride = stride_;
  std::size_t need = 0;
  const bool from_large = ls_from_large_;
  for (std::size_t i = 0; i < n; ++i) cnt[i] = 0;

  if (from_large) {
    // Each large i writes itself into the lists of its small partners; the sort below
    // puts each list in index order.
    const CellGrid& g = grid_[1];
    const double reach_cut = rmax_[0] + rmax_[1] + skin;
    for (std::size_t i = 0; i < nl; ++i) {
      // The same search as from the small side (culled stencil, 8 candidates per vector),
      // into a scratch list; then i goes into each partner's list.
      std::vector<std::uint32_t>& found = found_;
      const double xi = x[i], yi = y[i], zi = z[i], ri = rad[i];
      std::size_t m;
      while ((m = search(g, mi, xi, yi, zi, ri, reach_cut, skin, Keep{}, found.data(), 0, found.size())) >
             found.size())
        found.resize(2 * m);
      for (std::size_t k = 0; k < m; ++k) {
        const std::uint32_t j = found[k];
        const std::uint32_t slot = cnt[j]++;
        if (slot < stride) nb[j * stride + slot] = static_cast<std::uint32_t>(i);
      }
    }
  }

  for (std::size_t i = 0; i < n; ++i) {
    const bool small = i >= nl;
    const double xi = x[i], yi = y[i], zi = z[i], ri = rad[i];
    std::uint32_t* out = nb + i * stride;
    std::size_t c = cnt[i];  // large partners already placed by the large-side pass
    const Keep below{static_cast<std::uint32_t>(i)};
    if (!small)
      c = search(grid_[0], mi, xi, yi, zi, ri, ri + rmax_[0] + skin, skin, below, out, c, stride);  // LL
    else {
      if (has_[0] && !from_large)
        c = search(grid_[0], mi, xi, yi, zi, ri, ri + rmax_[0] + skin, skin, Keep{}, out, c, stride);  // LS
      c = search(grid_[1], mi, xi, yi, zi, ri, ri + rmax_[1] + skin, skin, below, out, c, stride);     // SS
    }
    cnt[i] = static_cast<std::uint32_t>(std::min(c, stride));
    if (c <= stride) sort_short(out, c);  // sorted by j: force sums independent of the build
    need = std::max(need, c);
  }
  return need;
}

double NeighborList::allowed_displacement(const Box& box, double touch_margin) const {
  return allowed_displacement(edges0_, skin_, box, touch_margin);
}

double NeighborList::allowed_displacement(const Vec3& ref_edges, double skin, const Box& box,
                                          double touch_margin) const {
  double s = 1e300;
  for (std::size_t a = 0; a < 3; ++a) s = std::min(s, box.edges()[a] / ref_edges[a]);
  double margin = 1e300;
  const double rl = rmax_[0], rs = rmax_[1];
  const bool ll = has_[0], ls = has_[0] && has_[1], ss = has_[1];
  auto room = [&](double r_sum) { return s * (r_sum + skin) - r_sum - touch_margin; };
  if (ll) margin = std::min(margin, room(2.0 * rl));
  if (ls) margin = std::min(margin, room(rl + rs));
  if (ss) margin = std::min(margin, room(2.0 * rs));
  // A little below the bound, so that round-off in the distance test cannot lose a pair.
  return 0.5 * margin * (1.0 - 1e-9);
}

}  // namespace jamlines::producer
