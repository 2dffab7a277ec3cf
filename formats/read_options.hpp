// read_options: parsing and validation of ReadOptions (--type-map, --type-radius, --dt)
// and the one rule that assigns species to the particles of a foreign dump.
#pragma once

#include <map>
#include <optional>
#include <utility>
#include <string>
#include <string_view>
#include <vector>

#include "formats/snapshot.hpp"
#include "formats/trajectory_reader.hpp"

namespace jamlines {

/// Parses "1:L,2:S" (atom type : species; species written L, S, large, small, 0 or 1,
/// any case; spaces allowed around the separators) into ReadOptions::type_species.
/// Throws std::invalid_argument naming the bad entry (the caller adds the flag's name).
std::map<int, Species> parse_type_species(std::string_view text);
/// Parses "1:0.5,2:0.075" (atom type : radius, finite and > 0, in the dump's length unit)
/// into ReadOptions::type_radius. Throws std::invalid_argument naming the bad entry.
std::map<int, double> parse_type_radius(std::string_view text);

/// Checks the options once at the edge (open_any and the readers call it): radii finite
/// and > 0, dt finite and >= 0. Throws std::invalid_argument naming the bad field.
void validate(const ReadOptions& options);

/// Species of each particle from its radius, the rule of every foreign dump without a
/// type map: two distinct radii -> the larger is Large, the smaller Small; one radius ->
/// all Large; more than two -> std::invalid_argument (the caller names the file), since
/// a polydisperse packing has no two species to compare without a map.
std::vector<Species> species_from_radius(const std::vector<double>& radius);

/// A small particle larger than a large one (delta = r_S / r_L > 1) means the species were
/// named the wrong way round (a type map 1:S,2:L for types of radius 0.5 and 0.2): returns
/// the indices (small, large) of the largest small and the smallest large particle when
/// r_small > r_large, for the reader's error; nullopt when the species are consistent.
std::optional<std::pair<std::size_t, std::size_t>> species_size_conflict(const std::vector<double>& radius,
                                                                        const std::vector<Species>& species);

}  // namespace jamlines
