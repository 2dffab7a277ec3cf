// test_cli_info: runs the built `jamlines info` on the samples in data/, on an H5MD file and
// on bad files; checks the exit code, the report and the one-line error.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "formats/h5md_writer.hpp"

namespace {

namespace fs = std::filesystem;

struct Result {
  int rc = -1;
  std::string out, err;
};

class CliInfo : public ::testing::Test {
 protected:
  void SetUp() override {
    exe_ = std::string(JAMLINES_BIN_DIR) + "/jamlines";
    if (!fs::exists(exe_)) GTEST_SKIP() << exe_ << " is not built";
    std::string tmpl = (fs::temp_directory_path() / "jamlines-cli-info-XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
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
  /// Runs `jamlines <args>`, capturing stdout, stderr and the exit code.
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
  /// Expects a failure reported as exactly one line "jamlines: error: ..." holding `parts`.
  void expect_one_line_error(const Result& r, const std::vector<std::string>& parts) const {
    EXPECT_EQ(r.rc, 1);
    EXPECT_TRUE(r.out.empty()) << r.out;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.rfind("jamlines: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const auto& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << "'" << r.err << "' lacks '" << p << "'";
  }
  std::string exe_;
  fs::path dir_;
};

const std::string kData = JAMLINES_DATA_DIR;

TEST_F(CliInfo, LammpsSample) {
  const Result r = run("info '" + kData + "/sample.lammpstrj'");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  for (const char* line : {"format       lammps-dump\n", "frames       6\n", "N            210 (N_L 105, N_S 105)\n",
                           "delta        0.4 (r_S / r_L)\n", "steps        0 .. 2000\n", "time         0 .. 10\n",
                           "box          6 x 7.2 x 8.4 (first frame), 4.8 x 5.76 x 6.72 (last frame)\n",
                           "warnings     none\n"})
    EXPECT_NE(r.out.find(line), std::string::npos) << "missing: " << line << "in:\n" << r.out;
  // phi = 105 (4/3) pi (0.5^3 + 0.2^3) / (6 * 7.2 * 8.4) = 0.16120..., / 0.8^3 at the end.
  EXPECT_NE(r.out.find("phi          0.161200549 .. 0.3148448222"), std::string::npos) << r.out;
}

TEST_F(CliInfo, MercurySampleAsJson) {
  const Result r = run("info --json '" + kData + "/sample.data'");
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const char* field : {"\"format\": \"mercury-data\"", "\"frames\": 6", "\"n_large\": 105", "\"n_small\": 105",
                            "\"delta\": 0.4", "\"warnings\": []"})
    EXPECT_NE(r.out.find(field), std::string::npos) << field << " not in\n" << r.out;
  EXPECT_EQ(r.out.front(), '{');
  EXPECT_EQ(r.out.substr(r.out.size() - 2), "}\n");
  const auto j = nlohmann::ordered_json::parse(r.out);
  EXPECT_EQ(j["time"], nlohmann::ordered_json::parse("[0, 10]"));
  EXPECT_TRUE(j["time"][1].is_number_integer());
  EXPECT_EQ(j["steps"], nlohmann::ordered_json::parse("[0, 5]"));
  EXPECT_TRUE(j["phases"].is_object());
  EXPECT_TRUE(j["parameters"].is_object());
}

TEST_F(CliInfo, H5mdFileShowsItsParameters) {
  jamlines::RunInfo info;
  info.species = {jamlines::Species::Large, jamlines::Species::Small, jamlines::Species::Small};
  info.radius = {0.5, 0.15, 0.15};
  info.parameters.set("n", std::int64_t{3});
  info.parameters.set("kappa_n", 1.0);
  info.parameters.set("command_line", std::string("jamlines-produce --n 3"));
  const std::string path = (dir_ / "run.h5").string();
  {
    jamlines::H5mdWriter w(path, info);
    for (int k = 0; k < 3; ++k) {
      jamlines::Frame f;
      f.step = 100 * k;
      f.time = 0.1 * k;
      f.phase = k < 2 ? jamlines::Phase::Loading : jamlines::Phase::Unloading;
      f.box = jamlines::Box::cubic(2.0 - 0.1 * k);
      f.position = {{0.1, 0.2, 0.3}, {1.0, 1.0, 1.0}, {1.5, 0.5, 0.25}};
      f.velocity = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
      w.append(f);
    }
  }
  const Result r = run("info '" + path + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const char* part : {"format       h5md\n", "frames       3\n", "N            3 (N_L 1, N_S 2)\n", "delta        0.3 ",
                           "phases       loading 2, unloading 1\n", "  kappa_n            1\n",
                           "  command_line       jamlines-produce --n 3\n", "box          2 x 2 x 2 (first frame), 1.8 x 1.8 x 1.8"})
    EXPECT_NE(r.out.find(part), std::string::npos) << "missing: " << part << " in:\n" << r.out;
}

TEST_F(CliInfo, TruncatedDumpWarnsAndSucceeds) {
  const std::string head = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 2\n0 2\n0 2\n"
                           "ITEM: ATOMS id radius x y z\n";
  const std::string path = write("cut.lammpstrj", head + "1 0.5 1 1 1\n2 0.5 0.5 0.5 0.5\n" + head + "1 0.5 1 1 1\n");
  const Result r = run("info --dt 0.001 '" + path + "'");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("frames       1\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(path + ": frame 1: truncated last frame ignored (1 of 2 atom lines)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  dt                 0.001\n"), std::string::npos) << r.out;
}

TEST_F(CliInfo, BadFileGivesOneLineAndExit1) {
  const std::string head = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 2\n0 2\n0 2\n"
                           "ITEM: ATOMS id radius x y z\n";
  const std::string bad = write("bad.lammpstrj", head + "1 0.5 1 1 1\n2 0.5 0.5 0.5 0.5\n" + head + "1 0.5 1 1 1\n2 0.5 nan 0.5 0.5\n");
  expect_one_line_error(run("info '" + bad + "'"), {bad, "frame 1", "line 22", "column 'x'", "not finite"});
  const std::string ff = write("ff.lammpstrj", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff pp pp\n");
  expect_one_line_error(run("info '" + ff + "'"), {ff, "frame 0", "line 5", "not periodic"});
  expect_one_line_error(run("info '" + (dir_ / "missing.h5").string() + "'"), {"missing.h5", "no such file"});
  expect_one_line_error(run("info '" + dir_.string() + "'"), {"is a directory"});
  expect_one_line_error(run("info '" + write("empty", "") + "'"), {"empty file"});
  expect_one_line_error(run("info '" + write("text", "just some text\n") + "'"), {"unrecognised content"});
  expect_one_line_error(run("info --type-map 1:X '" + kData + "/sample.lammpstrj'"), {"--type-map", "'1:X'"});
  expect_one_line_error(run("info --type-radius 1:-2 '" + kData + "/sample.lammpstrj'"), {"--type-radius", "> 0"});
}

TEST_F(CliInfo, TypeMapOverridesRadiusRuleButNeverMakesSmallLarger) {
  // Both types large: the map wins over the radius rule (two radii, larger = L).
  const Result r = run("info --type-map 1:L,2:L --json '" + kData + "/sample.lammpstrj'");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("\"n_small\": 0"), std::string::npos) << r.out;
  // Type 1 (radius 0.5) named small, type 2 (0.2) large: delta would be 2.5.
  expect_one_line_error(run("info --type-map 1:S,2:L '" + kData + "/sample.lammpstrj'"),
                        {"sample.lammpstrj", "type 1 = S has radius 0.5", "type 2 = L has 0.2", "swap L and S"});
}

}  // namespace
