// main: the `jamlines` executable; dispatches to the subcommands that registered themselves.
#include <fmt/core.h>

#include <algorithm>
#include <exception>
#include <map>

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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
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
