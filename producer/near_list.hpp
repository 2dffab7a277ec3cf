// near_list: the pairs of the Verlet list within a thin shell of contact, kept as flat
// arrays and rebuilt every few steps, so that the pair loop need not
// test every listed pair in every step.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "formats/box.hpp"
#include "producer/neighbor_list.hpp"
#include "producer/pair_forces.hpp"

namespace jamlines::producer {

/// The Verlet list (neighbor_list.hpp) holds every pair within the contact distance plus a
/// skin, and stays complete for dozens of steps; but in most of them only about half of
/// its pairs touch, and the pair loop tested all of them one particle at a time (a
/// particle's 3-8 listed pairs fill one 8-lane vector at most once: the cost is per
/// particle, not per pair). The near list is the subset of the Verlet list within a much
/// thinner shell, |x_ij| < r_i + r_j + shell, stored as two flat arrays (owner, partner)
/// in the half list's order, so that the pair loop tests 8 of its pairs per
/// vector whatever particle they belong to. It is rebuilt from the Verlet list (never from
/// the grid) when the Verlet list is, and when its own displacement test fails: the same
/// test as the Verlet list's, with its own reference positions and box.
///
/// The forces do not change: the pair loop evaluates exactly the pairs within the touch
/// margin, in the same order, whichever list holds them (pair_forces.hpp), and the near
/// list holds all of them while the displacement since its build stays below
/// NeighborList::allowed_displacement with this list's reference box and built_shell().
class NearList {
 public:
  /// Pairs per chunk, at least (a chunk ends at the first particle boundary past this):
  /// the pair loop's unit of work (one pass with AVX-512, one batch otherwise).
  static constexpr std::size_t kChunkPairs = 256;

  /// shell: units of 2 r_L, > 0 and below the Verlet list's skin.
  explicit NearList(double shell);

  /// Sizes the arrays for n particles and sets the shell of the builds that follow:
  /// `shell` (units of 2 r_L; at least shell(), below the Verlet list's skin), or shell()
  /// when 0.
  void prepare(std::size_t n, double shell = 0.0);
  /// Filters the Verlet list `list` at in.position, takes those positions as the
  /// reference of the displacement test and in.box as its box.
  void build(const PairForceInput& in, const NeighborList& list);

  /// The nominal shell (the constructor's), and the shell of the current build.
  double shell() const { return shell_; }
  double built_shell() const { return built_shell_; }
  std::int64_t builds() const { return builds_; }
  /// The pairs: owner()[k] is the particle whose row held partner()[k]; both arrays have
  /// 8 readable entries past pairs().
  const std::uint32_t* owner() const { return owner_.data(); }
  const std::uint32_t* partner() const { return partner_.data(); }
  std::size_t pairs() const { return pairs_; }
  /// Where the chunks end (pair indices, increasing, the last one pairs()).
  const std::vector<std::uint32_t>& chunk_ends() const { return chunk_end_; }
  /// The owners with at least one pair, in order: segment s holds pairs
  /// [segment_end()[s - 1], segment_end()[s]) of particle segment_owner()[s]; chunk c's
  /// segments end at chunk_segment_ends()[c].
  const std::uint32_t* segment_owner() const { return seg_owner_.data(); }
  const std::uint32_t* segment_end() const { return seg_end_.data(); }
  const std::vector<std::uint32_t>& chunk_segment_ends() const { return chunk_seg_end_; }
  /// Positions at the last build (every particle, wrapped into the box of that build).
  const std::vector<double>& ref_x() const { return x1_; }
  const std::vector<double>& ref_y() const { return y1_; }
  const std::vector<double>& ref_z() const { return z1_; }
  const Vec3& ref_edges() const { return edges1_; }
  /// The largest distance, in the box of the last build, between a particle's position at
  /// that build and the affine image of its position at the Verlet list's build (minimum
  /// image): a particle's displacement since the Verlet list's build is at most its
  /// displacement since this build plus this distance (scaled by the box since), which
  /// bounds the Verlet list's rebuild test (integrator.cpp) without computing it.
  double verlet_offset() const { return std::sqrt(offset2_); }

 private:
  void take_reference(const PairForceInput& in, const NeighborList& list);  // x1_ and offset2_

  double shell_;
  double built_shell_;
  std::int64_t builds_ = 0;
  std::vector<std::uint32_t> owner_, partner_, chunk_end_;
  std::vector<std::uint32_t> seg_owner_, seg_end_, chunk_seg_end_;
  std::size_t pairs_ = 0;
  double offset2_ = 0.0;  // verlet_offset()'s square
  std::vector<double> x1_, y1_, z1_;
  Vec3 edges1_{0.0, 0.0, 0.0};
};

}  // namespace jamlines::producer
