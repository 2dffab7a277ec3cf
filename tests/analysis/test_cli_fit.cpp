// test_cli_fit: runs the built `jamlines transitions|fit|modulus|model` on a synthetic
// series.tsv (known transitions and power laws) and on bad input; checks the numbers, that
// --json is valid JSON, and that every error is one line with a non-zero exit.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/series_tsv.hpp"

namespace {

namespace fs = std::filesystem;

struct Result {
  int rc = -1;
  std::string out, err;
};

double logistic(double x, double c, double w) {
  return 1.0 / (1.0 + std::exp(-(x - c) / w));
}
double pos(double x) {
  return x > 0 ? x : 0.0;
}

// Unloading (and a shifted loading) branch of a delta = 0.15, X_S = 0.1 packing: n_L jumps at
// 0.71, n_S rises smoothly and jumps at 0.87 (Fig. 4(a)); P_LL = 2.2 (phi - 0.7102)^1.2,
// P_LS = 0.35 (phi - 0.752)^1.35, P_SS = 0.9 (phi - 0.8702)^1.25; small noise. Every column
// of the contract, named by analysis::series_columns, in its order.
std::string synthetic_series(unsigned seed,
                             const std::function<void(std::map<std::string, double>&, int)>& edit = {}) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const auto& cols = jamlines::analysis::series_columns(false);
  std::ostringstream out;
  out.precision(17);
  out << "# synthetic series for test_cli_fit\n";
  for (std::size_t c = 0; c < cols.size(); ++c) out << (c ? "\t" : "") << cols[c].name;
  out << "\n";
  const int n = 251;
  int frame = 0;
  for (int branch = 0; branch < 2; ++branch)
    for (int k = 0; k < n; ++k, ++frame) {
      const double phi = branch == 0 ? 0.70 + 1e-3 * k : 0.95 - 1e-3 * k;
      const double q = phi - (branch == 0 ? 0.004 : 0.0);
      const double nl =
          std::clamp(0.95 * logistic(q, 0.71, 5e-4) + 0.03 * pos(q - 0.71) / 0.1 + 0.002 * g(rng), 0.0, 1.0);
      const double ns =
          std::clamp(0.03 * logistic(q, 0.71, 5e-4) + 0.25 * std::clamp((q - 0.72) / 0.14, 0.0, 1.0) +
                         0.55 * logistic(q, 0.87, 7e-4) + 0.02 * pos(q - 0.87) / 0.1 + 0.002 * g(rng),
                     0.0, 1.0);
      auto noisy = [&](double v) { return v > 0 ? v * (1 + 0.002 * g(rng)) : 0.0; };
      const double pll = noisy(2.2 * std::pow(pos(q - 0.7102), 1.2)),
                   pls = noisy(0.35 * std::pow(pos(q - 0.752), 1.35)),
                   pss = noisy(0.9 * std::pow(pos(q - 0.8702), 1.25));
      const double P = pll + pls + pss;
      std::map<std::string, double> v = {{"frame", frame},
                                         {"step", 1000.0 * frame},
                                         {"time", 10.0 * frame},
                                         {"phi", phi},
                                         {"phi_tilde", phi * (0.9 * nl + 0.1 * ns)},
                                         {"phi_tilde_L", phi * 0.9 * nl},
                                         {"phi_tilde_S", phi * 0.1 * ns},
                                         {"N_L", 177},
                                         {"N_S", 5823},
                                         {"Ntilde_L", std::floor(177 * nl)},
                                         {"Ntilde_S", std::floor(5823 * ns)},
                                         {"n_L", nl},
                                         {"n_S", ns},
                                         {"c_L", nl},
                                         {"c_S", ns},
                                         {"Z", 6 * nl},
                                         {"Z_tilde", 6 + 10 * pos(q - 0.71)},
                                         {"Z_tilde_LL", 5 * nl},
                                         {"Z_tilde_LS", 1.5 * ns},
                                         {"Z_tilde_SS", 4.5 * ns},
                                         {"Z_tilde_SL", 0.5 * nl},
                                         {"contacts_LL", 400},
                                         {"contacts_LS", 300},
                                         {"contacts_SS", 900},
                                         {"alpha_LL", 2 * pll},
                                         {"alpha_LS", 2 * pls},
                                         {"alpha_SS", 2 * pss},
                                         {"alpha_max_LL", 10 * pll},
                                         {"alpha_max_LS", 10 * pls},
                                         {"alpha_max_SS", 10 * pss},
                                         {"P", P},
                                         {"P_LL", pll},
                                         {"P_LS", pls},
                                         {"P_SS", pss},
                                         {"P_L", pll + pls / 2},
                                         {"P_S", pss + pls / 2},
                                         {"E_kin", 1e-6 * 150 * P * P + 1e-12},
                                         {"E_pot", 150 * P * P}};
      if (edit) edit(v, frame);
      for (std::size_t c = 0; c < cols.size(); ++c) {
        if (c) out << "\t";
        const auto& name = cols[c].name;
        if (name == "phase")
          out << (branch == 0 ? "loading" : "unloading");
        else if (!v.count(name) || std::isnan(v[name]))
          out << "NA";
        else
          out << v[name];
      }
      out << "\n";
    }
  return out.str();
}

class CliFit : public ::testing::Test {
 protected:
  void SetUp() override {
    exe_ = std::string(JAMLINES_BIN_DIR) + "/jamlines";
    if (!fs::exists(exe_)) GTEST_SKIP() << exe_ << " is not built";
    std::string tmpl = (fs::temp_directory_path() / "jamlines-cli-fit-XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    series_ = write("series.tsv", synthetic_series(1));
  }
  void TearDown() override {
    std::error_code ec;
    if (!dir_.empty()) fs::remove_all(dir_, ec);
  }
  static std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  Result run(const std::string& args) const {
    const fs::path out = dir_ / "stdout", err = dir_ / "stderr";
    const std::string cmd = "'" + exe_ + "' " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    Result r;
    r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }
  /// The JSON parses (Python's json module, when /usr/bin/python3 is there).
  void expect_valid_json(const std::string& text) const {
    if (!fs::exists("/usr/bin/python3")) return;
    const std::string p = write("out.json", text);
    const std::string cmd = "/usr/bin/python3 -c 'import json,sys; json.load(open(sys.argv[1]))' '" + p + "'";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << text.substr(0, 2000);
  }
  void expect_one_line_error(const Result& r, const std::vector<std::string>& parts) const {
    EXPECT_EQ(r.rc, 1);
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(r.err.rfind("jamlines: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const auto& p : parts)
      EXPECT_NE(r.err.find(p), std::string::npos) << "'" << r.err << "' lacks '" << p << "'";
  }
  static double number_after(const std::string& text, const std::string& key) {
    const auto at = text.find(key);
    if (at == std::string::npos) return NAN;
    return std::stod(text.substr(at + key.size()));
  }
  std::string exe_, series_;
  fs::path dir_;
};

TEST_F(CliFit, TransitionsFindBothAndReportTheJammedSide) {
  const Result r = run("transitions '" + series_ + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NEAR(number_after(r.out, "first transition: phi_J = "), 0.710, 1e-3) << r.out;
  EXPECT_NEAR(number_after(r.out, "second transition: phi_J = "), 0.870, 1e-3) << r.out;
  EXPECT_NE(r.out.find("phi_J < phi <= phi_J + 0.005"), std::string::npos);
  EXPECT_NE(r.out.find("extrapolated back to phi_J"), std::string::npos);
  const Result j = run("transitions --json '" + series_ + "'");
  ASSERT_EQ(j.rc, 0) << j.err;
  expect_valid_json(j.out);
  EXPECT_NE(j.out.find("\"second\": {"), std::string::npos);
  EXPECT_NE(j.out.find("\"dn_L_dphi\": ["), std::string::npos);
  // The loading branch is a different one: shifted by 0.004.
  const Result l = run("transitions --phase loading '" + series_ + "'");
  ASSERT_EQ(l.rc, 0) << l.err;
  EXPECT_NEAR(number_after(l.out, "first transition: phi_J = "), 0.714, 1e-3) << l.out;
}

TEST_F(CliFit, FitRecoversThePowerLawOfPLL) {
  const Result r = run("fit '" + series_ + "' --quantity P_LL");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NEAR(number_after(r.out, "  phi_J = "), 0.7102, 3e-4) << r.out;
  EXPECT_NEAR(number_after(r.out, "  a     = "), 1.2, 0.02) << r.out;
  EXPECT_NE(r.out.find("<- chosen"), std::string::npos);
  EXPECT_NE(r.out.find("choice: plateau"), std::string::npos);
  // Forced range, fixed phi_J, JSON.
  const Result f = run("fit '" + series_ + "' --quantity P_LL --phi-j 0.7102 --range 20 --json");
  ASSERT_EQ(f.rc, 0) << f.err;
  expect_valid_json(f.out);
  EXPECT_NE(f.out.find("\"choice\": \"forced: n = 20\""), std::string::npos) << f.out.substr(0, 1500);
  EXPECT_NE(f.out.find("\"phi_J_fixed\": true"), std::string::npos);
  // The small-particle contacts from the second transition.
  const Result s = run("fit '" + series_ + "' --quantity P_SS --transition second");
  ASSERT_EQ(s.rc, 0) << s.err;
  EXPECT_NEAR(number_after(s.out, "  phi_J = "), 0.8702, 5e-4) << s.out;
  EXPECT_NEAR(number_after(s.out, "  a     = "), 1.25, 0.03) << s.out;
}

TEST_F(CliFit, ModulusPerPartWithCrossCheck) {
  const Result r = run("modulus '" + series_ + "' --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  expect_valid_json(r.out);
  const Result t = run("modulus '" + series_ + "' --transition first");
  ASSERT_EQ(t.rc, 0) << t.err;
  // K_LL at 0.72 = 0.72 * 2.2 * 1.2 * 0.0098^0.2; small parts are not jammed yet.
  const double kll = 0.72 * 2.2 * 1.2 * std::pow(0.72 - 0.7102, 0.2);
  const auto line = t.out.find("  K_LL ");
  ASSERT_NE(line, std::string::npos) << t.out;
  EXPECT_NEAR(std::stod(t.out.substr(line + 7)), kll, 0.02 * kll) << t.out;
  EXPECT_NE(t.out.find("not-jammed: not jammed at phi = 0.7"), std::string::npos) << t.out;
}

// The value in column `col` (0 = the name) of the row `name` of the text table that follows
// `section` in modulus's output.
double table_value(const std::string& text, const std::string& section, const std::string& name, int col) {
  const auto at = text.find(section);
  if (at == std::string::npos) return NAN;
  const auto row = text.find("\n  " + name + " ", at);
  if (row == std::string::npos) return NAN;
  std::istringstream line(text.substr(row + 1, text.find('\n', row + 1) - row - 1));
  std::string cell;
  for (int c = 0; c <= col; ++c) line >> cell;
  try {
    return std::stod(cell);
  } catch (...) {
    return NAN;
  }
}

std::string fmt_double(double v) {
  std::ostringstream o;
  o.precision(10);
  o << v;
  return o.str();
}

TEST_F(CliFit, FitErrorsCarryTheirFitRangePart) {
  const Result r = run("fit '" + series_ + "' --quantity P_LL");
  ASSERT_EQ(r.rc, 0) << r.err;
  // "  a     = 1.19990 +- 0.00123 (stat 0.00100, sys 0.00071)"
  const std::string a_line = r.out.substr(r.out.find("  a     = "));
  const double stat = number_after(a_line, "(stat "), sys = number_after(a_line, ", sys "),
               err = number_after(a_line, " +- ");
  ASSERT_TRUE(std::isfinite(err) && std::isfinite(stat) && std::isfinite(sys)) << r.out;
  EXPECT_NEAR(err, std::hypot(stat, sys), 2e-5 + 1e-3 * err) << r.out;
  EXPECT_GT(sys, 0.0) << r.out;
  EXPECT_NE(r.out.find("sqrt(stat^2 + sys^2)"), std::string::npos);
  EXPECT_NE(r.out.find("a <= 3): ok\n"), std::string::npos) << r.out;
  // Above the second transition P_LL (large particles, jammed at the first) is no fit of it.
  const Result w = run("fit '" + series_ + "' --quantity P_LL --transition second");
  ASSERT_EQ(w.rc, 0) << w.err;
  EXPECT_NE(w.out.find("of the second transition, a <= 3): the fit's phi_J = 0.69"), std::string::npos) << w.out;
  const Result j = run("fit '" + series_ + "' --quantity P_LL --json");
  ASSERT_EQ(j.rc, 0) << j.err;
  expect_valid_json(j.out);
  EXPECT_NE(j.out.find("\"uncertainty\": {"), std::string::npos);
  EXPECT_NE(j.out.find("\"total\": "), std::string::npos);
  EXPECT_NE(j.out.find("\"interpolation\": false"), std::string::npos);
  EXPECT_NE(j.out.find("\"transition_check\": \"ok\""), std::string::npos);
}

TEST_F(CliFit, FlagsAreNamedInErrors) {
  expect_one_line_error(run("fit '" + series_ + "' --phi-j nan"), {"--phi-j nan", "finite"});
  expect_one_line_error(run("fit '" + series_ + "' --phi-start inf"), {"--phi-start inf", "finite"});
  expect_one_line_error(run("fit '" + series_ + "' --a-max 0.05"), {"--a-max 0.05"});
  expect_one_line_error(run("modulus '" + series_ + "' --phi-j nan"), {"--phi-j nan", "finite"});
}

TEST_F(CliFit, ModulusIsNeverReadOutsideTheData) {
  expect_one_line_error(run("modulus '" + series_ + "' --offset 0.5"),
                        {"--offset 0.5", "phi = 1.20999", "above the largest phi", "0.95000"});
  expect_one_line_error(run("modulus '" + series_ + "' --phi-j 0.5"), {"--phi-j 0.5", "outside the branch", "0.70000"});
  // Inside the branch where nothing is jammed yet: K = 0 and the reason, not NA.
  const Result u = run("modulus '" + series_ + "' --phi-j 0.701 --offset 0.005");
  ASSERT_EQ(u.rc, 0) << u.err;
  EXPECT_NE(u.out.find("not-jammed: not jammed at phi = 0.70600: P_L <= "), std::string::npos) << u.out;
  EXPECT_EQ(table_value(u.out, "\ngiven transition:", "K", 1), 0.0) << u.out;
}

TEST_F(CliFit, ModulusSumsAndTheSecondTransition) {
  const Result r = run("modulus '" + series_ + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const char* t : {"\nfirst transition:", "\nsecond transition:"}) {
    const double k = table_value(r.out, t, "K", 1), kl = table_value(r.out, t, "K_L", 1),
                 ks = table_value(r.out, t, "K_S", 1), kll = table_value(r.out, t, "K_LL", 1),
                 kss = table_value(r.out, t, "K_SS", 1), kls = table_value(r.out, t, "K_LS", 1);
    EXPECT_NEAR(kl + ks, k, 1e-4 * k) << t << "\n" << r.out;  // 5 printed digits
    EXPECT_NEAR(kll + kss + kls, k, 2e-4 * k) << t << "\n" << r.out;
  }
  // The second transition: K_L from P_L's fit above the first, K_S from the narrow fit;
  // K = phi dP/dphi of the synthetic laws at 0.88 is 2.14, the first transition's 0.75.
  const double k1 = table_value(r.out, "\nfirst transition:", "K", 1), k2 = table_value(r.out, "\nsecond transition:", "K", 1);
  EXPECT_NEAR(k1, 0.72 * 2.2 * 1.2 * std::pow(0.72 - 0.7102, 0.2), 0.03) << r.out;
  EXPECT_NEAR(k2, 2.14, 0.25) << r.out;
  EXPECT_GT(k2, 1.5 * k1);
  EXPECT_NE(r.out.find("K_L fit (range by the plateau criterion among fits spanning phi_eval, phi <= phi_J + 0.03, belongs "
                        "to the first"),
            std::string::npos) << r.out;
  EXPECT_NE(r.out.find("phi <= phi_J + 0.03, phi_J held >= phi_J - 0.02, prior a ~ N(a_L = 1.2"), std::string::npos) << r.out;
  // Each K row has a total error from its two parts.
  const double err = table_value(r.out, "\nsecond transition:", "K", 2), stat = table_value(r.out, "\nsecond transition:", "K", 3),
               sys = table_value(r.out, "\nsecond transition:", "K", 4);
  EXPECT_NEAR(err, std::hypot(stat, sys), 0.06 * err) << r.out;  // 2 printed digits
  // The same site given by hand, as a second transition over the first.
  const Result g = run("modulus '" + series_ + "' --phi-j " + fmt_double(number_after(r.out, "\nsecond transition: phi_J = ")) +
                       " --first-phi-j " + fmt_double(number_after(r.out, "\nfirst transition: phi_J = ")));
  ASSERT_EQ(g.rc, 0) << g.err;
  EXPECT_NEAR(table_value(g.out, "\nsecond transition:", "K", 1), k2, 0.02 * k2) << g.out;
  expect_one_line_error(run("modulus '" + series_ + "' --phi-j 0.8 --first-phi-j 0.9"), {"--first-phi-j 0.9", "below --phi-j"});
  const Result j = run("modulus '" + series_ + "' --json --curve");
  ASSERT_EQ(j.rc, 0) << j.err;
  expect_valid_json(j.out);
  for (const char* key : {"\"error_stat\": ", "\"error_sys\": ", "\"status\": \"ok\"", "\"share_L\": ",
                          "\"belongs_to\": \"first\"", "\"belongs_to\": \"second\"", "\"K_fit_curve\": ["})
    EXPECT_NE(j.out.find(key), std::string::npos) << key;
}

TEST_F(CliFit, ModelTables) {
  const Result f = run("model furnas --points 5");
  ASSERT_EQ(f.rc, 0) << f.err;
  EXPECT_NE(f.out.find("X_S* = (1 - phi_RCP) / (2 - phi_RCP) = 0.264706"), std::string::npos) << f.out;
  const Result r = run("model restitution --json --delta-min 0.15 --delta-max 0.15 --points 1");
  ASSERT_EQ(r.rc, 0) << r.err;
  expect_valid_json(r.out);
  EXPECT_NEAR(number_after(r.out, "\"e_SS\": "), 0.478, 1e-3) << r.out;
}

TEST_F(CliFit, ErrorsAreOneLine) {
  // A missing column.
  std::string text = synthetic_series(2);
  {
    const auto at = text.find("\tn_S\t");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 5, "\tn_Q\t");
  }
  expect_one_line_error(run("transitions '" + write("nons.tsv", text) + "'"), {"nons.tsv", "n_S"});
  // NA in a used column on one unloading frame.
  const std::string na = write("na.tsv", synthetic_series(3, [](auto& v, int frame) {
                                 if (frame == 300) v["P_LL"] = NAN;
                               }));
  expect_one_line_error(run("fit '" + na + "' --quantity P_LL"), {"na.tsv", "frame 300", "P_LL"});
  // A column of the contract that is NA throughout cannot be fitted.
  const std::string nass = write("nass.tsv", synthetic_series(4, [](auto& v, int) { v["P_SS"] = NAN; }));
  expect_one_line_error(run("fit '" + nass + "' --quantity P_SS"), {"nass.tsv", "P_SS", "NA on every frame"});
  // Too few unloading frames.
  std::string few = synthetic_series(5);
  few = few.substr(0, few.find("unloading"));
  few = few.substr(0, few.rfind('\n') + 1);
  expect_one_line_error(run("transitions '" + write("few.tsv", few) + "'"),
                        {"few.tsv", "0 frames on the unloading branch"});
  // A missing file, and a trajectory with too few frames (series computed on the fly).
  expect_one_line_error(run("modulus '" + (dir_ / "none.tsv").string() + "'"), {"none.tsv"});
  expect_one_line_error(run("transitions '" + std::string(JAMLINES_DATA_DIR) + "/sample.lammpstrj'"),
                        {"sample.lammpstrj", "frames on the unloading branch", "--phase all"});
  // A second transition that does not exist.
  const std::string joint =
      write("joint.tsv", synthetic_series(6, [](auto& v, int) { v["n_S"] = v["n_L"]; }));
  expect_one_line_error(run("fit '" + joint + "' --transition second"),
                        {"--transition second", "no second transition"});
}

}  // namespace
