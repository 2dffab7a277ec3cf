// neighbor_list: Verlet list with a skin, built from one cell grid per species, with the
// rebuild test that counts the affine box deformation since the last build.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/box.hpp"
#include "producer/neighbor_grid.hpp"
#include "producer/particles.hpp"

namespace jamlines::producer {

/// Half list: pair (i, j) is stored once, in the list of the larger index i (j < i).
/// Because large particles come first, a large-small pair sits in the small particle's
/// list: a large particle among thousands of small ones keeps a short list. Each list is
/// sorted by j, so that the force sum of a particle depends only on which pairs touch,
/// never on when the list was built (this keeps a resumed run bit-identical to an
/// uninterrupted one).
///
/// Search: every species has its own grid with cells at least its own cutoff 2 r + skin,
/// each cell's positions stored contiguously; like pairs search the 27 cells around a
/// particle in its own grid. Large-small pairs are searched from the side with fewer
/// candidates: from a small particle, 27 cells of the large grid (delta near 1); from a
/// large particle, the small cells within r_L + r_S + skin (delta = 0.15: 9^3 cells of
/// ~0.2 around each of ~80 large particles, instead of ~35 large candidates around each
/// of ~5900 small ones), writing into the small particles' lists (LAMMPS "neighbor multi").
/// Every search is culled to the sphere of its cutoff (rows of cells beyond it skipped,
/// long rows trimmed) and tests 8 candidates per AVX-512 instruction where available.
class NeighborList {
 public:
  /// From which side large-small pairs are searched: the cheaper by the cost model, or
  /// forced (tests and benchmarks: both give the same lists).
  enum class LargeSmallSide { Auto, FromLarge, FromSmall };

  /// skin: extra distance beyond contact (units of 2 r_L), > 0.
  explicit NeighborList(double skin, LargeSmallSide side = LargeSmallSide::Auto);

  /// Builds the list for the current positions (in [0, L]) and box, and records them as
  /// the reference of the rebuild test.
  void build(const Particles& p, const Box& box);

  /// The largest displacement relative to the affine flow since the build that keeps
  /// the list complete in `box` (which must be the build box scaled on each axis):
  /// a pair outside the list had |x0_ij| >= R + skin; now |x_ij| >= s (R + skin) - 2 u_max,
  /// so it cannot touch while 2 u_max < s (R + skin) - R for every present pair type R.
  /// `margin` (units of 2 r_L) widens the contact distance R to R + margin.
  double allowed_displacement(const Box& box, double margin = 0.0) const;
  /// The same bound for a subset of this list that holds its pairs within `skin` (at most
  /// this list's) of contact at positions taken in a box of edges `ref_edges` (near_list.hpp).
  double allowed_displacement(const Vec3& ref_edges, double skin, const Box& box, double margin) const;

  /// Particle i's row: its partners j < i, ascending.
  std::uint32_t count(std::size_t i) const { return count_[i]; }
  const std::uint32_t* neighbors(std::size_t i) const { return nb_.data() + i * stride_; }
  std::size_t stride() const { return stride_; }
  /// Distinct pairs listed (within the cutoff with the skin).
  std::size_t pairs() const { return pairs_; }
  std::int64_t builds() const { return builds_; }
  /// Whether the last build searched large-small pairs from the large side.
  bool searched_from_large() const { return ls_from_large_; }
  double skin() const { return skin_; }
  /// Reference positions and box edges of the last build (for the displacement test).
  const std::vector<double>& ref_x() const { return x0_; }
  const std::vector<double>& ref_y() const { return y0_; }
  const std::vector<double>& ref_z() const { return z0_; }
  const Vec3& ref_edges() const { return edges0_; }

 private:
  std::size_t fill(const Particles& p, const Box& box);  // returns the largest count found
  double skin_;
  std::size_t stride_ = 16;
  std::size_t pairs_ = 0;
  std::int64_t builds_ = 0;
  double rmax_[2] = {0.0, 0.0};
  LargeSmallSide side_;
  bool ls_from_large_ = false;  // large-small pairs searched from the large side
  bool has_[2] = {false, false};
  CellGrid grid_[2];
  std::vector<std::uint32_t> count_;
  std::vector<std::uint32_t> nb_;
  std::vector<double> x0_, y0_, z0_;
  Vec3 edges0_{0.0, 0.0, 0.0};
  std::vector<std::uint32_t> found_ = std::vector<std::uint32_t>(256);  // a large particle's small partners, as fill() finds them
};

}  // namespace jamlines::producer
