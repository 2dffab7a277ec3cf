// test_json: each result's to_json (analysis/cli/*_json.hpp), written by json_text and
// parsed back, against the struct's fields: the keys, their order and the value types that
// the Python scripts and the campaign read.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "analysis/cli/fit_range_scan_json.hpp"
#include "analysis/cli/json.hpp"
#include "analysis/cli/models_json.hpp"
#include "analysis/cli/modulus_json.hpp"
#include "analysis/cli/power_law_fit_json.hpp"
#include "analysis/cli/transitions_json.hpp"

namespace {

namespace ja = jamlines::analysis;
using jamlines::cli::Json;
using jamlines::cli::json_text;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// What a reader sees: the text parsed back.
template <class T>
Json round_trip(const T& value) {
  return Json::parse(json_text(Json(value)));
}

std::vector<std::string> keys(const Json& j) {
  std::vector<std::string> k;
  for (const auto& [key, v] : j.items()) k.push_back(key);
  return k;
}

/// The number as written, bit for bit.
void expect_number(const Json& j, double want) {
  ASSERT_TRUE(j.is_number()) << j.dump();
  EXPECT_EQ(j.get<double>(), want) << j.dump();
  if (std::trunc(want) == want && std::fabs(want) < 1e16)
    EXPECT_TRUE(j.is_number_integer()) << "an integral double is written as an integer: " << j.dump();
  else
    EXPECT_TRUE(j.is_number_float()) << j.dump();
}

ja::PowerLawFit sample_fit() {
  ja::PowerLawFit f;
  f.status = ja::FitStatus::converged;
  f.message = "converged after 7 iterations";
  f.params = ja::PowerLawParams{0.7102000000000001, 1.2345678901234567, 2.2};
  f.errors = ja::PowerLawParams{1e-5, 0.01, 0.3};
  Eigen::Matrix3d c;
  c << 1e-10, 2e-9, 3e-8, 2e-9, 1e-4, 5e-5, 3e-8, 5e-5, 0.09;
  f.covariance = c;
  f.chi2 = 3.0e-7;
  f.n_points = 20;
  f.n_dropped = 2;
  f.dof = 17;
  f.iterations = 7;
  f.phi_min = 0.7111;
  f.phi_max = 0.73;
  return f;
}

TEST(Json, TextWritesNumbersAsBefore) {
  const Json j = Json::parse(json_text(Json{{"count", 5.0},
                                            {"neg_zero", -0.0},
                                            {"big", 1e16},
                                            {"third", 1.0 / 3.0},
                                            {"nan", kNaN},
                                            {"inf", -kInf},
                                            {"none", std::optional<double>()},
                                            {"some", std::optional<double>(0.25)}}));
  EXPECT_EQ(keys(j), (std::vector<std::string>{"count", "neg_zero", "big", "third", "nan", "inf", "none", "some"}));
  EXPECT_TRUE(j["count"].is_number_integer());
  EXPECT_EQ(j["count"].get<std::int64_t>(), 5);
  EXPECT_TRUE(j["neg_zero"].is_number_integer());
  EXPECT_TRUE(j["big"].is_number_float());
  EXPECT_EQ(j["third"].get<double>(), 1.0 / 3.0);  // shortest form that reads back exactly
  EXPECT_TRUE(j["nan"].is_null());
  EXPECT_TRUE(j["inf"].is_null());
  EXPECT_TRUE(j["none"].is_null());
  EXPECT_EQ(j["some"].get<double>(), 0.25);
  // Bytes that are not UTF-8 (a file name) do not make the output fail.
  EXPECT_NO_THROW(Json::parse(json_text(Json{{"file", std::string("run\xff.h5")}})));
  EXPECT_EQ(json_text(Json::object()), "{}\n");
}

TEST(Json, PowerLawFit) {
  const auto f = sample_fit();
  const Json j = round_trip(f);
  EXPECT_EQ(keys(j), (std::vector<std::string>{"status", "message", "phi_J", "a", "P0", "errors", "covariance",
                                               "phi_J_fixed", "chi2", "dof", "points", "dropped", "phi_min",
                                               "phi_max", "iterations"}));
  EXPECT_EQ(j["status"], "converged");
  EXPECT_EQ(j["message"], f.message);
  expect_number(j["phi_J"], f.params->phi_j);
  expect_number(j["a"], f.params->a);
  expect_number(j["P0"], f.params->p0);
  EXPECT_EQ(keys(j["errors"]), (std::vector<std::string>{"phi_J", "a", "P0"}));
  expect_number(j["errors"]["a"], f.errors->a);
  ASSERT_EQ(j["covariance"].size(), 3u);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) expect_number(j["covariance"][r][c], (*f.covariance)(r, c));
  EXPECT_EQ(j["phi_J_fixed"], false);
  expect_number(j["chi2"], f.chi2);
  expect_number(j["dof"], 17);
  expect_number(j["points"], 20);
  expect_number(j["dropped"], 2);
  expect_number(j["iterations"], 7);
  expect_number(j["phi_max"], f.phi_max);

  ja::PowerLawFit none;  // insufficient data: no parameters, no errors
  none.chi2 = kNaN;
  const Json n = round_trip(none);
  for (const char* k : {"phi_J", "a", "P0", "errors", "covariance", "chi2"}) EXPECT_TRUE(n[k].is_null()) << k;
  EXPECT_EQ(n["status"], "insufficient-data");
}

TEST(Json, RangeScanRowsErrorsAndWindow) {
  ja::RangeScan scan;
  for (std::size_t n = 3; n < 8; ++n) scan.rows.push_back({n, 0.7 + 0.001 * static_cast<double>(n), sample_fit(),
                                                           n == 5 ? std::optional(0.125) : std::nullopt});
  const Json row = round_trip(scan.rows[2]);
  EXPECT_EQ(keys(row), (std::vector<std::string>{"n", "phi_max", "sensitivity", "fit"}));
  expect_number(row["n"], 5);
  expect_number(row["phi_max"], scan.rows[2].phi_max);
  expect_number(row["sensitivity"], 0.125);
  EXPECT_TRUE(round_trip(scan.rows[0])["sensitivity"].is_null());
  EXPECT_EQ(row["fit"], round_trip(scan.rows[2].fit));

  const Json e = round_trip(ja::ErrorParts{0.03, 0.04});
  EXPECT_EQ(keys(e), (std::vector<std::string>{"stat", "sys", "total"}));
  expect_number(e["total"], *ja::ErrorParts{0.03, 0.04}.total());
  EXPECT_TRUE(round_trip(ja::ErrorParts{std::nullopt, 0.04})["stat"].is_null());

  EXPECT_TRUE(ja::systematic_window(scan).is_null());
  scan.systematic = ja::RangeSystematic{1, 3, 3, {}};
  const Json w = Json::parse(json_text(ja::systematic_window(scan)));
  EXPECT_EQ(keys(w), (std::vector<std::string>{"n_first", "n_last", "fits"}));
  EXPECT_EQ(w["n_first"], 4);
  EXPECT_EQ(w["n_last"], 6);
  EXPECT_EQ(w["fits"], 3);
}

ja::DerivativePeak sample_peak(double phi) {
  ja::DerivativePeak p;
  p.index = 12;
  p.phi = phi;
  p.phi_grid = phi + 1e-4;
  p.height = 41.5;
  p.prominence = 39.25;
  p.fwhm = 0.003;
  p.left_half = 0.001;
  p.noise_n = 2e-4;
  p.noise = 3.5;
  p.significance = 11.2;
  return p;
}

TEST(Json, TransitionPeaksAndCriterion) {
  const auto p = sample_peak(0.7102);
  const Json jp = round_trip(p);
  EXPECT_EQ(keys(jp), (std::vector<std::string>{"phi", "phi_grid", "height", "prominence", "fwhm", "left_half_width",
                                                "right_half_width", "noise_n", "noise", "significance", "at_edge"}));
  expect_number(jp["phi"], p.phi);
  expect_number(jp["fwhm"], *p.fwhm);
  expect_number(jp["left_half_width"], *p.left_half);
  EXPECT_TRUE(jp["right_half_width"].is_null());
  expect_number(jp["significance"], p.significance);
  EXPECT_EQ(jp["at_edge"], false);

  ja::Transition t;
  t.species = "L";
  t.peak = p;
  t.phi_j = p.phi;
  t.at = {{"phi_tilde", ja::JammedSideValue{0.6499999999999999, 4, true}}, {"alpha_SS", std::nullopt}};
  t.energy_ratio = 1e-9;
  const Json jt = round_trip(t);
  EXPECT_EQ(keys(jt), (std::vector<std::string>{"species", "phi_J", "peak", "time", "window_inside_jump",
                                                "energy_ratio", "at_transition"}));
  EXPECT_EQ(jt["peak"], jp);
  EXPECT_TRUE(jt["time"].is_null());
  EXPECT_EQ(keys(jt["energy_ratio"]), (std::vector<std::string>{"E_kin_over_E_pot", "at_phi", "note"}));
  expect_number(jt["energy_ratio"]["E_kin_over_E_pot"], 1e-9);
  EXPECT_EQ(keys(jt["at_transition"]), (std::vector<std::string>{"phi_tilde", "alpha_SS"}));
  EXPECT_EQ(keys(jt["at_transition"]["phi_tilde"]), (std::vector<std::string>{"value", "frames", "extrapolated"}));
  expect_number(jt["at_transition"]["phi_tilde"]["value"], 0.6499999999999999);
  expect_number(jt["at_transition"]["phi_tilde"]["frames"], 4);
  EXPECT_TRUE(jt["at_transition"]["alpha_SS"].is_null());

  ja::SecondTransitionCandidate k;
  k.peak = sample_peak(0.8702);
  k.rate_ratio = kInf;  // rate_peak <= 0
  k.rise_share = 0.75;
  k.resolved = true;
  const Json jk = round_trip(k);
  EXPECT_EQ(keys(jk), (std::vector<std::string>{"peak", "separation_ratio", "n_L_at_first", "n_S_at_first",
                                                "small_ratio_at_first", "rate_first", "rate_peak", "rate_ratio",
                                                "rise_after_first", "rise", "rise_share", "rise_significance",
                                                "steepest", "passed"}));
  EXPECT_TRUE(jk["rate_ratio"].is_null());
  expect_number(jk["rise_share"], 0.75);
  EXPECT_EQ(keys(jk["passed"]), (std::vector<std::string>{"significant", "resolved", "small_rattlers_at_first",
                                                          "joins_late", "carries_rise"}));
  EXPECT_EQ(jk["passed"]["resolved"], true);

  const ja::TransitionOptions o;
  const Json th = round_trip(o);
  EXPECT_EQ(keys(th), (std::vector<std::string>{"significance", "separation", "min_separation_points",
                                                "max_small_ratio_at_first", "first_probe", "min_rise_share",
                                                "max_rate_ratio", "rise_window", "top_probe"}));
  expect_number(th["significance"], o.significance);
  expect_number(th["min_separation_points"], static_cast<double>(o.second.min_separation_points));
  expect_number(th["rise_window"], o.second.rise_window);
}

TEST(Json, TransitionsReport) {
  jamlines::cli::TransitionsReport rep;
  rep.file = "series.tsv";
  rep.phase = "unloading";
  auto& r = rep.result;
  r.phi = {0.70, 0.71, 0.72};
  r.dn_l = {1.0, kNaN, 3.5};
  r.noise_dn_l = {0.5, 0.5, 0.5};
  r.noise_n_l = 1e-3;
  r.peaks_l = {sample_peak(0.71)};
  r.main_l = sample_peak(0.71);
  r.first.species = "L";
  r.second_verdict = "no second transition";
  rep.jammed_side = "frames with phi_J < phi <= phi_J + 0.005";
  const Json j = round_trip(rep);
  EXPECT_EQ(keys(j), (std::vector<std::string>{"file", "phase", "branch", "noise", "first", "second",
                                               "second_verdict", "second_criterion", "jammed_side", "main_peaks",
                                               "significant_peaks", "derivative"}));
  EXPECT_EQ(keys(j["branch"]), (std::vector<std::string>{"frames", "duplicates_dropped", "phi_min", "phi_max"}));
  expect_number(j["branch"]["frames"], 3);
  expect_number(j["noise"]["n_L"], 1e-3);
  EXPECT_TRUE(j["noise"]["n_S"].is_null());  // no small particles
  EXPECT_TRUE(j["second"].is_null());
  EXPECT_EQ(keys(j["second_criterion"]), (std::vector<std::string>{"found", "thresholds", "candidate"}));
  EXPECT_TRUE(j["second_criterion"]["candidate"].is_null());
  EXPECT_EQ(j["main_peaks"]["n_L"], round_trip(*r.main_l));
  EXPECT_TRUE(j["main_peaks"]["n_S"].is_null());
  EXPECT_EQ(j["significant_peaks"]["n_L"].size(), 1u);
  EXPECT_TRUE(j["significant_peaks"]["n_S"].is_array());
  EXPECT_TRUE(j["significant_peaks"]["n_S"].empty());
  EXPECT_EQ(keys(j["derivative"]),
            (std::vector<std::string>{"phi", "dn_L_dphi", "dn_S_dphi", "noise_dn_L_dphi", "noise_dn_S_dphi"}));
  expect_number(j["derivative"]["dn_L_dphi"][0], 1.0);
  EXPECT_TRUE(j["derivative"]["dn_L_dphi"][1].is_null());
  expect_number(j["derivative"]["dn_L_dphi"][2], 3.5);
  EXPECT_TRUE(j["derivative"]["dn_S_dphi"].empty());
}

TEST(Json, ModulusPart) {
  ja::ModulusPart p;
  p.name = "K_L";
  p.pressure = "P_L";
  p.status = ja::PartStatus::ok;
  p.reason = "from the fit of P_L";
  p.k = 0.7512345;
  p.error = {0.01, 0.02};
  p.five_point_at_eval = 0.74;
  p.belongs_to = "first";
  p.phi_ref = 0.7102;
  p.fit_rule = "plateau";
  p.scan = ja::RangeScan{};
  p.scan->choice = "plateau: n = 12";
  p.fit = sample_fit();
  const Json j = round_trip(p);
  EXPECT_EQ(keys(j), (std::vector<std::string>{"name", "pressure", "status", "reason", "K", "error", "error_stat",
                                               "error_sys", "jammed", "interpolation", "five_point", "share_L",
                                               "share_S", "belongs_to", "phi_ref_of_fit", "fit_rule", "choice",
                                               "fit"}));
  expect_number(j["K"], p.k);
  expect_number(j["error"], *p.error.total());
  expect_number(j["error_stat"], 0.01);
  expect_number(j["error_sys"], 0.02);
  EXPECT_EQ(j["jammed"], true);
  EXPECT_EQ(j["interpolation"], false);
  EXPECT_TRUE(j["share_L"].is_null());
  EXPECT_EQ(j["choice"], "plateau: n = 12");
  EXPECT_EQ(j["fit"], round_trip(*p.fit));

  ja::ModulusPart failed;  // no K, no errors, no fit; a contact-type part has no scan
  failed.name = "K_LS";
  failed.share_l = 0.5;
  const Json f = round_trip(failed);
  for (const char* k : {"K", "error", "error_stat", "error_sys", "jammed", "fit"}) EXPECT_TRUE(f[k].is_null()) << k;
  EXPECT_EQ(f["status"], "failed");
  expect_number(f["share_L"], 0.5);
  EXPECT_FALSE(f.contains("belongs_to"));
}

TEST(Json, ModelRows) {
  const Json fr = round_trip(ja::FurnasRow{1.0, kInf, 0.64, 0.64});
  EXPECT_EQ(keys(fr), (std::vector<std::string>{"X_S", "large_skeleton", "small_matrix", "phi"}));
  expect_number(fr["X_S"], 1.0);
  EXPECT_TRUE(fr["large_skeleton"].is_null());
  expect_number(fr["phi"], 0.64);

  ja::RestitutionRow r;
  r.delta = 0.05;
  r.t_c[0] = 2.5;
  r.e[0] = 0.97;
  const Json jr = round_trip(r);
  EXPECT_EQ(keys(jr), (std::vector<std::string>{"delta", "t_c_LL", "t_c_LS", "t_c_SS", "e_LL", "e_LS", "e_SS"}));
  expect_number(jr["t_c_LL"], 2.5);
  expect_number(jr["e_LL"], 0.97);
  EXPECT_TRUE(jr["t_c_SS"].is_null());
  EXPECT_TRUE(jr["e_SS"].is_null());
}

}  // namespace
