// transitions_json: the jamming transitions of a branch as JSON (`jamlines transitions
// --json`): the peaks, each transition with its jammed-side quantities, the second-transition
// criterion with its thresholds, and the derivative curves.
#pragma once

#include <string>

#include "analysis/cli/json.hpp"
#include "analysis/transitions.hpp"

namespace jamlines::analysis {

inline void to_json(cli::Json& j, const DerivativePeak& p) {
  j = {{"phi", p.phi},
       {"phi_grid", p.phi_grid},
       {"height", p.height},
       {"prominence", p.prominence},
       {"fwhm", p.fwhm},
       {"left_half_width", p.left_half},
       {"right_half_width", p.right_half},
       {"noise_n", p.noise_n},
       {"noise", p.noise},
       {"significance", p.significance},
       {"at_edge", p.at_edge}};
}

inline void to_json(cli::Json& j, const JammedSideValue& v) {
  j = {{"value", v.value}, {"frames", v.frames}, {"extrapolated", v.extrapolated}};
}

inline void to_json(cli::Json& j, const Transition& t) {
  j = {{"species", t.species}, {"phi_J", t.phi_j}, {"peak", t.peak}, {"time", t.time},
       {"window_inside_jump", t.window_inside_jump}};
  j["energy_ratio"] = {{"E_kin_over_E_pot", t.energy_ratio},
                       {"at_phi", t.energy_ratio_phi},
                       {"note", "at the first jammed-side frame above phi_J (the arrows of Fig. 2)"}};
  auto& at = j["at_transition"] = cli::Json::object();
  for (const auto& [name, v] : t.at) at[name] = v;
}

inline void to_json(cli::Json& j, const SecondTransitionCandidate& k) {
  j = {{"peak", k.peak},
       {"separation_ratio", k.separation_ratio},
       {"n_L_at_first", k.n_l_at_first},
       {"n_S_at_first", k.n_s_at_first},
       {"small_ratio_at_first", k.small_ratio_at_first},
       {"rate_first", k.rate_first},
       {"rate_peak", k.rate_peak},
       {"rate_ratio", k.rate_ratio},
       {"rise_after_first", k.rise_after_first},
       {"rise", k.rise},
       {"rise_share", k.rise_share},
       {"rise_significance", k.rise_significance},
       {"steepest", k.steepest}};
  j["passed"] = {{"significant", k.significant},
                 {"resolved", k.resolved},
                 {"small_rattlers_at_first", k.small_rattlers_at_first},
                 {"joins_late", k.joins_late},
                 {"carries_rise", k.carries_rise}};
}

/// The thresholds of the second-transition criterion (the significance is the peaks').
inline void to_json(cli::Json& j, const TransitionOptions& o) {
  j = {{"significance", o.significance},
       {"separation", o.second.separation},
       {"min_separation_points", o.second.min_separation_points},
       {"max_small_ratio_at_first", o.second.max_small_ratio_at_first},
       {"first_probe", o.second.first_probe},
       {"min_rise_share", o.second.min_rise_share},
       {"max_rate_ratio", o.second.max_rate_ratio},
       {"rise_window", o.second.rise_window},
       {"top_probe", o.second.top_probe}};
}

}  // namespace jamlines::analysis

namespace jamlines::cli {

/// What `jamlines transitions` reports: the result on one branch of a series and the
/// options it was found with.
struct TransitionsReport {
  std::string file, phase;
  analysis::TransitionOptions options;
  analysis::TransitionResult result;
  std::string jammed_side;  ///< how the quantities at a transition are taken, in words
};

inline void to_json(Json& j, const TransitionsReport& t) {
  const auto& r = t.result;
  j = {{"file", t.file}, {"phase", t.phase}};
  j["branch"] = {{"frames", r.phi.size()},
                 {"duplicates_dropped", r.duplicates_dropped},
                 {"phi_min", r.phi.front()},
                 {"phi_max", r.phi.back()}};
  j["noise"] = {{"n_L", r.dn_l.empty() ? std::optional<double>() : r.noise_n_l},
                {"n_S", r.dn_s.empty() ? std::optional<double>() : r.noise_n_s}};
  j["first"] = r.first;
  j["second"] = r.second;
  j["second_verdict"] = r.second_verdict;
  j["second_criterion"] = {{"found", r.second_check.found},
                           {"thresholds", t.options},
                           {"candidate", r.second_check.candidate}};
  j["jammed_side"] = t.jammed_side;
  j["main_peaks"] = {{"n_L", r.main_l}, {"n_S", r.main_s}};
  j["significant_peaks"] = {{"n_L", r.peaks_l}, {"n_S", r.peaks_s}};
  j["derivative"] = {{"phi", r.phi},
                     {"dn_L_dphi", r.dn_l},
                     {"dn_S_dphi", r.dn_s},
                     {"noise_dn_L_dphi", r.noise_dn_l},
                     {"noise_dn_S_dphi", r.noise_dn_s}};
}

}  // namespace jamlines::cli
