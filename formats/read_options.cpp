// read_options: "--type-map 1:L,2:S" / "--type-radius 1:0.5" parsers, validation, species rule.
#include "formats/read_options.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

#include <fmt/core.h>

#include "formats/text_scan.hpp"

namespace jamlines {
namespace {

std::string lower(std::string_view s) {
  std::string r(s);
  std::transform(r.begin(), r.end(), r.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return r;
}

/// Calls on_entry(type, value_text) for each "TYPE:VALUE" of a comma-separated list.
template <class F>
void for_each_entry(std::string_view text, const char* what, F&& on_entry) {
  if (text::trim(text).empty()) throw std::invalid_argument(std::string("empty ") + what);
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string_view entry = text::trim(text.substr(pos, comma - pos));
    const std::size_t colon = entry.find(':');
    if (colon == std::string_view::npos)
      throw std::invalid_argument("entry " + text::quoted(entry) + ": expected TYPE:VALUE");
    const auto type = text::to_int(text::trim(entry.substr(0, colon)));
    if (!type || *type < 0 || *type > 1'000'000'000)
      throw std::invalid_argument("entry " + text::quoted(entry) + ": the atom type must be a non-negative integer");
    on_entry(static_cast<int>(*type), text::trim(entry.substr(colon + 1)), entry);
    pos = comma + 1;
  }
}

}  // namespace

std::map<int, Species> parse_type_species(std::string_view text) {
  std::map<int, Species> m;
  for_each_entry(text, "type map", [&](int type, std::string_view value, std::string_view entry) {
    const std::string v = lower(value);
    Species s{};
    if (v == "l" || v == "large" || v == "0") s = Species::Large;
    else if (v == "s" || v == "small" || v == "1") s = Species::Small;
    else throw std::invalid_argument("entry " + text::quoted(entry) + ": species must be L or S");
    if (!m.emplace(type, s).second)
      throw std::invalid_argument("atom type " + std::to_string(type) + " given twice");
  });
  return m;
}

std::map<int, double> parse_type_radius(std::string_view text) {
  std::map<int, double> m;
  for_each_entry(text, "type radius list", [&](int type, std::string_view value, std::string_view entry) {
    const auto r = text::to_double(value);
    if (!r || !std::isfinite(*r) || *r <= 0.0)
      throw std::invalid_argument("entry " + text::quoted(entry) + ": the radius must be a finite number > 0");
    if (!m.emplace(type, *r).second)
      throw std::invalid_argument("atom type " + std::to_string(type) + " given twice");
  });
  return m;
}

void validate(const ReadOptions& options) {
  for (const auto& [type, r] : options.type_radius)
    if (!std::isfinite(r) || r <= 0.0)
      throw std::invalid_argument("type radius of atom type " + std::to_string(type) + " must be finite and > 0");
  if (!std::isfinite(options.dt) || options.dt < 0.0)
    throw std::invalid_argument("dt must be finite and >= 0 (0 = unknown)");
}

std::vector<Species> species_from_radius(const std::vector<double>& radius) {
  std::vector<double> distinct;
  for (const double r : radius) {
    if (std::find(distinct.begin(), distinct.end(), r) != distinct.end()) continue;
    distinct.push_back(r);
    if (distinct.size() > 2)
      throw std::invalid_argument(fmt::format(
          "more than two distinct radii ({:g}, {:g}, {:g}, ...): give a type map (--type-map TYPE:L,TYPE:S) to "
          "name the species",
          distinct[0], distinct[1], distinct[2]));
  }
  const double r_large = distinct.empty() ? 0.0 : *std::max_element(distinct.begin(), distinct.end());
  std::vector<Species> s(radius.size());
  for (std::size_t i = 0; i < radius.size(); ++i) s[i] = radius[i] == r_large ? Species::Large : Species::Small;
  return s;
}

std::optional<std::pair<std::size_t, std::size_t>> species_size_conflict(const std::vector<double>& radius,
                                                                        const std::vector<Species>& species) {
  std::optional<std::size_t> small, large;
  for (std::size_t i = 0; i < radius.size() && i < species.size(); ++i) {
    auto& pick = species[i] == Species::Small ? small : large;
    const bool better = species[i] == Species::Small ? !pick || radius[i] > radius[*pick] : !pick || radius[i] < radius[*pick];
    if (better) pick = i;
  }
  if (small && large && radius[*small] > radius[*large]) return std::pair{*small, *large};
  return std::nullopt;
}

}  // namespace jamlines
