// contact_network: every pair with overlap alpha > 0 (minimum image) of one snapshot,
// found with size-aware cell lists, typed LL / LS / SS (docs/conventions.md §2 and 4).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/models.hpp"  // PairType
#include "formats/box.hpp"
#include "formats/snapshot.hpp"

namespace jamlines::analysis {

/// One contact between particles i < j. Lengths in the input's length unit (the file's;
/// units of 2 r_L for jamlines files).
struct Contact {
  std::uint32_t i = 0, j = 0;  ///< particle indices, i < j
  PairType type = PairType::LL;
  double overlap = 0.0;   ///< alpha_ij = r_i + r_j - |x_ij| > 0
  double distance = 0.0;  ///< |x_ij| > 0, the length of the branch vector
  Vec3 normal{};          ///< n_ij = x_ij / |x_ij|, x_ij = x_i - x_j (minimum image): from j to i
  /// Branch vector l = x_i - x_j (minimum image).
  Vec3 branch() const { return {distance * normal[0], distance * normal[1], distance * normal[2]}; }
};

/// Two particles at exactly the same position: the contact normal is undefined.
class CoincidentParticlesError : public std::invalid_argument {
 public:
  CoincidentParticlesError(std::size_t i, std::size_t j);
  std::size_t first() const { return i_; }
  std::size_t second() const { return j_; }

 private:
  std::size_t i_, j_;
};

/// Contacts of one snapshot, with size-aware cell lists. When the radii differ a lot
/// (r_S < 0.45 r_L) each species has its own grid, cells >= its largest diameter: like pairs
/// search half of the 27 neighbouring cells of their own grid, mixed pairs are searched only
/// from the side of the species with the larger radius, in the cells of the other grid that
/// intersect the sphere of reach r_i + r_max(other). At delta = 0.15 this avoids both a grid
/// sized for large particles (hundreds of small ones per cell) and a stencil around every
/// small particle that would reach r_L. For similar radii one grid serves all pairs.
/// Buffers are kept between compute() calls, so one object serves many frames.
/// Not thread-safe: use one object per thread.
class ContactNetwork {
 public:
  ContactNetwork() = default;

  /// Finds all contacts. Throws std::invalid_argument for mismatched array sizes, a
  /// non-finite position, a radius that is not finite and > 0, or a box edge shorter than
  /// twice the largest contact distance (the minimum image would be ambiguous);
  /// CoincidentParticlesError for two particles at distance 0.
  void compute(const Box& box, std::span<const Vec3> position, std::span<const double> radius,
               std::span<const Species> species);
  void compute(const RunInfo& info, const Frame& frame) {
    compute(frame.box, frame.position, info.radius, info.species);
  }

  bool computed() const { return computed_; }
  /// Contacts sorted by (i, j). Throws std::logic_error before compute().
  const std::vector<Contact>& contacts() const;
  /// Contact number of every particle (all contacts).
  const std::vector<std::uint32_t>& degree() const;
  /// Number of contacts of each type, indexed by PairType.
  const std::array<std::size_t, 3>& count_by_type() const;
  std::size_t size() const { return contacts().size(); }
  std::size_t particle_count() const { return degree().size(); }

 private:
  struct Grid {
    std::array<int, 3> n{1, 1, 1};
    Vec3 cell{};                        // cell edge per axis, >= the group's largest diameter
    std::vector<std::uint32_t> start;   // first member of each cell (size cells + 1)
    std::vector<std::uint32_t> member;  // particle indices, by cell, ascending within a cell
    std::vector<std::array<double, 4>> xr;  // their wrapped positions and radii (same order)
    double r_max = 0.0;
    std::size_t cells() const { return static_cast<std::size_t>(n[0]) * n[1] * n[2]; }
  };
  /// A pair in contact as the search meets it: particle indices and x_a - x_b (image).
  struct Found {
    std::uint32_t a, b;
    Vec3 d;
    double d2;
  };
  void build_grid(Grid& g, const Box& box, std::span<const double> radius, const std::vector<std::uint32_t>& ids);
  void like_pairs(const Grid& g, const Box& box);
  void like_pairs_small_grid(const Grid& g, const Box& box);
  void mixed_pairs(const Grid& from, const Grid& to, const Box& box);
  void reserve_found(std::size_t extra);
  /// Writes every candidate and keeps it when in contact: no branch to mispredict (most
  /// candidates are not in contact). Needs reserve_found() room.
  void record(std::uint32_t a, std::uint32_t b, const Vec3& d, double reach) {
    Found& e = found_[found_count_];
    e.a = a;
    e.b = b;
    e.d = d;
    e.d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    found_count_ += static_cast<std::size_t>(e.d2 < reach * reach);
  }
  void build_contacts(std::span<const double> radius, std::span<const Species> species);

  bool computed_ = false;
  std::vector<Vec3> wrapped_;
  std::array<std::vector<std::uint32_t>, 2> ids_;  // particle indices per species
  std::array<Grid, 2> grid_;
  std::vector<std::uint32_t> cell_of_, fill_;  // scratch for grid building
  std::vector<Found> found_;
  std::size_t found_count_ = 0;
  std::vector<Contact> contacts_;
  std::vector<std::uint32_t> degree_, offset_;
  std::array<std::size_t, 3> by_type_{0, 0, 0};
};

/// Pair type of two species (LS for either mixed order).
inline PairType pair_type(Species a, Species b) {
  if (a != b) return PairType::LS;
  return a == Species::Large ? PairType::LL : PairType::SS;
}

}  // namespace jamlines::analysis
