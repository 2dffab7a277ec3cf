// subcommand: how each `jamlines <subcommand>` file registers itself (glue only).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace jamlines::cli {

/// A subcommand adds its options to `sub` and returns the action to run when chosen.
/// The action returns the process exit code; it may throw (main prints one line, exits 1).
using Setup = std::function<std::function<int()>(CLI::App& sub)>;

struct Subcommand {
  std::string name, description;
  Setup setup;
};

std::vector<Subcommand>& registry();

/// Put `static const jamlines::cli::Registration reg{"name", "what it does", setup};`
/// in the subcommand's own file; main.cpp discovers it.
struct Registration {
  Registration(std::string name, std::string description, Setup setup) {
    registry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

}  // namespace jamlines::cli
