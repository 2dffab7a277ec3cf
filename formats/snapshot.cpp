// snapshot: small helpers of RunInfo, Parameters and Phase.
#include "formats/snapshot.hpp"

#include <algorithm>
#include <charconv>
#include <numbers>

namespace jamlines {

const char* to_string(Phase p) {
  switch (p) {
    case Phase::Initial: return "initial";
    case Phase::Compression: return "compression";
    case Phase::Relaxation: return "relaxation";
    case Phase::Loading: return "loading";
    case Phase::Unloading: return "unloading";
    case Phase::Unknown: break;
  }
  return "unknown";
}

std::optional<Phase> phase_from_string(const std::string& s) {
  for (int c = -1; c <= 4; ++c) {
    const auto p = static_cast<Phase>(c);
    if (s == to_string(p)) return p;
  }
  int code = 0;
  const auto* end = s.data() + s.size();
  const auto res = std::from_chars(s.data(), end, code);
  if (res.ec == std::errc() && res.ptr == end && code >= -1 && code <= 4) return static_cast<Phase>(code);
  return std::nullopt;
}

std::optional<double> Parameters::get_double(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return std::nullopt;
  if (const auto* d = std::get_if<double>(&it->second)) return *d;
  if (const auto* i = std::get_if<std::int64_t>(&it->second)) return static_cast<double>(*i);
  return std::nullopt;
}

std::optional<std::int64_t> Parameters::get_int(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return std::nullopt;
  if (const auto* i = std::get_if<std::int64_t>(&it->second)) return *i;
  return std::nullopt;
}

std::optional<std::string> Parameters::get_string(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return std::nullopt;
  if (const auto* s = std::get_if<std::string>(&it->second)) return *s;
  return std::nullopt;
}

std::size_t RunInfo::count(Species s) const {
  return static_cast<std::size_t>(std::count(species.begin(), species.end(), s));
}

std::optional<double> RunInfo::radius_of(Species s) const {
  for (std::size_t i = 0; i < species.size(); ++i)
    if (species[i] == s) return radius[i];
  return std::nullopt;
}

double RunInfo::size_ratio() const {
  const auto rl = radius_of(Species::Large);
  const auto rs = radius_of(Species::Small);
  return (rl && rs) ? *rs / *rl : 1.0;
}

double RunInfo::small_volume_concentration() const {
  double vl = 0.0, vs = 0.0;
  for (std::size_t i = 0; i < radius.size(); ++i) {
    const double v = radius[i] * radius[i] * radius[i];
    (species[i] == Species::Small ? vs : vl) += v;
  }
  return (vl + vs) > 0.0 ? vs / (vl + vs) : 0.0;
}

double RunInfo::solid_volume() const {
  double v = 0.0;
  for (const double r : radius) v += r * r * r;
  return 4.0 / 3.0 * std::numbers::pi * v;
}

}  // namespace jamlines
