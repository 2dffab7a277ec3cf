// test_cli_analysis: the built `jamlines contacts|series|rattlers` on the samples in data/ and
// on generated files (exit codes, one-line errors, atomic output); the same configuration
// from H5MD, LAMMPS dump and MercuryDPM .data; and the producer's own pressure observable
// against the analysis of its snapshots (1e-12 relative).
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "analysis/series.hpp"
#include "analysis/series_tsv.hpp"
#include "formats/h5md_reader.hpp"
#include "formats/h5md_writer.hpp"

namespace {

namespace fs = std::filesystem;
namespace ja = jamlines::analysis;
using jamlines::Box;
using jamlines::Frame;
using jamlines::RunInfo;
using jamlines::Species;

struct Result {
  int rc = -1;
  std::string out, err;
};

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    exe_ = std::string(JAMLINES_BIN_DIR) + "/jamlines";
    if (!fs::exists(exe_)) GTEST_SKIP() << exe_ << " is not built";
    std::string tmpl = (fs::temp_directory_path() / "jamlines-cli-analysis-XXXXXX").string();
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
  Result run(const std::string& exe, const std::string& args) const {
    const fs::path out = dir_ / "stdout", err = dir_ / "stderr";
    const std::string cmd = "'" + exe + "' " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    Result r;
    r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }
  Result jamlines(const std::string& args) const { return run(exe_, args); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  /// The failure is exactly one line "jamlines: error: ..." that holds every part.
  static void expect_one_line_error(const Result& r, const std::vector<std::string>& parts) {
    EXPECT_NE(r.rc, 0);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("jamlines: error: ", 0), 0u) << r.err;
    for (const auto& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << "missing '" << p << "' in " << r.err;
  }
  std::size_t files_in_dir() const {
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) n += e.is_regular_file() && e.path().filename() != "stdout" &&
                                                         e.path().filename() != "stderr";
    return n;
  }

  std::string exe_;
  fs::path dir_;
};

const std::string kDump = std::string(JAMLINES_DATA_DIR) + "/sample.lammpstrj";
const std::string kData = std::string(JAMLINES_DATA_DIR) + "/sample.data";

TEST_F(Cli, ContactsTextAndJson) {
  Result r = jamlines("contacts '" + kDump + "' --frame 5");
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const char* s : {"frame 5 of 6", "per species", "per contact type", "Z~_LS, Z~_SL (eqs. 5, 7)",
                        "P_L = P_LL + P_LS/2", "stress tensor"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
  r = jamlines("contacts '" + kData + "' --frame 5 --json --damping --gamma-n 0.01");
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const char* s : {"\"frame\": 5", "\"phase\": \"unknown\"", "\"P_L\": ", "\"Z_tilde_SS\": ", "\"stress\": {",
                        "\"P_damp\": ", "\"pressure_convention\": ", "\"gamma_n\": 0.01"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos);
  // --step picks the frame with that step.
  const Result by_step = jamlines("contacts '" + kDump + "' --step 0 --json");
  const Result by_frame = jamlines("contacts '" + kDump + "' --frame 0 --json");
  ASSERT_EQ(by_step.rc, 0) << by_step.err;
  EXPECT_EQ(by_step.out, by_frame.out);
}

TEST_F(Cli, ContactsBadInput) {
  expect_one_line_error(jamlines("contacts '" + kDump + "' --frame 99"),
                        {kDump, "frame 99 out of range", "6 frame(s) (valid 0..5)"});
  expect_one_line_error(jamlines("contacts '" + kDump + "' --step 123456789"), {kDump, "no frame with step 123456789"});
  expect_one_line_error(jamlines("contacts '" + kDump + "' --damping"), {kDump, "gamma_n"});
  expect_one_line_error(jamlines("contacts '" + kDump + "' --kappa-n -1"), {"kappa_n"});
  expect_one_line_error(jamlines("contacts " + path("missing.h5")), {"missing.h5"});
  // Two particles at identical positions: named, with the file and frame.
  const std::string dump = path("twin.lammpstrj");
  std::ofstream(dump) << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp pp\n0 5\n0 5\n0 5\n"
                         "ITEM: ATOMS id radius x y z\n1 0.5 1 1 1\n2 0.5 1 1 1\n3 0.2 3 3 3\n";
  // (--dt: no warning that the dump has no time, so that the error is the only line)
  expect_one_line_error(jamlines("contacts --dt 1 " + dump),
                        {dump, "frame 0", "particles 0 and 1", "identical positions"});
  expect_one_line_error(jamlines("rattlers --dt 1 " + dump + " --frame 0 -o " + path("r.tsv")),
                        {dump, "frame 0", "particles 0 and 1"});
  expect_one_line_error(jamlines("series --dt 1 " + dump + " -o " + path("s.tsv")),
                        {dump, "frame 0", "particles 0 and 1"});
  EXPECT_FALSE(fs::exists(path("s.tsv")));
  EXPECT_FALSE(fs::exists(path("r.tsv")));
  EXPECT_EQ(files_in_dir(), 1u);  // only the dump: no half-written or temporary output
}

TEST_F(Cli, SeriesWritesTheDocumentedTable) {
  const std::string out = path("series.tsv");
  Result r = jamlines("series '" + kDump + "' -o " + out + " --threads 2");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto t = ja::read_series_tsv(out);
  EXPECT_EQ(t.size(), 6u);
  std::vector<std::string> names;
  for (const auto& c : ja::series_columns(false)) names.push_back(c.name);
  EXPECT_EQ(t.columns, names);
  EXPECT_EQ(t.at(5, "frame"), 5.0);
  r = jamlines("series '" + kDump + "' -o " + out + " --frames 1:6:2 --damping --gamma-n 0.0136 -q");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const auto t2 = ja::read_series_tsv(out);
  ASSERT_EQ(t2.size(), 3u);
  EXPECT_EQ(t2.at(1, "frame"), 3.0);
  EXPECT_TRUE(t2.has("P_damp"));
  // The same frames, the same numbers (parallel or not, any subset).
  EXPECT_EQ(t2.at(1, "P"), t.at(3, "P"));
  EXPECT_EQ(t2.at(2, "Z"), t.at(5, "Z"));
  expect_one_line_error(jamlines("series '" + kDump + "' -o " + out + " --frames 7:"), {kDump, "valid 0..5"});
  expect_one_line_error(jamlines("series '" + kDump + "' -o " + out + " --frames 3:1"), {"--frames"});
  expect_one_line_error(jamlines("series '" + kDump + "' -o " + path("no/such/dir/s.tsv")), {"no/such/dir/s.tsv"});
}

TEST_F(Cli, RattlersPerParticle) {
  const std::string out = path("rattlers.tsv");
  const Result r = jamlines("rattlers '" + kData + "' --frame 5 -o " + out + " --k 2");
  ASSERT_EQ(r.rc, 0) << r.err;
  std::ifstream in(out);
  std::string line;
  std::size_t rows = 0, rattlers = 0;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      EXPECT_EQ(line, "index\tid\tspecies\tradius\tx\ty\tz\tZ\tcore\trattler");
      header = true;
      continue;
    }
    std::istringstream ss(line);
    std::size_t index = 0, z = 0, core = 0, flag = 0;
    long id = 0;
    std::string species;
    double radius = 0, x = 0, y = 0, zz = 0;
    ss >> index >> id >> species >> radius >> x >> y >> zz >> z >> core >> flag;
    EXPECT_EQ(index, rows);
    EXPECT_TRUE(species == "L" || species == "S");
    EXPECT_LE(core, z);
    EXPECT_EQ(flag, core < 2 ? 1u : 0u);
    rattlers += flag;
    ++rows;
  }
  EXPECT_EQ(rows, 210u);
  EXPECT_GT(rattlers, 0u);
  expect_one_line_error(jamlines("rattlers '" + kData + "' -o " + out), {"--frame"});
}

/// One random bidisperse configuration, three frames, written as H5MD (jamlines' writer),
/// LAMMPS dump and MercuryDPM .data: `series` must give the same numbers from all three.
TEST_F(Cli, SameConfigurationFromH5mdLammpsAndMercury) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  RunInfo info;
  const std::size_t n = 400;
  for (std::size_t i = 0; i < n; ++i) {
    info.radius.push_back(i % 4 ? 0.2 : 0.5);
    info.species.push_back(i % 4 ? Species::Small : Species::Large);
  }
  info.parameters.set("kappa_n", 1.0);
  info.parameters.set("gamma_n", 0.0136);
  std::vector<Frame> frames(3);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    frames[f].step = static_cast<std::int64_t>(10 * f);
    frames[f].time = 0.25 * static_cast<double>(f);
    frames[f].box = Box::cubic(std::cbrt(info.solid_volume() / (0.6 + 0.1 * static_cast<double>(f))));
    for (std::size_t i = 0; i < n; ++i) {
      frames[f].position.push_back({u(rng) * frames[f].box.edge(0), u(rng) * frames[f].box.edge(1),
                                    u(rng) * frames[f].box.edge(2)});
      frames[f].velocity.push_back({u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5});
    }
  }
  const std::string h5 = path("same.h5"), dump = path("same.lammpstrj"), data = path("same.data");
  {
    jamlines::H5mdWriter w(h5, info);
    for (const auto& f : frames) w.append(f);
  }
  {
    std::ofstream d(dump), m(data);
    d.precision(17);
    m.precision(17);
    for (const auto& f : frames) {
      d << "ITEM: TIMESTEP\n" << f.step << "\nITEM: NUMBER OF ATOMS\n" << n << "\nITEM: BOX BOUNDS pp pp pp\n";
      for (int a = 0; a < 3; ++a) d << 0.0 << " " << f.box.edge(a) << "\n";
      d << "ITEM: ATOMS id type x y z vx vy vz radius\n";
      m << n << " " << f.time << " 0 0 0 " << f.box.edge(0) << " " << f.box.edge(1) << " " << f.box.edge(2) << "\n";
      for (std::size_t i = 0; i < n; ++i) {
        const auto& x = f.position[i];
        const auto& v = f.velocity[i];
        d << i + 1 << " " << (info.species[i] == Species::Large ? 1 : 2) << " " << x[0] << " " << x[1] << " " << x[2]
          << " " << v[0] << " " << v[1] << " " << v[2] << " " << info.radius[i] << "\n";
        m << x[0] << " " << x[1] << " " << x[2] << " " << v[0] << " " << v[1] << " " << v[2] << " " << info.radius[i]
          << " 0 0 0 0 0 0 0\n";
      }
    }
  }
  std::vector<ja::SeriesTable> tables;
  for (const auto& file : {h5, dump, data}) {
    const std::string out = file + ".tsv";
    const Result r = jamlines("series '" + file + "' -o '" + out + "' --damping --gamma-n 0.0136 -q");
    ASSERT_EQ(r.rc, 0) << file << ": " << r.err;
    tables.push_back(ja::read_series_tsv(out));
  }
  for (std::size_t k = 1; k < tables.size(); ++k) {
    ASSERT_EQ(tables[k].size(), tables[0].size());
    for (const auto& c : tables[0].columns) {
      if (c == "step" || c == "time" || c == "phase") continue;  // Mercury has no step; dumps no time
      for (std::size_t r = 0; r < tables[0].size(); ++r) {
        const auto a = tables[0].value(r, c), b = tables[k].value(r, c);
        ASSERT_EQ(a.has_value(), b.has_value()) << c;
        if (a) {
          EXPECT_EQ(*a, *b) << c << " row " << r << " table " << k;
        }
      }
    }
  }
  EXPECT_GT(tables[0].at(2, "contacts_LS"), 0.0);
}

/// A tiny run of the producer: its "pressure", "potential_energy" and "volume_fraction"
/// observables must equal what the analysis finds in the written snapshots.
TEST_F(Cli, ProducerPressureEqualsAnalysis) {
  const std::string produce = std::string(JAMLINES_BIN_DIR) + "/jamlines-produce";
  if (!fs::exists(produce)) GTEST_SKIP() << produce << " is not built";
  const std::string h5 = path("tiny.h5");
  const Result p =
      run(produce, "--n 120 --delta 0.5 --xs 0.3 --time-scale 0.005 --dphi 0.01 --seed 3 -q -o '" + h5 + "'");
  ASSERT_EQ(p.rc, 0) << p.err;
  jamlines::H5mdReader reader(h5);
  ja::SeriesOptions o;
  const auto rows = ja::compute_series(reader, o);
  ASSERT_GT(rows.size(), 20u);
  std::size_t loaded = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Frame f = reader.read_frame(k);
    ASSERT_TRUE(f.observables.count("pressure")) << "frame " << k;
    const double P = f.observables.at("pressure"), E = f.observables.at("potential_energy");
    const auto& q = rows[k].q;
    EXPECT_NEAR(q.P, P, 1e-12 * std::abs(P)) << "frame " << k;
    EXPECT_NEAR(q.E_pot, E, 1e-12 * std::abs(E)) << "frame " << k;
    EXPECT_NEAR(q.phi, f.observables.at("volume_fraction"), 1e-14) << "frame " << k;
    EXPECT_EQ(*q.E_kin, f.observables.at("kinetic_energy"));
    loaded += P > 0;
  }
  EXPECT_GT(loaded, 10u);  // the comparison is not vacuous: most frames carry stress
  // The CLI writes the same numbers.
  const Result r = jamlines("series '" + h5 + "' -o '" + path("tiny.tsv") + "' -q");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto t = ja::read_series_tsv(path("tiny.tsv"));
  ASSERT_EQ(t.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) EXPECT_EQ(t.at(k, "P"), rows[k].q.P);
  EXPECT_EQ(t.phase.back(), "unloading");
}

// ---- hardening: no output onto an input, flags checked in one line, coarse coordinates ----

TEST_F(Cli, NoSubcommandWritesOntoItsInput) {
  const std::string h5 = path("X.h5"), dump = path("X.lammpstrj");
  fs::copy_file(std::string(JAMLINES_DATA_DIR) + "/sample_small.h5", h5);
  fs::copy_file(kDump, dump);
  fs::create_symlink(h5, path("alias.h5"));
  const std::string h5_bytes = slurp(h5), dump_bytes = slurp(dump);
  expect_one_line_error(jamlines("series '" + h5 + "' -o '" + h5 + "'"), {"-o", "is the input file"});
  expect_one_line_error(jamlines("series '" + path("alias.h5") + "' -o '" + h5 + "'"), {"-o", "is the input file"});
  expect_one_line_error(jamlines("rattlers '" + dump + "' --frame 0 -o '" + dump + "'"), {"-o", "is the input file"});
  expect_one_line_error(jamlines("fit '" + h5 + "' --phase all --save-series '" + path("./X.h5") + "'"),
                        {"--save-series", "is the input file"});
  EXPECT_EQ(slurp(h5), h5_bytes);
  EXPECT_EQ(slurp(dump), dump_bytes);
  // --save-series elsewhere writes the series the command analysed.
  const Result r = jamlines("transitions '" + h5 + "' --phase all --save-series '" + path("saved.tsv") + "'");
  EXPECT_TRUE(fs::exists(path("saved.tsv"))) << r.err;
  EXPECT_EQ(ja::read_series_tsv(path("saved.tsv")).size(), jamlines::H5mdReader(h5).frame_count());
}

TEST_F(Cli, IntegerFlagsAreCheckedInOneShortLine) {
  const struct {
    std::string args, says;
  } cases[] = {
      {"contacts '" + kDump + "' --frame ''", "--frame: must be an integer >= 0, got ''"},
      {"contacts '" + kDump + "' --frame -1", "--frame: must be an integer >= 0, got '-1'"},
      {"rattlers '" + kDump + "' --frame -1 -o " + path("r.tsv"), "--frame: must be an integer >= 0"},
      {"contacts '" + kDump + "' --k 0", "--k: must be an integer in [1, "},
      {"series '" + kDump + "' -o " + path("s.tsv") + " --threads -1", "--threads: must be an integer in [0, 4096]"},
      {"series '" + kDump + "' -o " + path("s.tsv") + " --k 1.5", "--k: must be an integer"},
  };
  for (const auto& c : cases) {
    const Result r = jamlines(c.args);
    expect_one_line_error(r, {c.says});
    EXPECT_LT(r.err.size(), 200u) << r.err;  // no 309-digit bound
  }
  EXPECT_EQ(files_in_dir(), 0u);
}

TEST_F(Cli, UnknownSubcommandAndPhaseListTheValidOnes) {
  expect_one_line_error(jamlines("bogus"), {"unknown subcommand 'bogus'", "contacts", "series", "transitions"});
  expect_one_line_error(jamlines("transitions '" + kDump + "' --phase bogus"),
                        {"--phase", "'bogus' is not a phase", "unloading", "all"});
}

TEST_F(Cli, StepOnSeveralFramesOfAConcatenatedDumpIsRefused) {
  const std::string twice = path("twice.lammpstrj");
  std::ofstream(twice) << slurp(kDump) << slurp(kDump);
  const Result r = jamlines("contacts --dt 1 '" + twice + "' --step 0");
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("warning: " + twice + ": 6 frame(s) repeat the step"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("error: " + twice + ": step 0 is on 2 frames (0, 6)"), std::string::npos) << r.err;
  EXPECT_EQ(jamlines("contacts --dt 1 '" + twice + "' --frame 6").rc, 0);
}

/// A simple cubic packing of 6^3 large spheres whose neighbours overlap by 1e-5 diameters,
/// as a LAMMPS dump with coordinates printed by `format` (%g: LAMMPS's default, 6 digits).
std::string lattice_dump(const std::string& file, const char* format) {
  const int m = 6;
  const double s = 1.0 - 1e-5, edge = m * s;
  std::string text = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n" + std::to_string(m * m * m) +
                     "\nITEM: BOX BOUNDS pp pp pp\n";
  char buf[128];
  for (int a = 0; a < 3; ++a) {
    std::snprintf(buf, sizeof buf, "0 %.17g\n", edge);
    text += buf;
  }
  text += "ITEM: ATOMS id radius x y z\n";
  int id = 0;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k) {
        const std::string line = std::string("%d 0.5 ") + format + " " + format + " " + format + "\n";
        std::snprintf(buf, sizeof buf, line.c_str(), ++id, (i + 0.5) * s, (j + 0.5) * s, (k + 0.5) * s);
        text += buf;
      }
  std::ofstream(file) << text;
  return file;
}

TEST_F(Cli, CoarseCoordinatesAreWarnedAboutAndRecordedInTheHeader) {
  const std::string g6 = lattice_dump(path("g6.lammpstrj"), "%g"), g17 = lattice_dump(path("g17.lammpstrj"), "%.17g");
  Result r = jamlines("series --dt 1 -q '" + g6 + "' -o " + path("g6.tsv"));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.err.find("jamlines series: warning: coordinates written with a resolution of 1e-05"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("dump_modify ID format float %.17g"), std::string::npos) << r.err;
  const auto t6 = ja::read_series_tsv(path("g6.tsv"));
  bool noted = false;
  for (const auto& c : t6.comments) noted = noted || c.find("coordinate resolution: 1e-05") != std::string::npos;
  EXPECT_TRUE(noted);
  r = jamlines("series --dt 1 -q '" + g17 + "' -o " + path("g17.tsv"));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const auto t17 = ja::read_series_tsv(path("g17.tsv"));
  EXPECT_EQ(t17.at(0, "Z"), 6.0);  // every neighbour touches: the check is not vacuous
  // fit, transitions and modulus warn too when they compute the series themselves.
  r = jamlines("transitions --dt 1 '" + g6 + "' --phase all");
  EXPECT_NE(r.err.find("jamlines transitions: warning: coordinates written with a resolution"), std::string::npos)
      << r.err;
}

}  // namespace
