// neighbor_list: Verlet list with a skin, built from one cell grid per species, with the
// rebuild test that counts the affine box deformation since the last build.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "formats/box.hpp"
#include "producer/neighbor_grid.hpp"
#include "producer/particles.hpp"
#include "producer/thread_domains.hpp"

namespace jamlines::producer {

/// Half list (one thread): pair (i, j) is stored once, in the list of the larger index i (j < i).
/// Because large particles come first, a large-small pair sits in the small particle's
/// list: a large particle among thousands of small ones keeps a short list, and the work
/// per list stays even across threads. Each list is sorted by j, so that the force sum of
/// a particle depends only on which pairs touch, never on when the list was built (this
/// keeps a resumed run bit-identical to an uninterrupted one).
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
///
/// Thread domains (threads > 1): domain d owns an index slice of each species (range();
/// the integrator orders the particles so that a slice is a slab of the box, and sets the
/// slices' shares with set_shares(), at a build). Each domain gets rows of its own
/// (rows(d)), built so that every force is summed in the half list's order whatever the
/// slices are:
/// - an own row for each of its particles i: the half list's row of i (partners j < i,
///   ascending), a partner in another domain read from a ghost copy (n + slot, in place);
/// - a ghost row for each particle p of another domain with partners in this one below it:
///   those partners (the half list's row of p, restricted to this domain), owned by p's
///   ghost slot n + s, whose own force is scratch;
/// - all of them in ascending index of the particle they belong to.
/// The pair loop sums a row's forces on its owner in a register and subtracts each from
/// its partner's record, row after row: every record sees the additions of the half list
/// (its own row's sum, then the pairs of its partners above it in ascending order). So a
/// particle's force has the same bits for every split of the same particle order, which is
/// what lets the split follow the CPUs' measured speed (domain_balance.hpp) without
/// changing a file. A pair across two domains is computed on both sides (in the own row of
/// its larger index and in the ghost row of it on the other side), from the same records.
/// The ghost copies: the list holds n + slot, a contiguous record of the partner that the
/// integrator keeps equal to the partner's own to the bit (its owner copies it after a
/// build, pair_forces: copy_ghosts; in the other steps a thread that reads it advances it
/// in place, integrator.cpp: drift_ghosts), instead of random reads of cache lines the
/// other core has just written. With threads > 1 the
/// domain rows are built directly, each domain by its own thread (no half list is made):
/// like pairs across a boundary are found by both sides' searches (the distance test is
/// symmetric to the bit), a large-small pair across one by the searching side only, which
/// posts it to the other domain's thread.
class NeighborList {
 public:
  /// From which side large-small pairs are searched: the cheaper by the cost model, or
  /// forced (tests and benchmarks: both give the same lists).
  enum class LargeSmallSide { Auto, FromLarge, FromSmall };

  /// skin: extra distance beyond contact (units of 2 r_L), > 0; threads: OpenMP threads.
  NeighborList(double skin, int threads, LargeSmallSide side = LargeSmallSide::Auto);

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

  /// The half list: one thread only (threads > 1 builds the domain rows alone).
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

  /// Thread domains: threads (1: one domain, whose lists are the half list).
  std::size_t domains() const { return static_cast<std::size_t>(threads_); }
  std::size_t n_large() const { return n_large_; }  ///< of the last build
  /// Domain d's index range [begin, end) of species sp (0 large, 1 small) at the last build.
  void range(std::size_t d, int sp, std::size_t& begin, std::size_t& end) const {
    begin = range_[2 * sp][d], end = range_[2 * sp + 1][d];
  }
  /// The domains' shares of each species for the builds that follow: one positive weight
  /// per domain (normalised here; empty: equal shares). Domain d then owns about
  /// share_d of the large and of the small particles (rounded to whole particles).
  void set_shares(std::vector<double> shares);
  /// The shares of the last build (sum 1).
  const std::vector<double>& shares() const { return shares_; }
  /// An own row (partner < owner) of particle i; one domain: the half list.
  std::uint32_t domain_count(std::size_t i) const { return domains() > 1 ? dcount_[i] : count_[i]; }
  const std::uint32_t* domain_neighbors(std::size_t i) const {
    return domains() > 1 ? dnb_.data() + i * dstride_ : neighbors(i);
  }
  std::size_t domain_stride() const { return domains() > 1 ? dstride_ : stride_; }
  /// A row of a domain's traversal: its owner (a particle, or a ghost slot n + s), its
  /// partners (particles or ghost slots) and their count.
  struct Row {
    std::uint32_t owner;
    std::uint32_t count;
    const std::uint32_t* partners;
  };
  /// Domain d's own and ghost rows in ascending index of the particle they belong to.
  const std::vector<Row>& rows(std::size_t d) const { return rows_[d]; }
  /// Ghost slots in all (records n .. n + ghosts() - 1 of the packed arrays).
  std::size_t ghosts() const { return domains() > 1 ? nghost_ : 0; }
  /// The particle a domain-list entry names (a ghost slot n + s: the particle copied there).
  std::size_t partner(std::uint32_t entry) const { return entry < count_n_ ? entry : ghost_of_[entry - count_n_]; }
  /// The particle whose copy ghost slot s (record n + s) holds.
  const std::uint32_t* ghost_particles() const { return ghost_of_.data(); }
  /// Domain d's particles that other domains read, in index order; particle exports(d)[k]
  /// is copied into slot ghost_offset(d) + k.
  const std::vector<std::uint32_t>& exports(std::size_t d) const { return exports_[d]; }
  std::size_t ghost_offset(std::size_t d) const { return goff_[d]; }

 private:
  std::size_t fill(const Particles& p, const Box& box);  // returns the largest count found
  std::size_t fill_domains(const Particles& p, const Box& box);  // threads > 1; returns the largest count

  double skin_;
  int threads_;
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
  // Thread domains (threads_ > 1).
  std::size_t n_large_ = 0;
  std::size_t dstride_ = 16;
  std::size_t nghost_ = 0;
  std::size_t count_n_ = 0;  // particles of the last build
  std::vector<std::uint32_t> dcount_, dnb_;
  std::vector<std::uint32_t> domain_of_;  // per particle
  std::vector<std::vector<std::uint32_t>> exports_;
  std::vector<std::size_t> goff_;
  std::vector<std::uint32_t> ghost_of_;
  std::vector<std::uint32_t> slot_;  // per particle: its ghost slot, if exported
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> outbox_;  // [from * domains + to]: (row, partner)
  std::vector<std::size_t> thread_need_, thread_pairs_;
  std::vector<std::size_t> range_[4];  // per domain: first and end large, first and end small
  std::vector<double> shares_;         // per domain, sum 1
  std::vector<double> next_shares_;    // set_shares(): for the next build
  std::vector<std::vector<std::uint64_t>> gpairs_;  // per domain: (p << 32 | j), p's partner j below it
  std::vector<std::vector<std::uint32_t>> gnb_;     // per domain: the ghost rows' partners
  std::vector<std::vector<Row>> rows_;
  void make_ranges(std::size_t n, std::size_t nl);
};

}  // namespace jamlines::producer
