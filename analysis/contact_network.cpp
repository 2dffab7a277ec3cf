// contact_network: size-aware cell lists and the contact search of one snapshot.
#include "analysis/contact_network.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace jamlines::analysis {

CoincidentParticlesError::CoincidentParticlesError(std::size_t i, std::size_t j)
    : std::invalid_argument("particles " + std::to_string(i) + " and " + std::to_string(j) +
                            " are at identical positions (distance 0): contact normal undefined"),
      i_(i),
      j_(j) {}

namespace {

/// Minimum image of one component of x_i - x_j for wrapped positions: |d| < L there, so one
/// correction suffices (and it agrees with Box::minimum_image, which rounds half to even).
inline double min_image(double d, double L, double half) {
  if (d > half) return d - L;
  if (d < -half) return d + L;
  return d;
}

/// The cells along one axis of a grid that a search of reach `reach` around coordinate x
/// must visit, each once, with the distance from x to the nearest point of the cell (0 when
/// the reach covers the whole axis: then images are resolved by min_image()).
struct AxisCells {
  int count = 0;
  bool whole_axis = false;  // every cell once: images by min_image() on this axis
  std::vector<int> cell;
  std::vector<double> gap;
  std::vector<double> shift;  // the visited image of cell[k] is the cell shifted by shift[k]
};

inline void axis_cells(double x, double reach, double c, int n, double len, AxisCells& out) {
  const int lo = static_cast<int>(std::floor((x - reach) / c));
  const int hi = static_cast<int>(std::floor((x + reach) / c));
  out.count = 0;
  const auto span = static_cast<std::size_t>(std::min(hi - lo + 1, n));
  if (out.cell.size() < span) {
    out.cell.resize(span);
    out.gap.resize(span);
    out.shift.resize(span);
  }
  out.whole_axis = hi - lo + 1 >= n;
  if (out.whole_axis) {
    for (int k = 0; k < n; ++k) {
      const auto u = static_cast<std::size_t>(out.count++);
      out.cell[u] = k;
      out.gap[u] = 0.0;
      out.shift[u] = 0.0;
    }
    return;
  }
  for (int k = lo; k <= hi; ++k) {
    const double a = k * c, b = (k + 1) * c;
    const double g = x < a ? a - x : (x > b ? x - b : 0.0);
    const int w = ((k % n) + n) % n;
    const auto u = static_cast<std::size_t>(out.count++);
    out.cell[u] = w;
    out.gap[u] = g;
    out.shift[u] = static_cast<double>((k - w) / n) * len;  // -L, 0 or +L (reach <= L/2)
  }
}

}  // namespace

const std::vector<Contact>& ContactNetwork::contacts() const {
  if (!computed_) throw std::logic_error("ContactNetwork::contacts() read before compute()");
  return contacts_;
}
const std::vector<std::uint32_t>& ContactNetwork::degree() const {
  if (!computed_) throw std::logic_error("ContactNetwork::degree() read before compute()");
  return degree_;
}
const std::array<std::size_t, 3>& ContactNetwork::count_by_type() const {
  if (!computed_) throw std::logic_error("ContactNetwork::count_by_type() read before compute()");
  return by_type_;
}

void ContactNetwork::build_grid(Grid& g, const Box& box, std::span<const double> radius,
                                const std::vector<std::uint32_t>& ids) {
  g.r_max = 0.0;
  for (const auto id : ids) g.r_max = std::max(g.r_max, radius[id]);
  // Cells at least one diameter of the group's largest particle wide, so that like pairs
  // are within the 27 neighbouring cells; no more cells than a few per particle.
  const double want = std::max(2.0 * g.r_max, 1e-300);
  std::array<double, 3> na{};
  double total = 1.0;
  for (int a = 0; a < 3; ++a) {
    na[static_cast<std::size_t>(a)] = std::max(1.0, std::floor(box.edge(a) / want));
    total *= na[static_cast<std::size_t>(a)];
  }
  const double limit = std::max(64.0, 2.0 * static_cast<double>(ids.size()));
  if (total > limit) {
    const double s = std::cbrt(total / limit);
    for (auto& v : na) v = std::max(1.0, std::floor(v / s));
  }
  for (int a = 0; a < 3; ++a) {
    g.n[static_cast<std::size_t>(a)] = static_cast<int>(na[static_cast<std::size_t>(a)]);
    g.cell[static_cast<std::size_t>(a)] = box.edge(a) / na[static_cast<std::size_t>(a)];
  }
  const std::size_t cells = g.cells();
  g.start.assign(cells + 1, 0);
  cell_of_.resize(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const Vec3& x = wrapped_[ids[k]];
    std::size_t c = 0;
    for (int a = 0; a < 3; ++a) {
      const auto ua = static_cast<std::size_t>(a);
      int ia = static_cast<int>(x[ua] / g.cell[ua]);
      ia = std::clamp(ia, 0, g.n[ua] - 1);
      c = c * static_cast<std::size_t>(g.n[ua]) + static_cast<std::size_t>(ia);
    }
    cell_of_[k] = static_cast<std::uint32_t>(c);
    ++g.start[c + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) g.start[c + 1] += g.start[c];
  g.member.resize(ids.size());
  g.xr.resize(ids.size());
  // Counting sort by cell; ids are ascending, so members stay ascending within a cell.
  fill_.assign(g.start.begin(), g.start.end() - 1);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const std::uint32_t slot = fill_[cell_of_[k]]++;
    g.member[slot] = ids[k];
    const Vec3& x = wrapped_[ids[k]];
    g.xr[slot] = {x[0], x[1], x[2], radius[ids[k]]};
  }
}

void ContactNetwork::reserve_found(std::size_t extra) {
  if (found_count_ + extra > found_.size()) found_.resize(std::max<std::size_t>(2 * (found_count_ + extra), 1024));
}

void ContactNetwork::like_pairs(const Grid& g, const Box& box) {
  if (g.n[0] < 3 || g.n[1] < 3 || g.n[2] < 3) {
    like_pairs_small_grid(g, box);
    return;
  }
  // Half stencil: the own cell (pairs q > p) and 13 of the 26 neighbours, each unordered
  // pair of cells once. The image of a neighbour across the boundary is its cell shifted by
  // +-L: d = (x_p - x_q) - shift is then the minimum image, bit for bit as d - L round(d/L).
  static constexpr int kHalf[13][3] = {{1, -1, -1}, {1, -1, 0}, {1, -1, 1}, {1, 0, -1}, {1, 0, 0},
                                       {1, 0, 1},   {1, 1, -1}, {1, 1, 0},  {1, 1, 1},  {0, 1, -1},
                                       {0, 1, 0},   {0, 1, 1},  {0, 0, 1}};
  const Vec3 L = box.edges();
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  auto wrap = [](int c, int n, double len, double& shift) {
    shift = 0.0;
    if (c >= n) {
      shift = len;
      return c - n;
    }
    if (c < 0) {
      shift = -len;
      return c + n;
    }
    return c;
  };
  for (int cx = 0; cx < nx; ++cx)
    for (int cy = 0; cy < ny; ++cy)
      for (int cz = 0; cz < nz; ++cz) {
        const std::size_t c = (static_cast<std::size_t>(cx) * ny + cy) * nz + cz;
        const std::uint32_t a0 = g.start[c], a1 = g.start[c + 1];
        if (a0 == a1) continue;
        for (std::uint32_t p = a0; p < a1; ++p) {
          const auto& xp = g.xr[p];
          reserve_found(a1 - p);
          for (std::uint32_t q = p + 1; q < a1; ++q) {
            const auto& xq = g.xr[q];
            record(g.member[p], g.member[q], {xp[0] - xq[0], xp[1] - xq[1], xp[2] - xq[2]}, xp[3] + xq[3]);
          }
        }
        for (const auto& o : kHalf) {
          double sx = 0.0, sy = 0.0, sz = 0.0;
          const int wx = wrap(cx + o[0], nx, L[0], sx);
          const int wy = wrap(cy + o[1], ny, L[1], sy);
          const int wz = wrap(cz + o[2], nz, L[2], sz);
          const std::size_t nc = (static_cast<std::size_t>(wx) * ny + wy) * nz + wz;
          const std::uint32_t b0 = g.start[nc], b1 = g.start[nc + 1];
          if (b0 == b1) continue;
          for (std::uint32_t p = a0; p < a1; ++p) {
            const auto& xp = g.xr[p];
            reserve_found(b1 - b0);
            for (std::uint32_t q = b0; q < b1; ++q) {
              const auto& xq = g.xr[q];
              // The neighbour's image sits at x_q + shift.
              record(g.member[p], g.member[q], {(xp[0] - xq[0]) - sx, (xp[1] - xq[1]) - sy, (xp[2] - xq[2]) - sz},
                     xp[3] + xq[3]);
            }
          }
        }
      }
}

// Grids with fewer than 3 cells along an axis: the 27 neighbours are not distinct there, so
// visit each distinct neighbour cell once, keep pairs with j > i, and take minimum images.
void ContactNetwork::like_pairs_small_grid(const Grid& g, const Box& box) {
  const Vec3 L = box.edges();
  const Vec3 half{0.5 * L[0], 0.5 * L[1], 0.5 * L[2]};
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  // Distinct neighbouring cell coordinates along one axis (fewer than 3 when n < 3).
  auto neighbours = [](int c, int n, std::array<int, 3>& out) {
    int m = 0;
    for (int o = -1; o <= 1; ++o) {
      const int w = ((c + o) % n + n) % n;
      bool dup = false;
      for (int t = 0; t < m; ++t) dup = dup || out[static_cast<std::size_t>(t)] == w;
      if (!dup) out[static_cast<std::size_t>(m++)] = w;
    }
    return m;
  };
  std::array<int, 3> bx{}, by{}, bz{};
  for (int cx = 0; cx < nx; ++cx) {
    const int mx = neighbours(cx, nx, bx);
    for (int cy = 0; cy < ny; ++cy) {
      const int my = neighbours(cy, ny, by);
      for (int cz = 0; cz < nz; ++cz) {
        const int mz = neighbours(cz, nz, bz);
        const std::size_t c = (static_cast<std::size_t>(cx) * ny + cy) * nz + cz;
        const std::uint32_t a0 = g.start[c], a1 = g.start[c + 1];
        if (a0 == a1) continue;
        for (int ox = 0; ox < mx; ++ox)
          for (int oy = 0; oy < my; ++oy)
            for (int oz = 0; oz < mz; ++oz) {
              const std::size_t nc =
                  (static_cast<std::size_t>(bx[static_cast<std::size_t>(ox)]) * ny + by[static_cast<std::size_t>(oy)]) *
                      nz +
                  bz[static_cast<std::size_t>(oz)];
              const std::uint32_t b0 = g.start[nc], b1 = g.start[nc + 1];
              for (std::uint32_t p = a0; p < a1; ++p) {
                const std::uint32_t ip = g.member[p];
                const auto& xi = g.xr[p];
                reserve_found(b1 - b0);
                for (std::uint32_t q = b0; q < b1; ++q) {
                  if (g.member[q] <= ip) continue;  // each pair once, from its lower index
                  const auto& xq = g.xr[q];
                  record(ip, g.member[q],
                         {min_image(xi[0] - xq[0], L[0], half[0]), min_image(xi[1] - xq[1], L[1], half[1]),
                          min_image(xi[2] - xq[2], L[2], half[2])},
                         xi[3] + xq[3]);
                }
              }
            }
      }
    }
  }
}

void ContactNetwork::mixed_pairs(const Grid& from, const Grid& to, const Box& box) {
  const Vec3 L = box.edges();
  const Vec3 half{0.5 * L[0], 0.5 * L[1], 0.5 * L[2]};
  AxisCells ax, ay, az;
  for (std::size_t p = 0; p < from.member.size(); ++p) {
    const auto& xp = from.xr[p];
    const double ri = xp[3];
    const double reach = ri + to.r_max;
    const double reach2 = reach * reach;
    axis_cells(xp[0], reach, to.cell[0], to.n[0], L[0], ax);
    axis_cells(xp[1], reach, to.cell[1], to.n[1], L[1], ay);
    axis_cells(xp[2], reach, to.cell[2], to.n[2], L[2], az);
    const bool any_whole = ax.whole_axis || ay.whole_axis || az.whole_axis;
    for (int kx = 0; kx < ax.count; ++kx) {
      const auto ux = static_cast<std::size_t>(kx);
      const double gx = ax.gap[ux] * ax.gap[ux];
      for (int ky = 0; ky < ay.count; ++ky) {
        const auto uy = static_cast<std::size_t>(ky);
        const double gxy = gx + ay.gap[uy] * ay.gap[uy];
        if (gxy >= reach2) continue;
        for (int kz = 0; kz < az.count; ++kz) {
          const auto uz = static_cast<std::size_t>(kz);
          // Skip cells entirely outside the sphere of reach (most of the cube at small delta).
          if (gxy + az.gap[uz] * az.gap[uz] >= reach2) continue;
          const std::size_t c = (static_cast<std::size_t>(ax.cell[ux]) * to.n[1] + ay.cell[uy]) * to.n[2] + az.cell[uz];
          const double sx = ax.shift[ux], sy = ay.shift[uy], sz = az.shift[uz];
          reserve_found(to.start[c + 1] - to.start[c]);
          for (std::uint32_t q = to.start[c]; q < to.start[c + 1]; ++q) {
            const auto& xq = to.xr[q];
            Vec3 d{(xp[0] - xq[0]) - sx, (xp[1] - xq[1]) - sy, (xp[2] - xq[2]) - sz};
            if (any_whole) {
              if (ax.whole_axis) d[0] = min_image(d[0], L[0], half[0]);
              if (ay.whole_axis) d[1] = min_image(d[1], L[1], half[1]);
              if (az.whole_axis) d[2] = min_image(d[2], L[2], half[2]);
            }
            record(from.member[p], to.member[q], d, ri + xq[3]);
          }
        }
      }
    }
  }
}

void ContactNetwork::build_contacts(std::span<const double> radius, std::span<const Species> species) {
  // Counting sort by i, then a sort by j within each (mostly short) run: the order is
  // (i, j) whatever the cell layout, so results do not depend on where the cells fall.
  const std::size_t n = radius.size();
  offset_.assign(n + 1, 0);
  for (std::size_t k = 0; k < found_count_; ++k) ++offset_[std::min(found_[k].a, found_[k].b) + 1];
  for (std::size_t k = 0; k < n; ++k) offset_[k + 1] += offset_[k];
  contacts_.resize(found_count_);
  degree_.assign(n, 0);  // the fill cursor of each run first, the contact number below
  for (std::size_t k = 0; k < found_count_; ++k) {
    const Found& e = found_[k];
    if (e.d2 == 0.0) throw CoincidentParticlesError(std::min(e.a, e.b), std::max(e.a, e.b));
    const double dist = std::sqrt(e.d2);
    // Orient so that i < j and n_ij = (x_i - x_j) / |x_i - x_j| points from j to i.
    const double s = e.a < e.b ? 1.0 / dist : -1.0 / dist;
    Contact c;
    c.i = std::min(e.a, e.b);
    c.j = std::max(e.a, e.b);
    c.type = pair_type(species[e.a], species[e.b]);
    c.overlap = radius[e.a] + radius[e.b] - dist;
    c.distance = dist;
    c.normal = {e.d[0] * s, e.d[1] * s, e.d[2] * s};
    contacts_[offset_[c.i] + degree_[c.i]++] = c;
  }
  for (std::size_t k = 0; k < n; ++k) {
    auto* b = contacts_.data() + offset_[k];
    auto* e = contacts_.data() + offset_[k + 1];
    if (e - b > 16) {  // a large particle among many small ones: hundreds of contacts
      std::sort(b, e, [](const Contact& x, const Contact& y) { return x.j < y.j; });
      continue;
    }
    for (auto* p = b + 1; p < e; ++p)
      for (auto* q = p; q > b && (q - 1)->j > q->j; --q) std::swap(*q, *(q - 1));
  }
  degree_.assign(n, 0);
  by_type_ = {0, 0, 0};
  for (const auto& c : contacts_) {
    ++degree_[c.i];
    ++degree_[c.j];
    ++by_type_[static_cast<std::size_t>(c.type)];
  }
}

void ContactNetwork::compute(const Box& box, std::span<const Vec3> position, std::span<const double> radius,
                             std::span<const Species> species) {
  computed_ = false;
  const std::size_t n = position.size();
  if (radius.size() != n || species.size() != n)
    throw std::invalid_argument("contact search: " + std::to_string(n) + " positions but " +
                                std::to_string(radius.size()) + " radii and " + std::to_string(species.size()) +
                                " species");
  if (!box.valid()) throw std::invalid_argument("contact search: the box is empty");
  if (n > 0xffffffffu) throw std::invalid_argument("contact search: more than 2^32 particles");
  double r_max = 0.0;
  std::array<double, 2> r_species{0.0, 0.0};
  wrapped_.resize(n);
  ids_[0].clear();
  ids_[1].clear();
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3& x = position[k];
    if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(x[2]))
      throw std::invalid_argument("particle " + std::to_string(k) + " has a non-finite position");
    if (!std::isfinite(radius[k]) || radius[k] <= 0.0)
      throw std::invalid_argument("particle " + std::to_string(k) + " has radius " + std::to_string(radius[k]) +
                                  " (must be finite and > 0)");
    r_max = std::max(r_max, radius[k]);
    auto& rs = r_species[species[k] == Species::Large ? 0 : 1];
    rs = std::max(rs, radius[k]);
    wrapped_[k] = box.wrap(x);
  }
  // Two grids pay off only when the sizes differ a lot: scanning the small grid from every
  // large particle visits many cells. For r_S >= 0.45 r_L one grid (cells >= 2 r_L, half
  // stencil) is faster.
  const double lo = std::min(r_species[0], r_species[1]), hi = std::max(r_species[0], r_species[1]);
  const bool one_grid = lo == 0.0 || lo >= 0.45 * hi;
  for (std::size_t k = 0; k < n; ++k)
    ids_[one_grid || species[k] == Species::Large ? 0 : 1].push_back(static_cast<std::uint32_t>(k));
  for (int a = 0; a < 3; ++a)
    if (4.0 * r_max > box.edge(a))
      throw std::invalid_argument("box edge " + std::to_string(box.edge(a)) + " is shorter than 4 r_max = " +
                                  std::to_string(4.0 * r_max) + ": the minimum image of a contact would be ambiguous");
  found_count_ = 0;
  for (int s = 0; s < 2; ++s) {
    if (ids_[static_cast<std::size_t>(s)].empty()) continue;
    build_grid(grid_[static_cast<std::size_t>(s)], box, radius, ids_[static_cast<std::size_t>(s)]);
    like_pairs(grid_[static_cast<std::size_t>(s)], box);
  }
  if (!ids_[0].empty() && !ids_[1].empty()) {
    // Mixed pairs from the side of the larger particles: their reach spans few of their
    // own cells, while a small particle would have to scan up to r_L around itself.
    if (grid_[0].r_max >= grid_[1].r_max)
      mixed_pairs(grid_[0], grid_[1], box);
    else
      mixed_pairs(grid_[1], grid_[0], box);
  }
  build_contacts(radius, species);
  computed_ = true;
}

}  // namespace jamlines::analysis
