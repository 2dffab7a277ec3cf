// modulus_json: one part of the bulk modulus at a transition as JSON (`jamlines modulus
// --json`): K with its error parts, the checks, and the fit it comes from. The per-frame
// curves are the report's to add (only with --curve).
#pragma once

#include "analysis/cli/fit_range_scan_json.hpp"
#include "analysis/cli/json.hpp"
#include "analysis/modulus.hpp"

namespace jamlines::analysis {

inline void to_json(cli::Json& j, const ModulusPart& p) {
  const bool have = p.status != PartStatus::failed;  // a failed part has no K
  j = {{"name", p.name},
       {"pressure", p.pressure},
       {"status", to_string(p.status)},
       {"reason", p.reason},
       {"K", have ? std::optional(p.k) : std::nullopt},
       {"error", have ? p.error.total() : std::nullopt},
       {"error_stat", have ? p.error.stat : std::nullopt},
       {"error_sys", have ? std::optional(p.error.sys) : std::nullopt},
       {"jammed", have ? std::optional(p.status == PartStatus::ok) : std::nullopt},
       {"interpolation", p.interpolation()},
       {"five_point", p.five_point_at_eval},
       {"share_L", p.share_l},
       {"share_S", p.share_s}};
  if (p.scan) {
    j["belongs_to"] = p.belongs_to;
    j["phi_ref_of_fit"] = p.phi_ref;
    j["fit_rule"] = p.fit_rule;
    j["choice"] = p.scan->choice;
    if (p.scan->systematic) j["fit_window"] = systematic_window(*p.scan);
  }
  j["fit"] = p.fit;
}

}  // namespace jamlines::analysis
