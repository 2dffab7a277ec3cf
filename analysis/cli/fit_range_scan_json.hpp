// fit_range_scan_json: the fit-range scan as JSON (fit, modulus): one row per fit range, the
// error parts of the chosen fit, and the window of fits its systematic error comes from.
#pragma once

#include "analysis/cli/json.hpp"
#include "analysis/cli/power_law_fit_json.hpp"
#include "analysis/fit_range_scan.hpp"

namespace jamlines::analysis {

inline void to_json(cli::Json& j, const RangeScanRow& r) {
  j = {{"n", r.n}, {"phi_max", r.phi_max}, {"sensitivity", r.sensitivity}, {"fit", r.fit}};
}

inline void to_json(cli::Json& j, const ErrorParts& e) {
  j = {{"stat", e.stat}, {"sys", e.sys}, {"total", e.total()}};
}

/// The window of fits behind the chosen fit's systematic error: its first and last number
/// of points and its usable fits; null without a choice.
inline cli::Json systematic_window(const RangeScan& s) {
  if (!s.systematic) return nullptr;
  const auto& w = *s.systematic;
  return {{"n_first", s.rows[w.first].n}, {"n_last", s.rows[w.last].n}, {"fits", w.n_fits}};
}

}  // namespace jamlines::analysis
