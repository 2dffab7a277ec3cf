// models_json: the rows of the closed-form tables as JSON (`jamlines model --json`).
#pragma once

#include "analysis/cli/json.hpp"
#include "analysis/models.hpp"

namespace jamlines::analysis {

/// large_skeleton is null at X_S = 1, where it diverges.
inline void to_json(cli::Json& j, const FurnasRow& r) {
  j = {{"X_S", r.x_s}, {"large_skeleton", r.large_skeleton}, {"small_matrix", r.small_matrix}, {"phi", r.phi}};
}

/// t_c and e are null where the pair type is overdamped.
inline void to_json(cli::Json& j, const RestitutionRow& r) {
  j = {{"delta", r.delta}, {"t_c_LL", r.t_c[0]}, {"t_c_LS", r.t_c[1]}, {"t_c_SS", r.t_c[2]},
       {"e_LL", r.e[0]},   {"e_LS", r.e[1]},     {"e_SS", r.e[2]}};
}

}  // namespace jamlines::analysis
