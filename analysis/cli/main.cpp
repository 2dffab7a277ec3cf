// main: the `jamlines` executable; dispatches to the subcommands that registered themselves.
#include <fmt/core.h>

#include <algorithm>
#include <exception>
#include <map>
#include <string>

#include "analysis/cli/subcommand.hpp"

namespace jamlines::cli {
std::vector<Subcommand>& registry() {
  static std::vector<Subcommand> r;
  return r;
}
}  // namespace jamlines::cli

int main(int argc, char** argv) {
  using namespace jamlines::cli;
  CLI::App app{"jamlines: analysis of jammed bidisperse packings (H5MD, LAMMPS dump, MercuryDPM .data)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("jamlines ") + JAMLINES_VERSION);
  auto& subs = registry();
  std::sort(subs.begin(), subs.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  std::map<CLI::App*, std::function<int()>> actions;
  for (auto& s : subs) {
    CLI::App* sub = app.add_subcommand(s.name, s.description);
    actions[sub] = s.setup(*sub);
  }
  // CLI11 would say "A subcommand is required" for a misspelt one: name it and list the valid.
  if (argc > 1 && argv[1][0] != '-' &&
      std::none_of(subs.begin(), subs.end(), [&](const auto& s) { return s.name == argv[1]; })) {
    std::string names;
    for (const auto& s : subs) names += (names.empty() ? "" : ", ") + s.name;
    fmt::print(stderr, "jamlines: error: unknown subcommand '{}': use one of {} (jamlines --help)\n", argv[1], names);
    return 1;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // One line, like every other error: CLI11 would add a second ("Run with --help ...").
    const std::string sub = argc > 1 && argv[1][0] != '-' ? std::string(argv[1]) + " " : "";
    fmt::print(stderr, "jamlines: error: {} (see jamlines {}--help)\n", e.what(), sub);
    return e.get_exit_code();
  }
  try {
    for (auto& [sub, action] : actions)
      if (sub->parsed()) return action();
  } catch (const std::exception& e) {
    fmt::print(stderr, "jamlines: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
