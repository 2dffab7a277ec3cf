// test_h5md_util: deterministic runs and frames, and temporary files, for the H5MD tests.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>

#include "formats/snapshot.hpp"

namespace jamlines::test {

/// A bidisperse run: the first n_large particles large (r = 1/2), the rest small (r = delta/2).
inline RunInfo make_run(std::size_t n_large, std::size_t n_small, double delta = 0.4) {
  RunInfo info;
  for (std::size_t i = 0; i < n_large + n_small; ++i) {
    const bool small = i >= n_large;
    info.species.push_back(small ? Species::Small : Species::Large);
    info.radius.push_back(small ? 0.5 * delta : 0.5);
  }
  info.parameters.set("n", static_cast<std::int64_t>(n_large + n_small));
  info.parameters.set("n_large", static_cast<std::int64_t>(n_large));
  info.parameters.set("n_small", static_cast<std::int64_t>(n_small));
  info.parameters.set("delta", delta);
  info.parameters.set("gamma_n", 0.0136);
  info.parameters.set("seed", static_cast<std::int64_t>(-42));  // negative: the sign must survive
  info.parameters.set("command_line", std::string("jamlines-produce --n 6000 --delta 0.15 \"quoted\" ü"));
  info.parameters.set("version", std::string(JAMLINES_VERSION));
  return info;
}

/// Frame k of a run of n particles: every number depends on k, with full mantissas (so
/// that bit-exactness is tested), positions inside the box, a box that shrinks with k.
inline Frame make_frame(std::size_t k, std::size_t n, bool with_velocity = true) {
  std::mt19937_64 rng(1000003u * k + 17u);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Frame f;
  f.step = static_cast<std::int64_t>(100 * k);
  f.time = 0.1 * static_cast<double>(k) + 1e-3 * u(rng);
  f.phase = static_cast<Phase>(static_cast<int>(k % 5));
  const double edge = 10.0 - 0.01 * static_cast<double>(k % 200);
  f.box = Box({edge * (1.0 + 0.1 * u(rng)), edge, edge * (1.0 - 0.1 * u(rng))});
  for (std::size_t i = 0; i < n; ++i) {
    f.position.push_back({u(rng) * f.box.edge(0), u(rng) * f.box.edge(1), u(rng) * f.box.edge(2)});
    if (with_velocity) f.velocity.push_back({u(rng) - 0.5, u(rng) - 0.5, 1e-9 * (u(rng) - 0.5)});
  }
  f.observables["volume_fraction"] = 0.6 + 0.01 * u(rng);
  f.observables["kinetic_energy"] = 1e-12 * u(rng);
  f.observables["pressure"] = u(rng);
  return f;
}

/// A fresh path in a per-process temporary directory, removed with the directory.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = info != nullptr ? std::string(info->test_suite_name()) + "_" + info->name() : "h5md";
    for (char& c : name)
      if (c == '/') c = '_';
    dir_ = std::filesystem::temp_directory_path() / ("jamlines_" + name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

/// Bit-exact comparison of two frames (positions, velocities, box, step, time, phase,
/// observables).
inline void expect_same_frame(const Frame& a, const Frame& b, std::size_t k) {
  SCOPED_TRACE("frame " + std::to_string(k));
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.phase, b.phase);
  EXPECT_EQ(a.box, b.box);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.observables, b.observables);
}

}  // namespace jamlines::test
