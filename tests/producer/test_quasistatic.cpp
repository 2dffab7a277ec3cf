// The quasi-static protocol: its schedule of states, and jamlines-produce --protocol
// quasistatic end to end (both branches relaxed to force balance, the unloading energy
// never rising, the bisection to phi_J, the iteration cap reported, resume to the bit).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "formats/h5md_reader.hpp"
#include "producer/quasistatic.hpp"
#include "producer_cli_util.hpp"
#include "producer_test_util.hpp"

using namespace jamlines::producer;
using namespace jamlines::producer::testing;
using jamlines::Phase;

namespace {

std::vector<std::string> qs_args(const std::string& out, const std::string& n = "200") {
  return {"--protocol", "quasistatic", "--n", n, "--delta", "1", "--xs", "0", "--seed", "2", "-o", out, "--quiet"};
}

struct Branches {
  std::vector<double> phi_up, phi_down, p_down, e_down;
  std::vector<jamlines::Frame> frames;
};

Branches read_branches(const std::string& path) {
  jamlines::H5mdReader r(path);
  Branches b;
  for (std::size_t k = 0; k < r.frame_count(); ++k) {
    jamlines::Frame f = r.read_frame(k);
    if (f.phase == Phase::Loading) b.phi_up.push_back(f.observables.at("volume_fraction"));
    if (f.phase == Phase::Unloading) {
      b.phi_down.push_back(f.observables.at("volume_fraction"));
      b.p_down.push_back(f.observables.at("pressure"));
      b.e_down.push_back(f.observables.at("potential_energy"));
    }
    b.frames.push_back(std::move(f));
  }
  return b;
}

}  // namespace

TEST(QuasistaticStates, FollowThePhasesOnTheDemFrameGrid) {
  ProtocolParams pp;
  pp.phi0 = 0.6, pp.phimax = 0.7, pp.dphi = 0.01;
  const Protocol pr(pp, scene_of(100, 1.0, 0.0), 0.01);
  const std::vector<QuasistaticState> s = quasistatic_states(pr);
  ASSERT_GE(s.size(), 4u);
  EXPECT_FALSE(s[0].minimise);  // the placement as it is
  EXPECT_EQ(s[0].phase, Phase::Initial);
  EXPECT_TRUE(s[1].minimise);
  std::size_t up = 0, down = 0, compression = 0, compression_frames = 0;
  for (std::size_t k = 1; k < s.size(); ++k) {
    EXPECT_LE(static_cast<int>(s[k - 1].phase), static_cast<int>(s[k].phase)) << k;
    if (s[k].phase == Phase::Compression) {
      ++compression;
      compression_frames += s[k].frame ? 1u : 0u;
      EXPECT_LE(s[k].phi - s[k - 1].phi, QuasistaticOptions::kCompressionStep + 1e-12);
    }
    if (s[k].phase == Phase::Loading) {
      ++up;
      EXPECT_GT(s[k].phi, s[k - 1].phi);
    }
    if (s[k].phase == Phase::Unloading) {
      ++down;
      EXPECT_LT(s[k].phi, s[k - 1].phi);
    }
  }
  EXPECT_EQ(compression, 30u);  // 0.3 -> 0.6 in steps of 0.01
  EXPECT_EQ(compression_frames, 1u);
  EXPECT_EQ(up, 10u);  // 0.61 .. 0.69, then 0.70
  EXPECT_EQ(down, 10u);
  EXPECT_DOUBLE_EQ(s.back().phi, 0.6);
}

TEST(QuasistaticOptions, RejectRefinementOutOfRange) {
  QuasistaticOptions o;
  o.refine_phi_j = -1e-5;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o.refine_phi_j = 1e-5;
  EXPECT_NO_THROW(o.validate());
}

TEST(QuasistaticCli, RelaxesEveryStateAndTheUnloadingEnergyNeverRises) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string out = dir.file("qs.h5");
  const Result r = produce(qs_args(out), dir.file("err.txt"));
  ASSERT_EQ(r.status, 0) << r.err;
  {
    jamlines::H5mdReader reader(out);
    const auto& par = reader.info().parameters;
    EXPECT_EQ(par.get_string("protocol"), "quasistatic");
    EXPECT_EQ(par.get_string("minimiser"), "fire2");
    EXPECT_FALSE(par.has("dt"));  // no dynamics
    EXPECT_FALSE(par.has("period"));
  }
  const Branches b = read_branches(out);
  EXPECT_EQ(b.phi_up.size(), 220u);  // the DEM protocol's grid: 0.601 .. 0.82
  ASSERT_EQ(b.phi_down.size(), 220u);
  EXPECT_NEAR(b.phi_down.back(), 0.60, 1e-12);
  for (const auto& f : b.frames) {
    if (f.phase == Phase::Initial && f.step == 0) continue;  // the placement itself
    EXPECT_EQ(f.observables.at("minimiser_converged"), 1.0) << "frame at phi " << f.observables.at("volume_fraction");
    EXPECT_EQ(f.observables.at("kinetic_energy"), 0.0);
    for (const auto& v : f.velocity) EXPECT_EQ(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], 0.0);
  }
  // Each unloading state is the last one decompressed affinely, then relaxed: its energy
  // is never above the previous state's.
  for (std::size_t k = 1; k < b.e_down.size(); ++k) EXPECT_LE(b.e_down[k], b.e_down[k - 1]) << b.phi_down[k];
  // Jammed at phimax, unjammed at phi0 with nothing left overlapping beyond the floor.
  EXPECT_GT(b.p_down.front(), 0.05);
  EXPECT_LT(b.e_down.back(), FireOptions{}.energy_floor * 200);
}

TEST(QuasistaticCli, RefinementWritesJammedStatesBetweenTheGridPoints) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string out = dir.file("qs.h5");
  std::vector<std::string> args = qs_args(out);
  args.insert(args.end(), {"--refine-phi-j", "1e-4"});
  const Result r = produce(args, dir.file("err.txt"));
  ASSERT_EQ(r.status, 0) << r.err;
  const Branches b = read_branches(out);
  ASSERT_GT(b.phi_down.size(), 220u);  // the grid and at least one refined state
  std::size_t off_grid = 0, last_jammed = 0;
  for (std::size_t k = 0; k < b.phi_down.size(); ++k) {
    if (k > 0) {
      EXPECT_LT(b.phi_down[k], b.phi_down[k - 1]);  // still one way, as the analysis reads it
    }
    const double g = (0.82 - b.phi_down[k]) / 1e-3;
    off_grid += std::abs(g - std::round(g)) > 1e-6 ? 1u : 0u;
    if (b.e_down[k] >= FireOptions{}.energy_floor * 200) last_jammed = k;  // jammed: above the floor
  }
  EXPECT_EQ(off_grid, b.phi_down.size() - 220u);
  // The last jammed state lies within the tolerance of an unjammed one tried by the
  // bisection, so within one grid step of the first unjammed frame, and off the grid.
  ASSERT_LT(last_jammed + 1, b.phi_down.size());
  EXPECT_LT(b.phi_down[last_jammed] - b.phi_down[last_jammed + 1], 1e-3);
  const double g = (0.82 - b.phi_down[last_jammed]) / 1e-3;
  EXPECT_GT(std::abs(g - std::round(g)), 1e-6);
}

TEST(QuasistaticCli, AStateAtTheIterationCapIsReportedAndFlagged) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string out = dir.file("qs.h5");
  std::vector<std::string> args = qs_args(out);
  args.insert(args.end(), {"--max-iterations", "3", "--phimax", "0.7"});
  const Result r = produce(args, dir.file("err.txt"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("warning: state "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("phi = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--max-iterations 3"), std::string::npos) << r.err;
  std::size_t flagged = 0;
  for (const auto& f : read_branches(out).frames) flagged += f.observables.at("minimiser_converged") == 0.0 ? 1u : 0u;
  EXPECT_GT(flagged, 0u);
}

TEST(QuasistaticCli, SigtermThenResumeGivesTheIdenticalFile) {
  ASSERT_TRUE(produce_available()) << kProduce << " is not built";
  TempDir dir;
  const std::string ref = dir.file("ref.h5"), out = dir.file("run.h5");
  ASSERT_EQ(produce(qs_args(ref, "400"), dir.file("err0.txt")).status, 0);
  std::vector<std::string> args = qs_args(out, "400");
  args.insert(args.end(), {"--checkpoint-interval", "0.05"});
  const pid_t pid = spawn(args, dir.file("err1.txt"));
  ASSERT_GT(pid, 0);
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(out + ".ckpt") && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 0) GTEST_SKIP() << "the run finished before the signal: make it longer";
  ASSERT_EQ(WEXITSTATUS(status), 130);
  args = qs_args(out, "400");
  args.push_back("--resume");
  const Result r = produce(args, dir.file("err2.txt"));
  ASSERT_EQ(r.status, 0) << r.err;
  jamlines::H5mdReader a(ref), b(out);
  ASSERT_EQ(a.frame_count(), b.frame_count());
  for (std::size_t k = 0; k < a.frame_count(); ++k) {
    const jamlines::Frame fa = a.read_frame(k), fb = b.read_frame(k);
    ASSERT_EQ(fa.step, fb.step) << "frame " << k;
    ASSERT_EQ(fa.position, fb.position) << "frame " << k;
    ASSERT_EQ(fa.observables, fb.observables) << "frame " << k;
  }
  const auto ta = a.read_trace(), tb = b.read_trace();
  for (const auto& [name, va] : ta) EXPECT_EQ(va, tb.at(name)) << "trace " << name;
}
