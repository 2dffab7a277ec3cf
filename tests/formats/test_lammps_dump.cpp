// test_lammps_dump: LAMMPS text dumps written by hand read to the known frames; every bad
// input gives its FormatError naming file, frame and line.
#include "formats/lammps_dump.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "formats/error.hpp"
#include "formats/read_options.hpp"
#include "formats/text_scan.hpp"
#include "tests/formats/text_dump_fixtures.hpp"

namespace jamlines {
namespace {

using testing::contains_all;
using testing::DumpStyle;
using testing::expect_frame;
using testing::lammps_dump;
using testing::make_scene;
using testing::Scene;
using testing::TempDir;

void expect_scene(const Scene& s, LammpsDumpReader& r, bool with_velocity = true) {
  ASSERT_EQ(r.frame_count(), s.frames.size());
  const RunInfo& info = r.info();
  EXPECT_EQ(info.format, "lammps-dump");
  EXPECT_EQ(info.radius, s.radius);
  EXPECT_EQ(info.species, s.species);
  EXPECT_EQ(r.atom_ids(), s.id);
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    const Frame f = r.read_frame(k);
    EXPECT_EQ(f.step, s.frames[k].step);
    EXPECT_EQ(r.step(k), s.frames[k].step);
    expect_frame(s, k, f, 1e-12, with_velocity);
  }
}

// --- every column layout reads to the same frames ------------------------------------

struct LayoutCase {
  const char* name;
  std::vector<std::string> columns;
  bool velocities;
};
void PrintTo(const LayoutCase& c, std::ostream* os) { *os << c.name; }

class LammpsLayout : public ::testing::TestWithParam<LayoutCase> {};

TEST_P(LammpsLayout, ReadsTheSceneInParticleOrder) {
  const Scene s = make_scene(8, 3);
  DumpStyle style;
  style.columns = GetParam().columns;
  TempDir dir;
  const std::string path = dir.write("dump.lammpstrj", lammps_dump(s, style));
  LammpsDumpReader r(path);
  expect_scene(s, r, GetParam().velocities);
}

INSTANTIATE_TEST_SUITE_P(
    Columns, LammpsLayout,
    ::testing::Values(
        LayoutCase{"plain", {"id", "type", "radius", "x", "y", "z", "vx", "vy", "vz"}, true},
        LayoutCase{"scaled", {"id", "type", "radius", "xs", "ys", "zs", "vx", "vy", "vz"}, true},
        LayoutCase{"unwrapped", {"id", "type", "radius", "xu", "yu", "zu", "ix", "iy", "iz", "vx", "vy", "vz"}, true},
        LayoutCase{"scaled_unwrapped", {"id", "type", "radius", "xsu", "ysu", "zsu", "vx", "vy", "vz"}, true},
        LayoutCase{"diameter", {"id", "type", "diameter", "x", "y", "z", "vx", "vy", "vz"}, true},
        LayoutCase{"odd_order_extra", {"vz", "c_ke", "z", "mass", "radius", "y", "ix", "vx", "id", "x", "vy", "f_1[2]"}, true},
        LayoutCase{"no_velocity_no_type", {"id", "x", "y", "z", "radius"}, false},
        LayoutCase{"partial_velocity_ignored", {"id", "radius", "x", "y", "z", "vx", "vy"}, false},
        LayoutCase{"wrapped_preferred_over_unwrapped", {"id", "radius", "xu", "yu", "zu", "x", "y", "z"}, false}),
    [](const auto& p) { return std::string(p.param.name); });

// --- hand-derived numbers ----------------------------------------------------------------

// Two atoms, listed id 7 before id 3; origin at (-2, 0, 10), edges (4, 2, 1).
const char* kTwoAtoms =
    "ITEM: TIMESTEP\n"
    "250\n"
    "ITEM: NUMBER OF ATOMS\n"
    "2\n"
    "ITEM: BOX BOUNDS pp pp pp\n"
    "-2 2\n"
    "0 2\n"
    "10 11\n"
    "ITEM: ATOMS id type x y z radius\n"
    "7 1 1.5 2.5 10.25 0.5\n"      // y = 2.5 lies outside [0, 2): wraps to 0.5
    "3 2 -2 -0.5 9.5 0.25\n";      // x at lo -> 0; y = -0.5 -> 1.5; z = 9.5 -> 0.5

TEST(LammpsDump, HandDerivedShiftWrapAndOrder) {
  TempDir dir;
  const std::string path = dir.write("two", kTwoAtoms);
  ReadOptions opt;
  opt.dt = 0.002;
  LammpsDumpReader r(path, opt);
  ASSERT_EQ(r.frame_count(), 1u);
  EXPECT_TRUE(r.warnings().empty());
  EXPECT_EQ(r.atom_ids(), (std::vector<std::int64_t>{3, 7}));
  EXPECT_EQ(r.atom_types(), (std::vector<int>{2, 1}));
  EXPECT_EQ(r.info().radius, (std::vector<double>{0.25, 0.5}));
  EXPECT_EQ(r.info().species, (std::vector<Species>{Species::Small, Species::Large}));
  EXPECT_DOUBLE_EQ(r.info().size_ratio(), 0.5);
  EXPECT_EQ(r.info().parameters.get_double("dt"), 0.002);
  const Frame f = r.read_frame(0);
  EXPECT_EQ(f.step, 250);
  EXPECT_DOUBLE_EQ(f.time, 0.5);  // 250 * 0.002
  EXPECT_EQ(f.box.edges(), (Vec3{4.0, 2.0, 1.0}));
  EXPECT_EQ(f.position[0], (Vec3{0.0, 1.5, 0.5}));
  EXPECT_EQ(f.position[1], (Vec3{3.5, 0.5, 0.25}));
  EXPECT_TRUE(f.velocity.empty());
  EXPECT_EQ(f.phase, Phase::Unknown);
  EXPECT_THROW(r.read_frame(1), std::out_of_range);
}

TEST(LammpsDump, TimeItemAndUnits) {
  const Scene s = make_scene(5, 3);
  DumpStyle style;
  style.time_item = true;
  style.units_item = true;
  TempDir dir;
  LammpsDumpReader r(dir.write("d", lammps_dump(s, style)));
  EXPECT_TRUE(r.warnings().empty());
  EXPECT_EQ(r.info().parameters.get_string("lammps_units"), "lj");
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(r.read_frame(k).time, s.frames[k].time);
}

TEST(LammpsDump, NoTimeNoDtWarnsAndGivesZero) {
  const Scene s = make_scene(5, 2);
  TempDir dir;
  const std::string path = dir.write("d", lammps_dump(s));
  LammpsDumpReader r(path);
  ASSERT_EQ(r.warnings().size(), 1u);
  EXPECT_TRUE(contains_all(r.warnings()[0], {path, "time is unknown"}));
  EXPECT_EQ(r.read_frame(1).time, 0.0);
  EXPECT_EQ(r.read_frame(1).step, 1000);
}

TEST(LammpsDump, CrlfLineEndingsAndBoundsWithoutFlags) {
  const Scene s = make_scene(6, 2);
  DumpStyle style;
  style.bounds = "";  // very old LAMMPS: "ITEM: BOX BOUNDS" alone
  std::string text = lammps_dump(s, style), crlf;
  for (const char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  TempDir dir;
  const std::string path = dir.write("crlf", crlf);
  LammpsDumpReader r(path);
  bool warned = false;
  for (const auto& w : r.warnings()) warned = warned || contains_all(w, {path, "no boundary flags", "periodic"});
  EXPECT_TRUE(warned) << ::testing::PrintToString(r.warnings());
  expect_scene(s, r);
}

TEST(LammpsDump, OneRadiusIsAllLarge) {
  TempDir dir;
  const std::string text =
      "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
      "ITEM: ATOMS id x y z radius\n1 .1 .1 .1 0.5\n2 .2 .2 .2 0.5\n3 .3 .3 .3 0.5\n";
  LammpsDumpReader r(dir.write("d", text));
  EXPECT_EQ(r.info().count(Species::Large), 3u);
  EXPECT_EQ(r.info().size_ratio(), 1.0);
}

// Three radii: an error without a type map, fine with one; type radii fill in a missing column.
const char* kThreeRadii =
    "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp pp\n0 3\n0 3\n0 3\n"
    "ITEM: ATOMS id type x y z radius\n1 1 .1 .1 .1 0.5\n2 2 .2 .2 .2 0.1\n3 2 .3 .3 .3 0.12\n";

TEST(LammpsDump, TypeMapNamesSpeciesOfPolydisperseDump) {
  TempDir dir;
  const std::string path = dir.write("three", kThreeRadii);
  try {
    LammpsDumpReader r(path);
    FAIL() << "three radii accepted without a map";
  } catch (const FormatError& e) {
    EXPECT_TRUE(contains_all(e.what(), {path, "frame 0", "more than two distinct radii", "--type-map"}));
  }
  ReadOptions opt;
  opt.type_species = parse_type_species("1:L,2:S");
  LammpsDumpReader r(path, opt);
  EXPECT_EQ(r.info().species, (std::vector<Species>{Species::Large, Species::Small, Species::Small}));
  EXPECT_EQ(r.info().radius, (std::vector<double>{0.5, 0.1, 0.12}));
}

TEST(LammpsDump, TypeRadiusWhenNoRadiusColumn) {
  TempDir dir;
  const std::string text =
      "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp pp\n0 3\n0 3\n0 3\n"
      "ITEM: ATOMS id type x y z\n2 2 .2 .2 .2\n1 1 .1 .1 .1\n3 2 .3 .3 .3\n";
  const std::string path = dir.write("noradius", text);
  try {
    LammpsDumpReader r(path);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_TRUE(contains_all(e.what(), {path, "frame 0", "line 11", "--type-radius"}));  // first row: type 1
  }
  ReadOptions opt;
  opt.type_radius = parse_type_radius("1:0.5, 2:0.075");
  LammpsDumpReader r(path, opt);
  EXPECT_EQ(r.info().radius, (std::vector<double>{0.5, 0.075, 0.075}));
  EXPECT_EQ(r.info().species, (std::vector<Species>{Species::Large, Species::Small, Species::Small}));
  EXPECT_DOUBLE_EQ(r.info().size_ratio(), 0.15);
}

// --- truncated last frames -------------------------------------------------------------

struct TruncCase {
  const char* name;
  std::size_t lines;  // whole lines removed from the end of a 3-frame dump of 6 atoms
  std::size_t bytes;  // then this many bytes more
  const char* what;
};
void PrintTo(const TruncCase& c, std::ostream* os) { *os << c.name; }

std::string cut(std::string text, std::size_t lines, std::size_t bytes) {
  for (std::size_t i = 0; i < lines; ++i) text.resize(text.rfind('\n', text.size() - 2) + 1);
  text.resize(text.size() - bytes);
  return text;
}

class LammpsTruncated : public ::testing::TestWithParam<TruncCase> {};

TEST_P(LammpsTruncated, WarnsAndKeepsCompleteFrames) {
  const Scene s = make_scene(6, 3);
  TempDir dir;
  const std::string path = dir.write("cut.lammpstrj", cut(lammps_dump(s), GetParam().lines, GetParam().bytes));
  LammpsDumpReader r(path);
  ASSERT_EQ(r.frame_count(), 2u);
  bool found = false;
  for (const auto& w : r.warnings())
    found = found || contains_all(w, {path, "frame 2", "truncated last frame", GetParam().what});
  EXPECT_TRUE(found) << ::testing::PrintToString(r.warnings());
  for (std::size_t k = 0; k < 2; ++k) expect_frame(s, k, r.read_frame(k));
}

INSTANTIATE_TEST_SUITE_P(
    Cuts, LammpsTruncated,
    ::testing::Values(TruncCase{"missing_atom_line", 1, 0, "5 of 6 atom lines"},
                      TruncCase{"cut_inside_last_line", 0, 40, "line 45, is cut"},
                      // The last vz, 17 digits, loses its final digits and its '\n': still 9 fields.
                      TruncCase{"cut_inside_last_number", 0, 4, "line 45, has no final newline"},
                      TruncCase{"no_final_newline", 0, 1, "line 45, has no final newline"},
                      TruncCase{"cut_two_lines_and_more", 2, 30, "4 of 6 atom lines"},  // the cut line counts
                      TruncCase{"only_atoms_item_left", 6, 0, "0 of 6 atom lines"},
                      TruncCase{"cut_inside_box_bounds", 10, 5, "header: line 35 is cut"},
                      TruncCase{"ends_after_timestep", 13, 0, "ends inside its header"}),
    [](const auto& p) { return std::string(p.param.name); });

// --- bad input: FormatError naming file, frame, line and the problem -------------------

struct BadCase {
  const char* name;
  std::string text;
  std::vector<std::string> parts;  // expected in the message (besides the path)
};
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

std::string header(std::int64_t step, int n, const std::string& bounds = "pp pp pp") {
  return fmt::format("ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS {}\n0 2\n0 2\n0 2\n", step, n, bounds);
}
const std::string kCols = "ITEM: ATOMS id type radius x y z\n";
const std::string kAtoms = "1 1 0.5 0.5 0.5 0.5\n2 2 0.2 1.5 1.5 1.5\n";
const std::string kGood = header(0, 2) + kCols + kAtoms;  // lines 1-11

class LammpsBad : public ::testing::TestWithParam<BadCase> {};

TEST_P(LammpsBad, FormatErrorNamesFileFrameLine) {
  TempDir dir;
  const std::string path = dir.write("bad.lammpstrj", GetParam().text);
  try {
    LammpsDumpReader r(path);
    for (std::size_t k = 0; k < r.frame_count(); ++k) r.read_frame(k);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    std::vector<std::string> parts = GetParam().parts;
    parts.push_back(path);
    EXPECT_TRUE(contains_all(e.what(), parts));
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Inputs, LammpsBad,
    ::testing::Values(
        BadCase{"empty", "", {"empty file"}},
        BadCase{"blank", "\n  \n", {"empty file"}},
        BadCase{"fixed_boundary", header(0, 2, "ff pp pp") + kCols + kAtoms, {"frame 0", "line 5", "'ff'", "periodic"}},
        BadCase{"shrink_wrapped", header(0, 2, "pp pp ss") + kCols + kAtoms, {"frame 0", "line 5", "'ss'", "axis z"}},
        BadCase{"mixed_boundary", kGood + header(10, 2, "pp fm pp") + kCols + kAtoms, {"frame 1", "line 16", "'fm'"}},
        BadCase{"triclinic",
                "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS xy xz yz pp pp pp\n0 2 0\n0 2 0\n0 2 0\n" +
                    kCols + kAtoms,
                {"frame 0", "line 5", "triclinic"}},
        BadCase{"n_changes", kGood + header(10, 3) + kCols + kAtoms + "3 1 0.5 1 1 1\n",
                {"frame 1", "line 15", "changes from 2 (frame 0) to 3"}},
        BadCase{"too_few_columns", kGood + header(10, 2) + kCols + "1 1 0.5 0.5 0.5\n2 2 0.2 1.5 1.5 1.5\n",
                {"frame 1", "line 21", "expected 6 columns", "got 5"}},
        BadCase{"too_many_columns", header(0, 2) + kCols + "1 1 0.5 0.5 0.5 0.5 9\n2 2 0.2 1.5 1.5 1.5\n",
                {"frame 0", "line 10", "got 7"}},
        BadCase{"not_a_number", header(0, 2) + kCols + "1 1 0.5 0.5 abc 0.5\n2 2 0.2 1.5 1.5 1.5\n",
                {"frame 0", "line 10", "column 'y'", "not a number", "'abc'"}},
        BadCase{"nan", kGood + header(10, 2) + kCols + "1 1 0.5 0.5 0.5 0.5\n2 2 0.2 nan 1.5 1.5\n",
                {"frame 1", "line 22", "column 'x'", "not finite"}},
        BadCase{"inf", header(0, 2) + kCols + "1 1 0.5 0.5 0.5 -inf\n2 2 0.2 1.5 1.5 1.5\n",
                {"frame 0", "line 10", "not finite"}},
        BadCase{"id_not_integer", header(0, 2) + kCols + "1.5 1 0.5 0.5 0.5 0.5\n2 2 0.2 1.5 1.5 1.5\n",
                {"frame 0", "line 10", "column 'id'", "not an integer"}},
        BadCase{"duplicate_id_frame0", header(0, 2) + kCols + "2 1 0.5 0.5 0.5 0.5\n2 2 0.2 1.5 1.5 1.5\n",
                {"frame 0", "line 11", "duplicate atom id 2", "line 10"}},
        BadCase{"duplicate_id_frame1", kGood + header(10, 2) + kCols + "1 1 0.5 0.5 0.5 0.5\n1 2 0.2 1.5 1.5 1.5\n",
                {"frame 1", "line 22", "duplicate atom id 1"}},
        BadCase{"new_id", kGood + header(10, 2) + kCols + "1 1 0.5 0.5 0.5 0.5\n5 2 0.2 1.5 1.5 1.5\n",
                {"frame 1", "line 22", "atom id 5 is not in frame 0"}},
        BadCase{"radius_changes", kGood + header(10, 2) + kCols + "1 1 0.5 0.5 0.5 0.5\n2 2 0.3 1.5 1.5 1.5\n",
                {"frame 1", "line 22", "radius of atom id 2 changes"}},
        BadCase{"negative_radius", header(0, 2) + kCols + "1 1 0.5 0.5 0.5 0.5\n2 2 -0.2 1.5 1.5 1.5\n",
                {"frame 0", "line 11", "radius must be > 0"}},
        BadCase{"three_radii", header(0, 3) + kCols + kAtoms + "3 3 0.3 1 1 1\n", {"frame 0", "more than two"}},
        BadCase{"no_id", header(0, 2) + "ITEM: ATOMS type radius x y z\n1 0.5 0.5 0.5 0.5\n2 0.2 1.5 1.5 1.5\n",
                {"frame 0", "line 9", "no 'id' column"}},
        BadCase{"no_position", header(0, 2) + "ITEM: ATOMS id radius x y\n1 0.5 0.5 0.5\n2 0.2 1.5 1.5\n",
                {"frame 0", "line 9", "position columns"}},
        BadCase{"no_radius_no_type", header(0, 2) + "ITEM: ATOMS id x y z\n1 0.5 0.5 0.5\n2 1.5 1.5 1.5\n",
                {"frame 0", "line 9", "radius"}},
        BadCase{"atom_lines_missing_mid_file", header(0, 2) + kCols + "1 1 0.5 0.5 0.5 0.5\n" + kGood,
                {"frame 0", "line 11", "only 1 atom lines", "says 2"}},
        BadCase{"unknown_item", kGood + "ITEM: FOO\n1\n", {"frame 1", "line 12", "unknown item"}},
        BadCase{"garbage_between_frames", kGood + "hello\n", {"frame 1", "line 12", "more atom lines than NUMBER OF ATOMS"}},
        BadCase{"extra_atom_line", kGood + "3 1 0.5 1 1 1\n" + header(10, 2) + kCols + kAtoms,
                {"frame 1", "line 12", "after the 2 atom lines of frame 0", "'3 1 0.5 1 1 1'"}},
        BadCase{"not_a_dump", "hello\n", {"frame 0", "line 1", "not a LAMMPS dump"}},
        BadCase{"garbage_inside_header", "ITEM: TIMESTEP\n0\nhello\n", {"frame 0", "line 3", "expected an 'ITEM:' line"}},
        BadCase{"bad_timestep", "ITEM: TIMESTEP\nx1\n", {"frame 0", "line 2", "timestep must be an integer"}},
        BadCase{"zero_atoms", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n0\n", {"frame 0", "line 4", "> 0"}},
        BadCase{"box_not_numbers", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 2\n0 b\n0 2\n" +
                                       kCols + kAtoms,
                {"frame 0", "line 7", "axis y", "not numbers"}},
        BadCase{"box_inverted", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 2\n0 2\n3 2\n" +
                                    kCols + kAtoms,
                {"frame 0", "line 8", "axis z", "hi must exceed lo"}},
        BadCase{"box_nan", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\nnan 2\n0 2\n0 2\n" +
                               kCols + kAtoms,
                {"frame 0", "line 6", "not finite"}},
        BadCase{"atoms_before_box", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\n" + kCols + kAtoms,
                {"frame 0", "line 5", "without ITEM: BOX BOUNDS"}},
        BadCase{"far_outside_the_box", header(0, 2) + kCols + "1 1 0.5 1e300 0.5 0.5\n2 2 0.2 1.5 1.5 1.5\n",
                {"frame 0", "line 10", "atom id 1", "(1e+300, 0.5, 0.5)", "box edges outside the box"}},
        BadCase{"far_outside_in_frame_1", kGood + header(10, 2) + kCols + "1 1 0.5 0.5 0.5 0.5\n2 2 0.2 1.5 -3e7 1.5\n",
                {"frame 1", "line 22", "atom id 2", "1.5e+07 box edges outside"}},
        BadCase{"garbage_in_a_short_last_frame", kGood + header(10, 2) + kCols + "hello world\n",
                {"frame 1", "line 21", "got 2", "not an atom line"}},
        BadCase{"garbage_before_a_cut_line", kGood + header(10, 2) + kCols + "hello\n1 1 0.5",
                {"frame 1", "line 21", "got 1", "not an atom line"}},
        BadCase{"only_truncated_frame", header(0, 2) + kCols + "1 1 0.5 0.5 0.5 0.5\n",
                {"no complete frame", "1 of 2 atom lines"}}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(LammpsDump, AOneFrameFileWithoutFinalNewlineIsKeptSayingSo) {
  TempDir dir;
  const std::string path = dir.write("one.lammpstrj", kGood.substr(0, kGood.size() - 1));
  LammpsDumpReader r(path);
  ASSERT_EQ(r.frame_count(), 1u);
  ASSERT_FALSE(r.warnings().empty());
  EXPECT_TRUE(contains_all(r.warnings().front(), {path, "frame 0", "without a newline", "line 11", "'1.5'",
                                                  "taken as complete"}));
  EXPECT_EQ(r.read_frame(0).position[1][2], 1.5);
}

TEST(LammpsDump, FarOutsideButRecoverableImagesAreWrapped) {
  // 1e5 edges away is a long unwrapped trajectory, not a broken coordinate: wrapped exactly
  // enough (the box edge is 2, the image 0.5 + 2e5).
  TempDir dir;
  const std::string path =
      dir.write("far.lammpstrj", header(0, 2) + kCols + "1 1 0.5 200000.5 0.5 0.5\n2 2 0.2 1.5 1.5 1.5\n");
  LammpsDumpReader r(path);
  EXPECT_NEAR(r.read_frame(0).position[0][0], 0.5, 1e-9);
}

TEST(LammpsDump, TypeMapThatMakesSmallParticlesLargerIsAnError) {
  const Scene s = make_scene(6, 1);  // type 1 radius 0.5, type 2 radius 0.2
  TempDir dir;
  const std::string path = dir.write("d.lammpstrj", lammps_dump(s));
  ReadOptions opt;
  opt.type_species = parse_type_species("1:S,2:L");
  try {
    LammpsDumpReader r(path, opt);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_TRUE(contains_all(e.what(), {path, "type 1 = S has radius 0.5", "type 2 = L has 0.2", "delta = 2.5",
                                        "swap L and S"}));
  }
  opt.type_species = parse_type_species("1:L,2:S");
  EXPECT_DOUBLE_EQ(LammpsDumpReader(path, opt).info().size_ratio(), 0.4);
}

TEST(LammpsDump, RepeatedStepsWarnNamingTheFrames) {
  const Scene s = make_scene(6, 2);  // steps 0 and 1000
  TempDir dir;
  DumpStyle style;
  style.time_item = true;  // no warning about the time: the step warning is the only one
  const std::string once = lammps_dump(s, style);
  const std::string path = dir.write("twice.lammpstrj", once + once);
  LammpsDumpReader r(path);
  ASSERT_EQ(r.frame_count(), 4u);
  ASSERT_EQ(r.warnings().size(), 1u);
  EXPECT_TRUE(contains_all(r.warnings()[0], {path, "2 frame(s) repeat the step", "step 0 is frames 0 and 2",
                                             "--frame"}));
  // Steps that only go back (a restart from an earlier step) warn too.
  Scene back = s;
  back.frames[1].step = -5;
  LammpsDumpReader r2(dir.write("back.lammpstrj", lammps_dump(back, style)));
  ASSERT_EQ(r2.warnings().size(), 1u);
  EXPECT_TRUE(contains_all(r2.warnings()[0], {"steps go back at frame 1", "step -5 after 0"}));
  EXPECT_TRUE(LammpsDumpReader(dir.write("once.lammpstrj", once)).warnings().empty());
}

TEST(LammpsDump, PositionResolutionFromTheDigitsWritten) {
  // %g (6 significant digits) in a box of edge 20: the largest coordinates step by 1e-4.
  TempDir dir;
  const std::string g6 = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp pp\n0 20\n0 20\n0 20\n" +
                         kCols + "1 1 0.5 12.3457 0.5 0.123457\n2 2 0.2 1.5 19.9876 1.23457e-05\n3 1 0.5 0 7 8.1\n";
  EXPECT_DOUBLE_EQ(LammpsDumpReader(dir.write("g6.lammpstrj", g6)).read_frame(0).position_resolution, 1e-4);
  // %.17g: about 1e-15 of 10.
  const Scene s = make_scene(6, 1);
  const double q = LammpsDumpReader(dir.write("g17.lammpstrj", lammps_dump(s))).read_frame(0).position_resolution;
  EXPECT_GT(q, 0.0);
  EXPECT_LT(q, 1e-14);
  // Scaled coordinates: the step of the fraction times the edge.
  const std::string xs = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 20\n0 20\n0 20\n"
                         "ITEM: ATOMS id type radius xs ys zs\n1 1 0.5 0.123 0.5 0.5\n2 2 0.2 0.75 0.25 0.625\n";
  EXPECT_DOUBLE_EQ(LammpsDumpReader(dir.write("xs.lammpstrj", xs)).read_frame(0).position_resolution, 20e-3);
}

TEST(DecimalResolution, StepOfTheLastDigitOfTheLargestNumbers) {
  const auto of = [](std::initializer_list<const char*> tokens) {
    text::DecimalResolution d;
    for (const char* t : tokens) d.add(t);
    return d.resolution();
  };
  EXPECT_EQ(of({}), 0.0);
  EXPECT_EQ(of({"0", "-0.000"}), 0.0);  // zeros say nothing
  EXPECT_DOUBLE_EQ(of({"12.3456"}), 1e-4);
  EXPECT_DOUBLE_EQ(of({"-7.56546"}), 1e-5);
  EXPECT_DOUBLE_EQ(of({"1.23456e-05"}), 1e-10);
  EXPECT_DOUBLE_EQ(of({"1.5E+02"}), 10.0);
  EXPECT_DOUBLE_EQ(of({"0.00123"}), 1e-5);
  EXPECT_DOUBLE_EQ(of({"+42"}), 1.0);
  // %g drops trailing zeros: 1.5 among 6-digit numbers is still a 6-digit writer.
  EXPECT_DOUBLE_EQ(of({"1.5", "3.14159", "19.9876"}), 1e-4);
  EXPECT_EQ(of({"abc", "1.2.3"}), 0.0);
}

TEST(LammpsDump, DirectoryAndMissingFile) {
  TempDir dir;
  try {
    LammpsDumpReader r(dir.file(""));
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_TRUE(contains_all(e.what(), {"is a directory"}));
  }
  const std::string missing = dir.file("nope.lammpstrj");
  try {
    LammpsDumpReader r(missing);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_TRUE(contains_all(e.what(), {missing, "no such file"}));
  }
}

// --- option parsers --------------------------------------------------------------------

TEST(ReadOptionsParse, TypeMapAndTypeRadius) {
  EXPECT_EQ(parse_type_species("1:L,2:S"), (std::map<int, Species>{{1, Species::Large}, {2, Species::Small}}));
  EXPECT_EQ(parse_type_species(" 3 : large , 4:small,5:0,6:1"),
            (std::map<int, Species>{{3, Species::Large}, {4, Species::Small}, {5, Species::Large}, {6, Species::Small}}));
  EXPECT_EQ(parse_type_radius("1:0.5,2:7.5e-2"), (std::map<int, double>{{1, 0.5}, {2, 0.075}}));
  for (const char* bad : {"", "1", "1=L", "x:L", "1:M", "1:L,1:S", "1:L,", "-1:L"})
    EXPECT_THROW(parse_type_species(bad), std::invalid_argument) << bad;
  for (const char* bad : {"", "1:0", "1:-0.5", "1:nan", "1:inf", "1:abc", "1:0.5,1:0.2", "2"})
    EXPECT_THROW(parse_type_radius(bad), std::invalid_argument) << bad;
  try {
    parse_type_species("1:L,2:Q");
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(contains_all(e.what(), {"'2:Q'", "L or S"}));
  }
  ReadOptions o;
  o.dt = -1.0;
  EXPECT_THROW(validate(o), std::invalid_argument);
  o.dt = std::nan("");
  EXPECT_THROW(validate(o), std::invalid_argument);
  o.dt = 0.0;
  o.type_radius[1] = 0.0;
  EXPECT_THROW(validate(o), std::invalid_argument);
}

TEST(SpeciesFromRadius, Rule) {
  EXPECT_EQ(species_from_radius({0.2, 0.5, 0.2}), (std::vector<Species>{Species::Small, Species::Large, Species::Small}));
  EXPECT_EQ(species_from_radius({0.3, 0.3}), (std::vector<Species>{Species::Large, Species::Large}));
  EXPECT_TRUE(species_from_radius({}).empty());
  EXPECT_THROW(species_from_radius({0.1, 0.2, 0.3}), std::invalid_argument);
}

// --- the sample made by the real LAMMPS (data/sample.lammps.in) --------------------------

TEST(LammpsDump, SampleFromRealLammps) {
  const std::string path = std::string(JAMLINES_DATA_DIR) + "/sample.lammpstrj";
  LammpsDumpReader r(path);
  EXPECT_TRUE(r.warnings().empty()) << ::testing::PrintToString(r.warnings());
  ASSERT_EQ(r.frame_count(), 6u);
  const RunInfo& info = r.info();
  ASSERT_EQ(info.size(), 210u);
  EXPECT_EQ(info.count(Species::Large), 105u);
  EXPECT_EQ(info.count(Species::Small), 105u);
  EXPECT_DOUBLE_EQ(info.size_ratio(), 0.4);
  EXPECT_EQ(info.parameters.all().size(), 0u);
  // Frame 0: atom 1 sits at (-2.4, 0, 1.2) in the box [-3,3) x [0,7.2) x [1,9.4).
  const Frame f0 = r.read_frame(0);
  EXPECT_EQ(f0.step, 0);
  EXPECT_NEAR(f0.position[0][0], 0.6, 1e-12);
  EXPECT_NEAR(f0.position[0][1], 0.0, 1e-12);
  EXPECT_NEAR(f0.position[0][2], 0.2, 1e-12);
  EXPECT_NEAR(f0.box.edge(0), 6.0, 1e-12);
  EXPECT_NEAR(f0.box.edge(1), 7.2, 1e-12);
  EXPECT_NEAR(f0.box.edge(2), 8.4, 1e-12);
  // The box shrinks by 20 % per side over the run (fix deform ... scale 0.8).
  const Frame f5 = r.read_frame(5);
  EXPECT_EQ(f5.step, 2000);
  EXPECT_DOUBLE_EQ(f5.time, 10.0);  // ITEM: TIME, dt = 0.005
  EXPECT_NEAR(f5.box.edge(0), 4.8, 1e-9);
  EXPECT_NEAR(f5.volume_fraction(info) / f0.volume_fraction(info), 1.0 / (0.8 * 0.8 * 0.8), 1e-9);
  EXPECT_EQ(f5.velocity.size(), 210u);
}

}  // namespace
}  // namespace jamlines
