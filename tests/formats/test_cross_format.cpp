// test_cross_format: one configuration written as H5MD (H5mdWriter), as LAMMPS dumps of
// several layouts and as a MercuryDPM .data file reads, through open_any, to the same frames.
#include <gtest/gtest.h>

#include "formats/h5md_writer.hpp"
#include "formats/trajectory_reader.hpp"
#include "tests/formats/text_dump_fixtures.hpp"

namespace jamlines {
namespace {

using testing::DumpStyle;
using testing::lammps_dump;
using testing::make_scene;
using testing::mercury_data;
using testing::Scene;
using testing::TempDir;

/// Text formatting with %.17g round-trips every double, but x = lo + p read back as
/// x - lo may differ from p in the last bits: positions and edges agree to ~1e-15 here.
constexpr double kTol = 1e-12;

void expect_same_run(TrajectoryReader& ref, TrajectoryReader& got, bool compare_step = true) {
  ASSERT_EQ(got.frame_count(), ref.frame_count());
  EXPECT_EQ(got.info().radius, ref.info().radius);
  EXPECT_EQ(got.info().species, ref.info().species);
  EXPECT_EQ(got.info().size_ratio(), ref.info().size_ratio());
  EXPECT_EQ(got.info().small_volume_concentration(), ref.info().small_volume_concentration());
  for (std::size_t k = 0; k < ref.frame_count(); ++k) {
    const Frame a = ref.read_frame(k), b = got.read_frame(k);
    if (compare_step) {
      EXPECT_EQ(b.step, a.step) << "frame " << k;
    }
    EXPECT_EQ(b.time, a.time) << "frame " << k;
    for (int ax = 0; ax < 3; ++ax) EXPECT_NEAR(b.box.edge(ax), a.box.edge(ax), kTol);
    ASSERT_EQ(b.position.size(), a.position.size());
    ASSERT_EQ(b.velocity.size(), a.velocity.size());
    for (std::size_t i = 0; i < a.position.size(); ++i)
      for (std::size_t ax = 0; ax < 3; ++ax) {
        EXPECT_NEAR(b.position[i][ax], a.position[i][ax], kTol) << "frame " << k << " particle " << i;
        EXPECT_EQ(b.velocity[i][ax], a.velocity[i][ax]) << "frame " << k << " particle " << i;
      }
  }
}

class CrossFormat : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = make_scene(12, 4, 2024);
    RunInfo info;
    info.species = scene_.species;
    info.radius = scene_.radius;
    h5md_ = dir_.file("run.h5");
    H5mdWriter w(h5md_, info);
    for (const auto& s : scene_.frames) {
      Frame f;
      f.step = s.step;
      f.time = s.time;
      f.box = Box(s.edges);
      f.position = s.position;
      f.velocity = s.velocity;
      w.append(f);
    }
  }
  Scene scene_;
  TempDir dir_;
  std::string h5md_;
};

TEST_F(CrossFormat, LammpsLayoutsMatchH5md) {
  const std::vector<std::vector<std::string>> layouts{
      {"id", "type", "radius", "x", "y", "z", "vx", "vy", "vz"},
      {"vx", "xs", "id", "ys", "diameter", "zs", "vy", "vz", "type"},
      {"id", "xu", "yu", "zu", "ix", "iy", "iz", "radius", "vx", "vy", "vz", "c_pe"},
  };
  const auto ref = open_any(h5md_);
  for (std::size_t l = 0; l < layouts.size(); ++l) {
    SCOPED_TRACE("layout " + std::to_string(l));
    DumpStyle style;
    style.columns = layouts[l];
    style.time_item = true;
    const auto got = open_any(dir_.write("run" + std::to_string(l) + ".lammpstrj", lammps_dump(scene_, style)));
    EXPECT_EQ(got->info().format, "lammps-dump");
    expect_same_run(*ref, *got);
  }
}

TEST_F(CrossFormat, LammpsWithoutTimeUsesDt) {
  const auto ref = open_any(h5md_);
  ReadOptions opt;
  opt.dt = 0.0005;  // make_scene: time = step * 0.0005
  const auto got = open_any(dir_.write("run.lammpstrj", lammps_dump(scene_)), opt);
  EXPECT_TRUE(got->warnings().empty());
  expect_same_run(*ref, *got);
}

TEST_F(CrossFormat, MercuryMatchesH5md) {
  const auto ref = open_any(h5md_);
  ReadOptions opt;
  opt.dt = 0.0005;  // step = round(t / dt) gives back the H5MD steps
  const auto got = open_any(dir_.write("run.data", mercury_data(scene_)), opt);
  EXPECT_EQ(got->info().format, "mercury-data");
  expect_same_run(*ref, *got);
}

// The two samples in data/ hold the same particles and frames (data/make_sample_data.py).
TEST(CrossFormatSamples, LammpsSampleAndMercurySampleAgree) {
  const auto lammps = open_any(std::string(JAMLINES_DATA_DIR) + "/sample.lammpstrj");
  const auto mercury = open_any(std::string(JAMLINES_DATA_DIR) + "/sample.data");
  expect_same_run(*lammps, *mercury, /*compare_step=*/false);
}

}  // namespace
}  // namespace jamlines
