// test_mercury_data: MercuryDPM .data files written by hand read to the known frames; every
// bad input gives its FormatError naming file, frame and line.
#include "formats/mercury_data.hpp"

#include <gtest/gtest.h>

#include "formats/error.hpp"
#include "formats/read_options.hpp"
#include "tests/formats/text_dump_fixtures.hpp"

namespace jamlines {
namespace {

using testing::contains_all;
using testing::expect_frame;
using testing::make_scene;
using testing::mercury_data;
using testing::Scene;
using testing::TempDir;

TEST(MercuryData, ReadsTheScene) {
  const Scene s = make_scene(9, 4);
  TempDir dir;
  MercuryDataReader r(dir.write("run.data", mercury_data(s)));
  EXPECT_TRUE(r.warnings().empty());
  ASSERT_EQ(r.frame_count(), 4u);
  EXPECT_EQ(r.info().format, "mercury-data");
  EXPECT_EQ(r.info().radius, s.radius);
  EXPECT_EQ(r.info().species, s.species);
  for (std::size_t k = 0; k < 4; ++k) {
    const Frame f = r.read_frame(k);
    EXPECT_EQ(f.time, s.frames[k].time);
    EXPECT_EQ(f.step, static_cast<std::int64_t>(k));  // no dt: the frame index
    expect_frame(s, k, f);
  }
  EXPECT_THROW(r.read_frame(4), std::out_of_range);
}

TEST(MercuryData, StepFromDt) {
  const Scene s = make_scene(3, 3);
  TempDir dir;
  ReadOptions opt;
  opt.dt = 1e-4;
  MercuryDataReader r(dir.write("run.data", mercury_data(s)), opt);
  EXPECT_EQ(r.read_frame(2).step, 10000);  // t = 1.0
  EXPECT_EQ(r.info().parameters.get_double("dt"), 1e-4);
}

// Two particles by hand: domain [-1, 1] x [0, 2] x [5, 6]; x = 1.25 wraps to 0.25.
TEST(MercuryData, HandDerivedShiftAndWrap) {
  TempDir dir;
  const std::string path = dir.write("two.data",
                                     "2 0.75 -1 0 5 1 2 6\n"
                                     "1.25 1 5.5 0.1 0.2 0.3 0.5 0 0 0 0 0 0 1\n"
                                     "-1 -0.5 6.25 -0.1 -0.2 -0.3 0.15 1 2 3 4 5 6 2\n");
  MercuryDataReader r(path);
  EXPECT_EQ(r.info().species, (std::vector<Species>{Species::Large, Species::Small}));
  EXPECT_DOUBLE_EQ(r.info().size_ratio(), 0.3);
  const Frame f = r.read_frame(0);
  EXPECT_EQ(f.time, 0.75);
  EXPECT_EQ(f.box.edges(), (Vec3{2.0, 2.0, 1.0}));
  EXPECT_EQ(f.position[0], (Vec3{0.25, 1.0, 0.5}));
  EXPECT_EQ(f.position[1], (Vec3{0.0, 1.5, 0.25}));
  EXPECT_EQ(f.velocity[1], (Vec3{-0.1, -0.2, -0.3}));
}

TEST(MercuryData, TypeOptionsDoNotApplyAndSaySo) {
  const Scene s = make_scene(3, 1);
  TempDir dir;
  ReadOptions opt;
  opt.type_species = {{1, Species::Large}};
  MercuryDataReader r(dir.write("run.data", mercury_data(s)), opt);
  ASSERT_EQ(r.warnings().size(), 1u);
  EXPECT_TRUE(contains_all(r.warnings()[0], {"no atom types"}));
  EXPECT_EQ(r.info().species, s.species);
}

struct TruncCase {
  const char* name;
  std::size_t lines, bytes;  // whole lines, then bytes, removed from the end of 3 frames of 5
  const char* what;
};
void PrintTo(const TruncCase& c, std::ostream* os) { *os << c.name; }

class MercuryTruncated : public ::testing::TestWithParam<TruncCase> {};

TEST_P(MercuryTruncated, WarnsAndKeepsCompleteFrames) {
  const Scene s = make_scene(5, 3);
  std::string text = mercury_data(s);
  for (std::size_t i = 0; i < GetParam().lines; ++i) text.resize(text.rfind('\n', text.size() - 2) + 1);
  text.resize(text.size() - GetParam().bytes);
  TempDir dir;
  const std::string path = dir.write("cut.data", text);
  MercuryDataReader r(path);
  ASSERT_EQ(r.frame_count(), 2u);
  ASSERT_EQ(r.warnings().size(), 1u);
  EXPECT_TRUE(contains_all(r.warnings()[0], {path, "frame 2", "truncated last frame", GetParam().what}));
  for (std::size_t k = 0; k < 2; ++k) expect_frame(s, k, r.read_frame(k));
}

INSTANTIATE_TEST_SUITE_P(Cuts, MercuryTruncated,
                         ::testing::Values(TruncCase{"missing_line", 1, 0, "4 of 5 particle lines"},
                                           TruncCase{"cut_line", 0, 30, "line 18, is cut"},
                                           TruncCase{"no_final_newline", 0, 1, "line 18, is cut: it has no final newline"},
                                           TruncCase{"header_only", 5, 0, "0 of 5 particle lines"},
                                           TruncCase{"cut_header", 5, 25, "header line is cut"}),
                         [](const auto& p) { return std::string(p.param.name); });

struct BadCase {
  const char* name;
  std::string text;
  std::vector<std::string> parts;
};
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

const std::string kHeader = "2 0 0 0 0 2 2 2\n";
const std::string kLines = "0.5 0.5 0.5 0 0 0 0.5 0 0 0 0 0 0 0\n1.5 1.5 1.5 0 0 0 0.2 0 0 0 0 0 0 0\n";
const std::string kGood = kHeader + kLines;  // lines 1-3

class MercuryBad : public ::testing::TestWithParam<BadCase> {};

TEST_P(MercuryBad, FormatErrorNamesFileFrameLine) {
  TempDir dir;
  const std::string path = dir.write("bad.data", GetParam().text);
  try {
    MercuryDataReader r(path);
    for (std::size_t k = 0; k < r.frame_count(); ++k) r.read_frame(k);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    std::vector<std::string> parts = GetParam().parts;
    parts.push_back(path);
    EXPECT_TRUE(contains_all(e.what(), parts));
  }
}

INSTANTIATE_TEST_SUITE_P(
    Inputs, MercuryBad,
    ::testing::Values(
        BadCase{"empty", "", {"empty file"}},
        BadCase{"two_d_header", "2 0 0 0 2 2\n0.5 0.5 0 0 0.5 0 0 0\n", {"frame 0", "line 1", "6 fields", "2D"}},
        BadCase{"header_nine_fields", "2 0 0 0 0 2 2 2 9\n" + kLines, {"frame 0", "line 1", "9 fields", "expected 8"}},
        BadCase{"n_not_integer", "2.5 0 0 0 0 2 2 2\n" + kLines, {"frame 0", "line 1", "must be an integer"}},
        BadCase{"time_nan", "2 nan 0 0 0 2 2 2\n" + kLines, {"frame 0", "line 1", "'t'", "not finite"}},
        BadCase{"empty_domain", "2 0 0 0 0 2 0 2\n" + kLines, {"frame 0", "line 1", "axis y", "empty"}},
        BadCase{"n_changes", kGood + "3 1 0 0 0 2 2 2\n" + kLines + kLines, {"frame 1", "line 4", "changes from 2"}},
        BadCase{"more_lines_than_n", kGood + kLines.substr(0, kLines.find('\n') + 1) + kGood,
                {"frame 1", "line 4", "14 fields", "more lines than its N"}},
        BadCase{"thirteen_columns", kGood + kHeader + "0.5 0.5 0.5 0 0 0 0.5 0 0 0 0 0 0\n" + kLines.substr(kLines.find('\n') + 1),
                {"frame 1", "line 5", "expected 14 columns", "got 13"}},
        BadCase{"fifteen_columns", kHeader + "0.5 0.5 0.5 0 0 0 0.5 0 0 0 0 0 0 0 1\n" + kLines.substr(kLines.find('\n') + 1),
                {"frame 0", "line 2", "got 15"}},
        BadCase{"not_a_number", kHeader + "0.5 0.5 0.5 0 0 0 0.5 0 0 0 0 0 0 0\n1.5 1.5 1.5 0 x 0 0.2 0 0 0 0 0 0 0\n",
                {"frame 0", "line 3", "column 'vy'", "not a number"}},
        BadCase{"inf_angle", kHeader + "0.5 0.5 0.5 0 0 0 0.5 0 inf 0 0 0 0 0\n1.5 1.5 1.5 0 0 0 0.2 0 0 0 0 0 0 0\n",
                {"frame 0", "line 2", "column 'ay'", "not finite"}},
        BadCase{"zero_radius", kHeader + "0.5 0.5 0.5 0 0 0 0 0 0 0 0 0 0 0\n1.5 1.5 1.5 0 0 0 0.2 0 0 0 0 0 0 0\n",
                {"frame 0", "line 2", "radius must be > 0"}},
        BadCase{"radius_changes", kGood + kHeader + "0.5 0.5 0.5 0 0 0 0.2 0 0 0 0 0 0 0\n1.5 1.5 1.5 0 0 0 0.5 0 0 0 0 0 0 0\n",
                {"frame 1", "line 5", "radius of particle 0 changes"}},
        BadCase{"three_radii", "3 0 0 0 0 2 2 2\n" + kLines + "1 1 1 0 0 0 0.3 0 0 0 0 0 0 0\n",
                {"frame 0", "more than two distinct radii"}},
        // N = 3 in frame 0 with 2 particle lines: the next header is read as a particle.
        BadCase{"fewer_lines_than_n", "3 0 0 0 0 2 2 2\n" + kLines + "3 1 0 0 0 2 2 2\n" + kLines + kLines,
                {"frame 0", "line 4", "8 fields of a header", "fewer particle lines than its N = 3"}},
        BadCase{"far_outside_the_box", kHeader + "0.5 -1e300 0.5 0 0 0 0.5 0 0 0 0 0 0 0\n" +
                                           kLines.substr(kLines.find('\n') + 1),
                {"frame 0", "line 2", "particle 0", "box edges outside the box"}},
        BadCase{"garbage_in_a_short_last_frame", kGood + kHeader + "garbage here\n",
                {"frame 1", "line 5", "got 2", "not a particle line"}},
        BadCase{"only_truncated_frame", kHeader + kLines.substr(0, kLines.find('\n') + 1),
                {"no complete frame", "1 of 2 particle lines"}}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(MercuryData, DirectoryIsRejected) {
  TempDir dir;
  EXPECT_THROW(MercuryDataReader(dir.file("")), FormatError);
}

TEST(MercuryData, SampleInData) {
  const std::string path = std::string(JAMLINES_DATA_DIR) + "/sample.data";
  MercuryDataReader r(path);
  EXPECT_TRUE(r.warnings().empty());
  EXPECT_GE(r.frame_count(), 3u);
  EXPECT_EQ(r.info().count(Species::Large) + r.info().count(Species::Small), r.info().size());
  EXPECT_GT(r.info().count(Species::Small), 0u);
  for (std::size_t k = 0; k < r.frame_count(); ++k) EXPECT_EQ(r.read_frame(k).position.size(), r.info().size());
}

}  // namespace
}  // namespace jamlines
