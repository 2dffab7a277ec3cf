// jamlines-produce end to end: bad parameters fail before any work with one line naming
// the flag; a short protocol gives both branches and a pressure that vanishes below
// jamming on unloading; a run killed by SIGKILL and resumed ends with the identical file.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "formats/h5md_reader.hpp"

#include "producer_cli_util.hpp"

namespace fs = std::filesystem;
using namespace jamlines::producer::testing;

namespace {

/// The short scene of these tests: N = 400 at delta = 0.41, the protocol at 1.5 % of its
/// durations (about 25000 steps).
std::vector<std::string> scene_args(const std::string& out, const std::string& time_scale = "0.015") {
  return {"--n", "400", "--delta", "0.41", "--xs", "0.3", "--seed", "3", "--time-scale", time_scale, "-o", out, "--quiet"};
}

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace

class BadParameters : public ::testing::TestWithParam<std::tuple<std::vector<std::string>, std::string>> {};

TEST_P(BadParameters, OneLineNamingTheFlagAndNonZeroExit) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const auto [args, flag] = GetParam();
  std::vector<std::string> all = args;
  all.push_back("-o");
  all.push_back(dir.file("run.h5"));
  const auto start = std::chrono::steady_clock::now();
  const Result r = produce(all, dir.file("err.txt"));
  EXPECT_NE(r.status, 0);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(flag), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.file("run.h5"))) << "the output was created before the error";
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
}

INSTANTIATE_TEST_SUITE_P(
    IssueList, BadParameters,
    ::testing::Values(std::make_tuple(std::vector<std::string>{"--delta", "0"}, "--delta"),
                      std::make_tuple(std::vector<std::string>{"--delta", "1.2"}, "--delta"),
                      std::make_tuple(std::vector<std::string>{"--delta", "abc"}, "--delta"),
                      std::make_tuple(std::vector<std::string>{"--xs", "-0.1"}, "--xs"),
                      std::make_tuple(std::vector<std::string>{"--xs", "1.5"}, "--xs"),
                      std::make_tuple(std::vector<std::string>{"--n", "1"}, "--n"),
                      std::make_tuple(std::vector<std::string>{"--phi0", "0.25"}, "--phi0"),
                      std::make_tuple(std::vector<std::string>{"--phi0", "1.0"}, "--phi0"),
                      std::make_tuple(std::vector<std::string>{"--phi0", "nan"}, "--phi0"),
                      std::make_tuple(std::vector<std::string>{"--phimax", "1.01"}, "--phimax"),
                      std::make_tuple(std::vector<std::string>{"--phimax", "0.2"}, "--phimax"),
                      std::make_tuple(std::vector<std::string>{"--phi0", "0.7", "--phimax", "0.65"}, "--phimax"),
                      std::make_tuple(std::vector<std::string>{"--dt-factor", "4"}, "--dt-factor"),
                      std::make_tuple(std::vector<std::string>{"--time-scale", "0"}, "--time-scale"),
                      std::make_tuple(std::vector<std::string>{"--threads", "2"}, "--threads"),
                      std::make_tuple(std::vector<std::string>{"--n", "20", "--xs", "0"}, "--n"),
                      std::make_tuple(std::vector<std::string>{"--gamma-n", "-1"}, "--gamma-n"),
                      std::make_tuple(std::vector<std::string>{"--kappa-n", "0"}, "--kappa-n"),
                      std::make_tuple(std::vector<std::string>{"--phi-ini", "0"}, "--phi-ini"),
                      std::make_tuple(std::vector<std::string>{"--phi-ini", "1"}, "--phi-ini"),
                      std::make_tuple(std::vector<std::string>{"--v-ini", "-1"}, "--v-ini"),
                      std::make_tuple(std::vector<std::string>{"--skin", "0"}, "--skin"),
                      std::make_tuple(std::vector<std::string>{"--skin", "3"}, "--skin"),
                      std::make_tuple(std::vector<std::string>{"--near-shell", "1"}, "--near-shell"),
                      std::make_tuple(std::vector<std::string>{"--near-shell", "-0.01"}, "--near-shell"),
                      std::make_tuple(std::vector<std::string>{"--near-shell", "nan"}, "--near-shell"),
                      std::make_tuple(std::vector<std::string>{"--resume"}, "--resume")));

// Seeds are stored as int64: CLI11 alone wrapped -1 and saturated a huge one into 2^64 - 1.
INSTANTIATE_TEST_SUITE_P(
    Seeds, BadParameters,
    ::testing::Values(std::make_tuple(std::vector<std::string>{"--seed", "-1"}, "--seed: must be an integer in [0, "),
                      std::make_tuple(std::vector<std::string>{"--seed", "99999999999999999999999"}, "got '9999"),
                      std::make_tuple(std::vector<std::string>{"--seed", "9223372036854775808"}, "--seed"),
                      std::make_tuple(std::vector<std::string>{"--seed", ""}, "--seed")));

TEST(Cli, ConfigFileWithAnUnknownKeyOrSectionIsAnErrorNamingTheLine) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string cfg = dir.file("scene.toml"), out = dir.file("run.h5");
  const auto run_with = [&](const std::string& text) {
    std::ofstream(cfg) << text;
    return produce({"--config", cfg, "-o", out, "--quiet"}, dir.file("err.txt"));
  };
  Result r = run_with("n = 300\n# a comment\n\ndleta = 0.3\n");
  EXPECT_NE(r.status, 0);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--config " + cfg + ": line 4: unknown key 'dleta'"), std::string::npos) << r.err;
  r = run_with("[scene]\nn = 300\n");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("line 1: section [scene] holds no options"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, VersionFlag) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string cmd = kProduce + " --version > '" + dir.file("out.txt") + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream f(dir.file("out.txt"));
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, std::string("jamlines-produce ") + JAMLINES_VERSION);
}

TEST(Cli, ExistingOutputNeedsForce) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string out = dir.file("run.h5");
  { std::ofstream(out) << "precious"; }
  const Result r = produce(scene_args(out), dir.file("err.txt"));
  EXPECT_NE(r.status, 0);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
  std::ifstream f(out);
  std::string content;
  f >> content;
  EXPECT_EQ(content, "precious");
}

TEST(Cli, ShortProtocolHasBothBranchesAndUnjamsOnUnloading) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string out = dir.file("run.h5");
  const Result r = produce(scene_args(out), dir.file("err.txt"));
  ASSERT_EQ(r.status, 0) << r.err;
  jamlines::H5mdReader reader(out);
  const auto& info = reader.info();
  EXPECT_EQ(info.size(), 400u);
  EXPECT_EQ(info.parameters.get_int("n"), 400);
  EXPECT_TRUE(info.parameters.has("dt"));
  EXPECT_TRUE(info.parameters.has("command_line"));
  std::vector<double> phi_up, phi_down, p_down;
  double p_max = 0.0;
  for (std::size_t k = 0; k < reader.frame_count(); ++k) {
    const jamlines::Frame f = reader.read_frame(k);
    const double phi = f.observables.at("volume_fraction"), p = f.observables.at("pressure");
    EXPECT_NEAR(phi, f.volume_fraction(info), 1e-12);
    if (f.phase == jamlines::Phase::Loading) phi_up.push_back(phi);
    if (f.phase == jamlines::Phase::Unloading) phi_down.push_back(phi), p_down.push_back(p);
    p_max = std::max(p_max, p);
  }
  // 220 frames per branch at dphi = 1e-3 between 0.60 and 0.82 (the last is the turning point).
  EXPECT_EQ(phi_up.size(), 220u);
  EXPECT_EQ(phi_down.size(), 220u);
  EXPECT_NEAR(phi_up.back(), 0.82, 1e-9);
  EXPECT_NEAR(phi_down.back(), 0.60, 1e-9);
  // Unloading: jammed (P > 0) at phimax, unjammed (P ~ 0) at phi0, with the change in between.
  ASSERT_GT(p_max, 0.0);
  EXPECT_GT(p_down.front(), 0.1 * p_max);
  EXPECT_LT(p_down.back(), 1e-3 * p_max);
  std::size_t cross = 0;
  while (cross < p_down.size() && p_down[cross] > 1e-3 * p_max) ++cross;
  ASSERT_LT(cross, p_down.size());
  EXPECT_GT(phi_down[cross], 0.60);
  EXPECT_LT(phi_down[cross], 0.75);
  for (std::size_t k = cross + 5; k < p_down.size(); ++k) EXPECT_LT(p_down[k], 1e-2 * p_max) << phi_down[k];
  EXPECT_TRUE(reader.has_trace());
  const auto trace = reader.read_trace();
  EXPECT_GT(trace.at("time").size(), 100u);
  EXPECT_TRUE(trace.count("kinetic_energy") && trace.count("potential_energy") && trace.count("pressure"));
  EXPECT_FALSE(fs::exists(out + ".ckpt"));  // removed once the run is complete
}

TEST(Cli, ResumeAfterSigkillGivesTheIdenticalFile) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string ref = dir.file("ref.h5"), out = dir.file("run.h5");
  ASSERT_EQ(produce(scene_args(ref), dir.file("err0.txt")).status, 0);

  std::vector<std::string> args = scene_args(out);
  args.insert(args.end(), {"--checkpoint-interval", "0.05"});
  const pid_t pid = spawn(args, dir.file("err1.txt"));
  ASSERT_GT(pid, 0);
  // Wait for a checkpoint, let the run go on past it, then kill it without warning.
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(out + ".ckpt") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it could be killed: make it longer";
  ASSERT_TRUE(fs::exists(out + ".ckpt"));

  args = scene_args(out);
  args.push_back("--resume");
  const Result r = produce(args, dir.file("err2.txt"));
  ASSERT_EQ(r.status, 0) << r.err;

  jamlines::H5mdReader a(ref), b(out);
  ASSERT_EQ(a.frame_count(), b.frame_count());
  for (std::size_t k = 0; k < a.frame_count(); ++k) {
    const jamlines::Frame fa = a.read_frame(k), fb = b.read_frame(k);
    ASSERT_EQ(fa.step, fb.step) << "frame " << k;
    ASSERT_EQ(fa.time, fb.time);
    ASSERT_EQ(fa.phase, fb.phase);
    ASSERT_TRUE(fa.box == fb.box);
    ASSERT_EQ(fa.position, fb.position) << "frame " << k;
    ASSERT_EQ(fa.velocity, fb.velocity) << "frame " << k;
    ASSERT_EQ(fa.observables, fb.observables) << "frame " << k;
  }
  const auto ta = a.read_trace(), tb = b.read_trace();
  ASSERT_EQ(ta.size(), tb.size());
  for (const auto& [name, va] : ta) EXPECT_EQ(va, tb.at(name)) << "trace " << name;
}

TEST(Cli, SigtermWritesACheckpointAndResumeCompletesTheRun) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string ref = dir.file("ref.h5"), out = dir.file("run.h5");
  ASSERT_EQ(produce(scene_args(ref, "0.01"), dir.file("err0.txt")).status, 0);
  const pid_t pid = spawn(scene_args(out, "0.01"), dir.file("err1.txt"));
  ASSERT_GT(pid, 0);
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(out) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "the run did not handle SIGTERM";
  if (WEXITSTATUS(status) == 0) GTEST_SKIP() << "the run finished before the signal: make it longer";
  EXPECT_EQ(WEXITSTATUS(status), 130);
  ASSERT_TRUE(fs::exists(out + ".ckpt"));
  std::ifstream e(dir.file("err1.txt"));
  std::stringstream ss;
  ss << e.rdbuf();
  EXPECT_NE(ss.str().find("--resume"), std::string::npos) << ss.str();
  // Readable as it was left. Closed again before the resume: HDF5 locks the file for each
  // process that has it open, so an open reader would make the resume fail.
  { jamlines::H5mdReader partial(out); }
  std::vector<std::string> args = scene_args(out, "0.01");
  args.push_back("--resume");
  const Result r = produce(args, dir.file("err2.txt"));
  ASSERT_EQ(r.status, 0) << r.err;
  jamlines::H5mdReader a(ref), b(out);
  ASSERT_EQ(a.frame_count(), b.frame_count());
  EXPECT_EQ(a.read_frame(a.frame_count() - 1).position, b.read_frame(b.frame_count() - 1).position);
}

TEST(Cli, UnstableRunStopsNamingTheStepAndARemedyAndKeepsTheFile) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string out = dir.file("run.h5");
  // dt = t_c / 5 cannot resolve the random start's overlaps: a particle jumps more than
  // a skin of 0.3 in one step (the default 0.6 it does not). --t-initial 0 writes a frame
  // at step 0 first.
  std::vector<std::string> args = scene_args(out);
  args.insert(args.end(), {"--dt-factor", "5", "--skin", "0.3", "--t-initial", "0"});
  const Result r = produce(args, dir.file("err.txt"));
  EXPECT_EQ(r.status, 3);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("step "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--dt-factor"), std::string::npos) << r.err;
  jamlines::H5mdReader reader(out);
  EXPECT_EQ(reader.frame_count(), 1u);
  EXPECT_EQ(reader.read_frame(0).step, 0);
}

TEST(Cli, ConfigFileSetsTheSameKeys) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string cfg = dir.file("scene.toml"), out = dir.file("run.h5");
  {
    std::ofstream f(cfg);
    f << "n = 300\ndelta = 0.73\nxs = 0.5\nseed = 9\ntime-scale = 0.005\ndphi = 0.01\n";
  }
  const Result r = produce({"--config", cfg, "-o", out, "--quiet"}, dir.file("err.txt"));
  ASSERT_EQ(r.status, 0) << r.err;
  jamlines::H5mdReader reader(out);
  const auto& p = reader.info().parameters;
  EXPECT_EQ(p.get_int("n"), 300);
  EXPECT_EQ(p.get_double("delta"), 0.73);
  EXPECT_EQ(p.get_double("x_s_requested"), 0.5);
  EXPECT_EQ(p.get_int("seed"), 9);
  EXPECT_EQ(p.get_double("dphi"), 0.01);
  EXPECT_EQ(reader.frame_count(), 5u + 2u * 21u);  // phase ends + 21 targets per branch
  // A bad value in the file is an error naming the key, like the flag.
  {
    std::ofstream f(cfg);
    f << "delta = 2\n";
  }
  const Result bad = produce({"--config", cfg, "-o", dir.file("bad.h5")}, dir.file("err2.txt"));
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.err.find("--delta"), std::string::npos) << bad.err;
}

TEST(Cli, AProtocolTooFastToFollowIsRefusedAndAFastOneRecordsAWarning) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string out = dir.file("run.h5");
  Result r = produce(scene_args(out, "1e-9"), dir.file("err0.txt"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--time-scale"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("raise --time-scale to at least"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  std::vector<std::string> args = scene_args(out, "0.002");  // ~1.2e-4 strain per step
  args.erase(std::find(args.begin(), args.end(), "--quiet"));
  r = produce(args, dir.file("err1.txt"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("warning: fast protocol"), std::string::npos) << r.err;
  jamlines::H5mdReader reader(out);
  const auto w = reader.info().parameters.get_string("warnings");
  ASSERT_TRUE(w.has_value());
  EXPECT_NE(w->find("strains by"), std::string::npos) << *w;
}

TEST(Cli, AResumeRightAfterTheStartContinuesFromTheFirstCheckpoint) {
  // A checkpoint is written at the start and at every phase end, not only every
  // --checkpoint-interval seconds: a run killed in its first second can be resumed.
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string ref = dir.file("ref.h5"), out = dir.file("run.h5");
  ASSERT_EQ(produce(scene_args(ref, "0.01"), dir.file("err0.txt")).status, 0);
  const pid_t pid = spawn(scene_args(out, "0.01"), dir.file("err1.txt"));
  ASSERT_GT(pid, 0);
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(out + ".ckpt") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  std::vector<std::string> args = scene_args(out, "0.01");
  args.push_back("--resume");
  const Result r = produce(args, dir.file("err2.txt"));
  ASSERT_EQ(r.status, 0) << r.err;
  jamlines::H5mdReader a(ref), b(out);
  ASSERT_EQ(a.frame_count(), b.frame_count());
  EXPECT_EQ(a.read_frame(a.frame_count() - 1).position, b.read_frame(b.frame_count() - 1).position);
}

TEST(Cli, ResumeWithoutACheckpointSaysWhatToDo) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string out = dir.file("run.h5");
  ASSERT_EQ(produce(scene_args(out, "0.01"), dir.file("err0.txt")).status, 0);  // complete: no checkpoint left
  std::vector<std::string> args = scene_args(out, "0.01");
  args.push_back("--resume");
  const Result r = produce(args, dir.file("err1.txt"));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("the run finished"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--force"), std::string::npos) << r.err;
}
