// checkpoint: exact round trip of the state, and clear errors for damaged files; a
// restored Dynamics continues bit-identically.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "producer/checkpoint.hpp"
#include "producer_test_util.hpp"

using namespace jamlines::producer;
using namespace jamlines::producer::testing;

namespace {
std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("jamlines_test_ckpt_" + std::to_string(::getpid()) + name)).string();
}

Checkpoint sample() {
  Checkpoint c;
  c.fingerprint = "delta=0x1.a3d70a3d70a3dp-2\nn=7\n";
  c.step = 123456789;
  c.scale = 0.7937005259840998;
  c.rate = -1.25e-5;
  c.ref_edges = {3.0, 3.5, 4.0};
  Random rng(42);
  for (int k = 0; k < 10; ++k) (void)rng.uniform();
  c.rng_state = rng.state();
  c.frames_written = 17;
  c.last_frame_step = 123456000;
  c.trace_since_frame.push_back({123456100, 1.5, {{"pressure", 1e-3}, {"phase", 3.0}}});
  c.wall_seconds = 12.5;
  c.energy_max = 4.0;
  c.list_builds = 99;
  for (auto* v : {&c.x, &c.y, &c.z, &c.vx, &c.vy, &c.vz, &c.fx, &c.fy, &c.fz}) {
    v->resize(7);
    for (std::size_t i = 0; i < 7; ++i) (*v)[i] = std::ldexp(static_cast<double>(i) + 0.1, -static_cast<int>(i));
  }
  c.vx[3] = -0.0;
  c.fy[2] = std::numeric_limits<double>::denorm_min();
  return c;
}
}  // namespace

TEST(Checkpoint, RoundTripIsExact) {
  const std::string path = temp_path("rt");
  const Checkpoint c = sample();
  save_checkpoint(path, c);
  const Checkpoint d = load_checkpoint(path);
  EXPECT_EQ(d.fingerprint, c.fingerprint);
  EXPECT_EQ(d.step, c.step);
  EXPECT_EQ(d.scale, c.scale);
  EXPECT_EQ(d.rate, c.rate);
  EXPECT_EQ(d.ref_edges, c.ref_edges);
  EXPECT_EQ(d.rng_state, c.rng_state);
  EXPECT_EQ(d.frames_written, c.frames_written);
  EXPECT_EQ(d.last_frame_step, c.last_frame_step);
  ASSERT_EQ(d.trace_since_frame.size(), 1u);
  EXPECT_EQ(d.trace_since_frame[0].values, c.trace_since_frame[0].values);
  EXPECT_EQ(d.energy_max, c.energy_max);
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(std::memcmp(&d.vx[i], &c.vx[i], sizeof(double)), 0);  // -0.0 stays -0.0
    EXPECT_EQ(d.fy[i], c.fy[i]);
  }
  // The generator continues where it was.
  Random a(1), b(1);
  a.set_state(c.rng_state);
  b.set_state(d.rng_state);
  EXPECT_EQ(a.uniform(), b.uniform());
  std::filesystem::remove(path);
}

TEST(Checkpoint, DamagedFilesGiveAnErrorNamingTheFile) {
  const std::string path = temp_path("bad");
  save_checkpoint(path, sample());
  const auto size = std::filesystem::file_size(path);
  {  // truncated
    std::filesystem::resize_file(path, size - 20);
    try {
      (void)load_checkpoint(path);
      FAIL();
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    }
  }
  save_checkpoint(path, sample());
  {  // one flipped byte in the payload
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 2));
    f.put('\x5a');
  }
  EXPECT_THROW((void)load_checkpoint(path), std::runtime_error);
  {  // not a checkpoint at all
    std::ofstream f(path, std::ios::trunc);
    f << "hello";
  }
  EXPECT_THROW((void)load_checkpoint(path), std::runtime_error);
  std::filesystem::remove(path);
  EXPECT_THROW((void)load_checkpoint(path), std::runtime_error);
}

TEST(Checkpoint, RestoredDynamicsContinuesBitIdentically) {
  // Run, save (through the file), run on across several list builds; restore a fresh
  // Dynamics from the save (its neighbour list is rebuilt at another moment) and run the
  // same steps: identical bits.
  auto [p, box] = random_start(300, 0.41, 0.3, 0.5, 9, 0.3);
  DynamicsParams dp;
  dp.contact = make_contact_params(scene_of(300, 0.41, 0.3), {}, 50.0);
  dp.skin = 0.12;
  dp.near_shell = 0.03;
  const int saved_at = 1900, end = saved_at + 250;
  auto step = [&](Dynamics& d, int k) { d.step(1.0 - 1e-6 * k, 1.0 - 1e-6 * (k - 0.5), -1e-6 / dp.contact.dt); };
  Particles start = p;
  Dynamics a(std::move(p), box, dp);
  for (int k = 0; k < saved_at; ++k) step(a, k);
  Checkpoint c;
  store_particles(a.particles(), c);
  c.dynamics_steps = a.steps();
  const std::string path = temp_path("restore");
  save_checkpoint(path, c);
  const double scale = a.scale(), rate = a.rate();
  const std::int64_t builds = a.list().builds();
  for (int k = saved_at; k < end; ++k) step(a, k);
  EXPECT_GT(a.list().builds(), builds) << "no list build between the save and the end";

  const Checkpoint r = load_checkpoint(path);
  std::filesystem::remove(path);
  Dynamics b(std::move(start), box, dp);
  Particles state = b.particles();
  load_particles(r, state);
  b.restore(state, scale, rate, r.dynamics_steps);
  EXPECT_EQ(b.steps(), saved_at);
  for (int k = saved_at; k < end; ++k) step(b, k);
  for (std::size_t i = 0; i < 300; ++i) {
    ASSERT_EQ(a.particles().x[i], b.particles().x[i]) << i;
    ASSERT_EQ(a.particles().vy[i], b.particles().vy[i]) << i;
    ASSERT_EQ(a.particles().fz[i], b.particles().fz[i]) << i;
  }
}
