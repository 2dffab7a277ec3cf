// near_list: the pairs of the Verlet list within a thin shell of contact, kept as flat
// arrays per thread domain and rebuilt every few steps, so that the pair loop need not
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
/// per domain in the domain rows' order, so that the pair loop tests 8 of its pairs per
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

  /// Domain d's part from the Verlet list `list` at in.position (whose ghost slots must be
  /// filled), and d's particles' positions as the reference of the displacement test.
  /// Domains may be built by different threads at once; then set_reference_box().
  void build_domain(const PairForceInput& in, const NeighborList& list, std::size_t d);
  /// The box of the last build_domain() calls (one call after all of them), and how many
  /// builds that was since the last call (a caller may build several times in one
  /// parallel region and call this once after it, with the last build's box).
  void set_reference_box(const Box& box, std::int64_t builds = 1) {
    edges1_ = box.edges();
    builds_ += builds;
  }
  /// Sizes the per-domain arrays for n particles and `domains` domains, and sets the shell
  /// of the builds that follow: `shell` (units of 2 r_L; at least shell(), below the Verlet
  /// list's skin), or shell() when 0 (outside a parallel region, before build_domain()).
  void prepare(std::size_t n, std::size_t domains, double shell = 0.0);

  /// The nominal shell (the constructor's), and the shell of the current build.
  double shell() const { return shell_; }
  double built_shell() const { return built_shell_; }
  std::int64_t builds() const { return builds_; }
  /// Domain d's pairs: owner(d)[k] is the owner of the row that held partner(d)[k] (a
  /// particle, or a ghost slot n + s for a ghost row; partners likewise, as in the domain
  /// rows); both arrays have 8 readable entries past pairs(d).
  const std::uint32_t* owner(std::size_t d) const { return dom_[d].owner.data(); }
  const std::uint32_t* partner(std::size_t d) const { return dom_[d].partner.data(); }
  std::size_t pairs(std::size_t d) const { return dom_[d].pairs; }
  /// Where domain d's chunks end (pair indices, increasing, the last one pairs(d)).
  const std::vector<std::uint32_t>& chunk_ends(std::size_t d) const { return dom_[d].chunk_end; }
  /// Domain d's owners with at least one pair, in order: segment s holds pairs
  /// [segment_end(d)[s - 1], segment_end(d)[s]) of particle segment_owner(d)[s]; chunk c's
  /// segments end at chunk_segment_ends(d)[c].
  const std::uint32_t* segment_owner(std::size_t d) const { return dom_[d].seg_owner.data(); }
  const std::uint32_t* segment_end(std::size_t d) const { return dom_[d].seg_end.data(); }
  const std::vector<std::uint32_t>& chunk_segment_ends(std::size_t d) const { return dom_[d].chunk_seg_end; }
  /// Positions at the last build (every particle, wrapped into the box of that build).
  const std::vector<double>& ref_x() const { return x1_; }
  const std::vector<double>& ref_y() const { return y1_; }
  const std::vector<double>& ref_z() const { return z1_; }
  const Vec3& ref_edges() const { return edges1_; }
  /// The largest distance, in the box of the last build, between a particle's position at
  /// that build and the affine image of its position at the Verlet list's build (minimum
  /// image): a particle's displacement since the Verlet list's build is at most its
  /// displacement since this build plus this distance (scaled by the box since), which
  /// bounds the Verlet list's rebuild test (integrator.cpp) without computing it. Valid
  /// once every domain's build_domain() of the build has returned (before
  /// set_reference_box() too).
  double verlet_offset() const {
    double o2 = 0.0;
    for (const Domain& dm : dom_) o2 = dm.offset2 > o2 ? dm.offset2 : o2;
    return std::sqrt(o2);
  }

 private:
  struct Domain {
    std::vector<std::uint32_t> owner, partner, chunk_end;
    std::vector<std::uint32_t> seg_owner, seg_end, chunk_seg_end;
    std::size_t pairs = 0;
    double offset2 = 0.0;  // verlet_offset()'s square over the domain's particles
  };
  double shell_;
  double built_shell_;
  std::int64_t builds_ = 0;
  std::vector<Domain> dom_;
  std::vector<double> x1_, y1_, z1_;
  Vec3 edges1_{0.0, 0.0, 0.0};
};

}  // namespace jamlines::producer
