// text_dump_fixtures: a small known configuration and hand-rolled writers of it as LAMMPS
// dumps and MercuryDPM .data files, shared by the tests of the text readers.
#pragma once

#include <fmt/core.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "formats/snapshot.hpp"

namespace jamlines::testing {

/// A scratch directory removed with everything in it when the object dies.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "jamlines-readers-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  /// Writes `content` to `name` in the directory and returns its path.
  std::string write(const std::string& name, const std::string& content) const {
    const std::string p = file(name);
    std::ofstream out(p, std::ios::binary);
    out << content;
    return p;
  }

 private:
  std::filesystem::path path_;
};

/// A run as the dumps describe it: an origin `lo` (the dump's box starts there), per-particle
/// radius, atom id, type, and per frame the edges, positions p in [0, L) relative to lo,
/// velocities and periodic images (for unwrapped coordinates).
struct Scene {
  Vec3 lo{};
  std::vector<double> radius;
  std::vector<Species> species;
  std::vector<std::int64_t> id;  ///< ascending, not contiguous
  std::vector<int> type;
  struct Snapshot {
    std::int64_t step = 0;
    double time = 0.0;
    Vec3 edges{};
    std::vector<Vec3> position;  ///< relative to lo, inside [0, L)
    std::vector<Vec3> velocity;
    std::vector<std::array<int, 3>> image;
  };
  std::vector<Snapshot> frames;
  std::size_t size() const { return radius.size(); }
};

/// n particles, every third one small (radius 0.2, type 2), the rest large (0.5, type 1);
/// `frames` snapshots whose box shrinks a little each time. Positions avoid the box faces
/// by 1 % so that round-off never moves a wrapped coordinate across one.
inline Scene make_scene(std::size_t n = 7, std::size_t frames = 3, std::uint64_t seed = 42) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.01, 0.99), v(-1.0, 1.0);
  std::uniform_int_distribution<int> img(-2, 2);
  Scene s;
  s.lo = {-1.25, 0.5, 3.0};
  for (std::size_t i = 0; i < n; ++i) {
    const bool small = i % 3 == 1;
    s.radius.push_back(small ? 0.2 : 0.5);
    s.species.push_back(small ? Species::Small : Species::Large);
    s.type.push_back(small ? 2 : 1);
    s.id.push_back(static_cast<std::int64_t>(10 + 3 * i));
  }
  for (std::size_t k = 0; k < frames; ++k) {
    Scene::Snapshot f;
    f.step = static_cast<std::int64_t>(1000 * k);
    f.time = 0.5 * static_cast<double>(k);
    const double shrink = 1.0 - 0.01 * static_cast<double>(k);
    f.edges = {4.0 * shrink, 3.5 * shrink, 5.0 * shrink};
    for (std::size_t i = 0; i < n; ++i) {
      f.position.push_back({u(rng) * f.edges[0], u(rng) * f.edges[1], u(rng) * f.edges[2]});
      f.velocity.push_back({v(rng), v(rng), v(rng)});
      f.image.push_back({img(rng), img(rng), img(rng)});
    }
    s.frames.push_back(std::move(f));
  }
  return s;
}

/// Options of the hand-rolled LAMMPS writer.
struct DumpStyle {
  /// Column names in the order written: id type radius diameter x y z xu yu zu xs ys zs
  /// xsu ysu zsu vx vy vz ix iy iz mass, or anything else (written as 7.5: an extra column).
  std::vector<std::string> columns{"id", "type", "radius", "x", "y", "z", "vx", "vy", "vz"};
  bool time_item = false;   ///< write ITEM: TIME before ITEM: TIMESTEP
  bool units_item = false;  ///< write ITEM: UNITS in the first frame
  bool shuffle = true;      ///< atoms in a different random order in every frame
  std::string bounds = "pp pp pp";
};

inline std::string g17(double x) { return fmt::format("{:.17g}", x); }

/// The scene as a LAMMPS `dump custom` text file.
inline std::string lammps_dump(const Scene& s, const DumpStyle& style = {}) {
  std::string out;
  std::mt19937_64 rng(7);
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    const auto& f = s.frames[k];
    if (style.units_item && k == 0) out += "ITEM: UNITS\nlj\n";
    if (style.time_item) out += "ITEM: TIME\n" + g17(f.time) + "\n";
    out += fmt::format("ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS {}\n", f.step, s.size(),
                       style.bounds);
    for (std::size_t a = 0; a < 3; ++a) out += g17(s.lo[a]) + " " + g17(s.lo[a] + f.edges[a]) + "\n";
    out += "ITEM: ATOMS";
    for (const auto& c : style.columns) out += " " + c;
    out += "\n";
    std::vector<std::size_t> order(s.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    if (style.shuffle) std::shuffle(order.begin(), order.end(), rng);
    for (const std::size_t i : order) {
      std::string line;
      for (const auto& c : style.columns) {
        const auto axis = [&](char first) -> std::size_t { return static_cast<std::size_t>(first - 'x'); };
        const auto& p = f.position[i];
        std::string v;
        if (c == "id") v = std::to_string(s.id[i]);
        else if (c == "type") v = std::to_string(s.type[i]);
        else if (c == "radius") v = g17(s.radius[i]);
        else if (c == "diameter") v = g17(2.0 * s.radius[i]);
        else if (c == "x" || c == "y" || c == "z") v = g17(s.lo[axis(c[0])] + p[axis(c[0])]);
        else if (c == "xu" || c == "yu" || c == "zu") {
          const std::size_t a = axis(c[0]);
          v = g17(s.lo[a] + p[a] + f.image[i][a] * f.edges[a]);
        } else if (c == "xs" || c == "ys" || c == "zs") v = g17(p[axis(c[0])] / f.edges[axis(c[0])]);
        else if (c == "xsu" || c == "ysu" || c == "zsu") {
          const std::size_t a = axis(c[0]);
          v = g17(p[a] / f.edges[a] + f.image[i][a]);
        } else if (c == "vx" || c == "vy" || c == "vz") v = g17(f.velocity[i][axis(c[1])]);
        else if (c == "ix" || c == "iy" || c == "iz") v = std::to_string(f.image[i][axis(c[1])]);
        else v = "7.5";
        line += (line.empty() ? "" : " ") + v;
      }
      out += line + "\n";
    }
  }
  return out;
}

/// The scene as a MercuryDPM .data file (3D xballs format, 14 columns).
inline std::string mercury_data(const Scene& s) {
  std::string out;
  for (const auto& f : s.frames) {
    out += fmt::format("{} {} {} {} {} {} {} {}\n", s.size(), g17(f.time), g17(s.lo[0]), g17(s.lo[1]), g17(s.lo[2]),
                       g17(s.lo[0] + f.edges[0]), g17(s.lo[1] + f.edges[1]), g17(s.lo[2] + f.edges[2]));
    for (std::size_t i = 0; i < s.size(); ++i) {
      const auto& p = f.position[i];
      const auto& v = f.velocity[i];
      out += fmt::format("{} {} {} {} {} {} {} 0 0 0 0 0 0 0\n", g17(s.lo[0] + p[0]), g17(s.lo[1] + p[1]),
                         g17(s.lo[2] + p[2]), g17(v[0]), g17(v[1]), g17(v[2]), g17(s.radius[i]));
    }
  }
  return out;
}

/// Expects `got` to be frame k of the scene (positions to `tol` absolute).
inline void expect_frame(const Scene& s, std::size_t k, const Frame& got, double tol = 1e-12,
                         bool with_velocity = true) {
  const auto& f = s.frames[k];
  ASSERT_EQ(got.position.size(), s.size());
  for (std::size_t a = 0; a < 3; ++a) EXPECT_NEAR(got.box.edge(static_cast<int>(a)), f.edges[a], tol) << "axis " << a;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t a = 0; a < 3; ++a) {
      EXPECT_NEAR(got.position[i][a], f.position[i][a], tol) << "frame " << k << " particle " << i << " axis " << a;
      EXPECT_GE(got.position[i][a], 0.0);
      EXPECT_LT(got.position[i][a], got.box.edge(static_cast<int>(a)));
    }
  if (with_velocity) {
    ASSERT_EQ(got.velocity.size(), s.size());
    for (std::size_t i = 0; i < s.size(); ++i)
      for (std::size_t a = 0; a < 3; ++a) EXPECT_EQ(got.velocity[i][a], f.velocity[i][a]);
  } else {
    EXPECT_TRUE(got.velocity.empty());
  }
}

/// True when `text` contains every one of `parts`; failures print the text.
inline ::testing::AssertionResult contains_all(const std::string& text, const std::vector<std::string>& parts) {
  for (const auto& p : parts)
    if (text.find(p) == std::string::npos)
      return ::testing::AssertionFailure() << "'" << text << "' lacks '" << p << "'";
  return ::testing::AssertionSuccess();
}

}  // namespace jamlines::testing
