// json: the --json output of every subcommand. Each result has one
// `to_json(Json&, const Result&)` (found by ADL), in the cli-side file named for the result
// (*_json.hpp), so that the analysis kernels know nothing of JSON; print_json writes it.
#pragma once

#include <fmt/core.h>

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace jamlines::cli {

/// Keys in insertion order: the order in which a result defines its fields.
using Json = nlohmann::ordered_json;

namespace json_detail {
// An integral double below 1e16 is written without a fraction ("5", not "5.0"), as fmt's
// shortest form writes it: readers such as Python's json then see counts held in doubles
// (frame, N_L, contacts_LL) as integers.
inline void integral_doubles_as_integers(Json& j) {
  if (j.is_number_float()) {
    const double x = j.get<double>();
    if (std::isfinite(x) && std::trunc(x) == x && std::fabs(x) < 1e16) j = static_cast<std::int64_t>(x);
  } else if (j.is_structured()) {
    for (auto& v : j) integral_doubles_as_integers(v);
  }
}
}  // namespace json_detail

/// The text of `j`: indented by two, non-finite numbers as null (JSON has no NaN), bytes
/// that are not UTF-8 (a file name, a stored parameter) replaced rather than fatal.
inline std::string json_text(Json j) {
  json_detail::integral_doubles_as_integers(j);
  return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

inline void print_json(const Json& j) { fmt::print("{}", json_text(j)); }

}  // namespace jamlines::cli

// std::optional as the value or null (nlohmann 3.11 has no serializer of its own for it).
namespace nlohmann {
template <class T>
struct adl_serializer<std::optional<T>> {
  template <class BasicJson>
  static void to_json(BasicJson& j, const std::optional<T>& v) {
    if (v)
      j = *v;
    else
      j = nullptr;
  }
  template <class BasicJson>
  static void from_json(const BasicJson& j, std::optional<T>& v) {
    if (j.is_null())
      v.reset();
    else
      v = j.template get<T>();
  }
};
}  // namespace nlohmann
