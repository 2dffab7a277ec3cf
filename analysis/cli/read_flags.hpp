// read_flags: the reader flags every subcommand that opens a trajectory shares (glue only).
#pragma once

#include <CLI/CLI.hpp>
#include <stdexcept>
#include <string>

#include "formats/read_options.hpp"
#include "formats/trajectory_reader.hpp"

namespace jamlines::cli {

/// --type-map, --type-radius and --dt, turned into the ReadOptions of open_any().
/// Usage: `ReadFlags flags; flags.add_to(sub);` in the setup, `flags.options()` in the action.
struct ReadFlags {
  std::string type_map;     ///< "1:L,2:S": LAMMPS atom type -> species
  std::string type_radius;  ///< "1:0.5,2:0.075": LAMMPS atom type -> radius (dump's length unit)
  double dt = 0.0;          ///< time step (units of t_u) for dumps without a time; 0 = unknown

  void add_to(CLI::App& sub) {
    sub.add_option("--type-map", type_map,
                   "LAMMPS atom type -> species, e.g. 1:L,2:S (default: species from the radius, larger = L)");
    sub.add_option("--type-radius", type_radius,
                   "LAMMPS atom type -> radius, e.g. 1:0.5,2:0.075, for dumps without a radius column");
    sub.add_option("--dt", dt, "time step, so that time = step * dt for LAMMPS dumps without ITEM: TIME");
  }

  /// The parsed, validated options; std::invalid_argument names the flag at fault.
  ReadOptions options() const {
    ReadOptions o;
    const auto with_flag = [](const char* flag, auto&& parse) {
      try {
        return parse();
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string(flag) + ": " + e.what());
      }
    };
    if (!type_map.empty()) o.type_species = with_flag("--type-map", [&] { return parse_type_species(type_map); });
    if (!type_radius.empty()) o.type_radius = with_flag("--type-radius", [&] { return parse_type_radius(type_radius); });
    o.dt = dt;
    with_flag("--dt", [&] {
      validate(o);
      return 0;
    });
    return o;
  }
};

}  // namespace jamlines::cli
