// neighbor_list: the size-aware Verlet list build and its rebuild criterion.
#include "producer/neighbor_list.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <omp.h>
#include <stdexcept>

#include "producer/periodic.hpp"

namespace jamlines::producer {

NeighborList::NeighborList(double skin, int threads) : skin_(skin), threads_(std::max(1, threads)) {
  if (!(skin > 0.0 && std::isfinite(skin))) throw std::invalid_argument(fmt::format("--skin must be > 0, got {}", skin));
}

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
  if (has_[0]) grid_[0].build(p.x.data(), p.y.data(), p.z.data(), 0, nl, box, 2.0 * rmax_[0] + skin_);
  if (has_[1]) grid_[1].build(p.x.data(), p.y.data(), p.z.data(), nl, n, box, 2.0 * rmax_[1] + skin_);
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

std::size_t NeighborList::fill(const Particles& p, const Box& box) {
  const std::size_t n = p.size();
  const std::size_t nl = p.n_large;
  const double* __restrict x = p.x.data();
  const double* __restrict y = p.y.data();
  const double* __restrict z = p.z.data();
  const double* __restrict rad = p.radius.data();
  const MinimumImage mi(box);
  const double skin = skin_;
  std::size_t need = 0;
  std::uint32_t* __restrict nb = nb_.data();
  std::uint32_t* __restrict cnt = count_.data();
  const std::size_t stride = stride_;

#pragma omp parallel for num_threads(threads_) schedule(dynamic, 64) reduction(max : need)
  for (std::size_t i = 0; i < n; ++i) {
    const bool small = i >= nl;
    const double xi = x[i], yi = y[i], zi = z[i], ri = rad[i];
    std::uint32_t* out = nb + i * stride;
    std::size_t c = 0;
    // Search the grid of species s for partners j < i.
    auto search = [&](int s) {
      const CellGrid& g = grid_[s];
      const double cut = ri + rmax_[s] + skin;
      constexpr int kMaxReach = 8;
      int sx[2 * kMaxReach + 1], sy[2 * kMaxReach + 1], sz[2 * kMaxReach + 1];
      const int rx = std::min(kMaxReach, g.reach(0, cut)), ry = std::min(kMaxReach, g.reach(1, cut)),
                rz = std::min(kMaxReach, g.reach(2, cut));
      const int mx = g.axis_stencil(0, g.coord(0, xi), rx, sx);
      const int my = g.axis_stencil(1, g.coord(1, yi), ry, sy);
      const int mz = g.axis_stencil(2, g.coord(2, zi), rz, sz);
      for (int a = 0; a < mz; ++a)
        for (int b = 0; b < my; ++b)
          for (int d = 0; d < mx; ++d) {
            const std::uint32_t* e = g.end(sx[d], sy[b], sz[a]);
            for (const std::uint32_t* q = g.begin(sx[d], sy[b], sz[a]); q != e; ++q) {
              const std::uint32_t j = *q;
              if (j >= i) break;  // ascending within a cell: the rest are >= i
              const double dx = mi.x(xi - x[j]), dy = mi.y(yi - y[j]), dz = mi.z(zi - z[j]);
              const double rc = ri + rad[j] + skin;
              if (dx * dx + dy * dy + dz * dz < rc * rc) {
                if (c < stride) out[c] = j;
                ++c;
              }
            }
          }
    };
    if (has_[0]) search(0);          // LL for a large i, LS for a small i (all large j < i)
    if (small && has_[1]) search(1);  // SS
    cnt[i] = static_cast<std::uint32_t>(std::min(c, stride));
    if (c <= stride) std::sort(out, out + c);  // sorted by j: force sums independent of the build
    need = std::max(need, c);
  }
  return need;
}

double NeighborList::allowed_displacement(const Box& box, double touch_margin) const {
  double s = 1e300;
  for (std::size_t a = 0; a < 3; ++a) s = std::min(s, box.edges()[a] / edges0_[a]);
  double margin = 1e300;
  const double rl = rmax_[0], rs = rmax_[1];
  const bool ll = has_[0], ls = has_[0] && has_[1], ss = has_[1];
  auto room = [&](double r_sum) { return s * (r_sum + skin_) - r_sum - touch_margin; };
  if (ll) margin = std::min(margin, room(2.0 * rl));
  if (ls) margin = std::min(margin, room(rl + rs));
  if (ss) margin = std::min(margin, room(2.0 * rs));
  // A little below the bound, so that round-off in the distance test cannot lose a pair.
  return 0.5 * margin * (1.0 - 1e-9);
}

}  // namespace jamlines::producer
