// integer_flag: the check of integer flags (--frame, --k, --threads; glue only). CLI11 alone
// would wrap "-1" into an unsigned 18446744073709551615, read "" as 0 and print a 309-digit
// bound for a value out of range; this says what is allowed in one short line.
#pragma once

#include <CLI/CLI.hpp>

#include <charconv>
#include <cstdint>
#include <string>

namespace jamlines::cli {

/// A validator for an integer flag: the whole text an integer in [min, max], else
/// "FLAG: must be an integer >= MIN, got 'TEXT'" (CLI11 prefixes the flag).
inline CLI::Validator integer_in(std::int64_t min, std::int64_t max = INT64_MAX) {
  const std::string allowed = max == INT64_MAX ? "an integer >= " + std::to_string(min)
                                               : "an integer in [" + std::to_string(min) + ", " +
                                                     std::to_string(max) + "]";
  return CLI::Validator(
      [min, max, allowed](std::string& text) -> std::string {
        std::int64_t v = 0;
        const char* end = text.data() + text.size();
        const auto res = std::from_chars(text.data(), end, v);
        if (text.empty() || res.ec != std::errc() || res.ptr != end || v < min || v > max)
          return "must be " + allowed + ", got '" + text + "'";
        return {};
      },
      allowed);
}

}  // namespace jamlines::cli
