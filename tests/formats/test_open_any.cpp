// test_open_any: the reader is chosen by content, never by file name; missing, empty,
// unrecognised files and directories give one FormatError line.
#include <gtest/gtest.h>

#include <cstdlib>

#include "formats/error.hpp"
#include "formats/h5md_writer.hpp"
#include "formats/trajectory_reader.hpp"
#include "tests/formats/text_dump_fixtures.hpp"

namespace jamlines {
namespace {

using testing::contains_all;
using testing::DumpStyle;
using testing::lammps_dump;
using testing::make_scene;
using testing::mercury_data;
using testing::Scene;
using testing::TempDir;

/// The scene's first two frames as an H5MD file written by jamlines' own writer.
void write_h5md(const Scene& s, const std::string& path) {
  RunInfo info;
  info.species = s.species;
  info.radius = s.radius;
  info.parameters.set("n", static_cast<std::int64_t>(s.size()));
  H5mdWriter w(path, info);
  for (std::size_t k = 0; k < 2; ++k) {
    Frame f;
    f.step = s.frames[k].step;
    f.time = s.frames[k].time;
    f.box = Box(s.frames[k].edges);
    f.position = s.frames[k].position;
    f.velocity = s.frames[k].velocity;
    w.append(f);
  }
}

TEST(OpenAny, ChoosesByContentNotName) {
  const Scene s = make_scene(5, 2);
  TempDir dir;
  // Every name points at another format than the content.
  const std::string lammps = dir.write("run.data", lammps_dump(s));
  const std::string mercury = dir.write("run.lammpstrj", mercury_data(s));
  const std::string h5md = dir.file("notes.txt");
  write_h5md(s, h5md);
  DumpStyle timed;
  timed.time_item = true;
  timed.units_item = true;
  const std::string lammps_timed = dir.write("run.h5", "\n\n" + lammps_dump(s, timed));

  EXPECT_EQ(open_any(lammps)->info().format, "lammps-dump");
  EXPECT_EQ(open_any(mercury)->info().format, "mercury-data");
  EXPECT_EQ(open_any(h5md)->info().format, "h5md");
  EXPECT_EQ(open_any(lammps_timed)->info().format, "lammps-dump");
  for (const auto& p : {lammps, mercury, h5md, lammps_timed}) {
    const auto r = open_any(p);
    EXPECT_EQ(r->frame_count(), 2u) << p;
    EXPECT_EQ(r->info().path, p);
    EXPECT_EQ(r->read_frame(1).position.size(), s.size());
  }
}

TEST(OpenAny, HdfSignatureAfterUserBlock) {
  if (std::system("command -v h5jam >/dev/null 2>&1") != 0) GTEST_SKIP() << "h5jam (hdf5-tools) not installed";
  const Scene s = make_scene(4, 2);
  TempDir dir;
  const std::string plain = dir.file("plain.h5"), jammed = dir.file("jammed.bin");
  write_h5md(s, plain);
  const std::string ub = dir.write("ub.txt", "a user block: the HDF5 signature then sits at byte 512\n");
  const std::string cmd = "h5jam -i '" + plain + "' -u '" + ub + "' -o '" + jammed + "' >/dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const auto r = open_any(jammed);
  EXPECT_EQ(r->info().format, "h5md");
  EXPECT_EQ(r->frame_count(), 2u);
}

TEST(OpenAny, PassesOptionsOnAndValidatesThem) {
  const Scene s = make_scene(5, 1);
  TempDir dir;
  const std::string p = dir.write("d", lammps_dump(s));
  ReadOptions opt;
  opt.type_species = {{1, Species::Large}, {2, Species::Large}};  // the radius rule would make type 2 small
  const auto r = open_any(p, opt);
  EXPECT_EQ(r->info().count(Species::Small), 0u);
  EXPECT_EQ(r->info().count(Species::Large), 5u);
  opt.dt = -1.0;
  EXPECT_THROW(open_any(p, opt), std::invalid_argument);
}

struct BadCase {
  const char* name;
  std::string content;  // written to the file; "<dir>" makes a directory, "<none>" no file
  std::vector<std::string> parts;
};
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class OpenAnyBad : public ::testing::TestWithParam<BadCase> {};

TEST_P(OpenAnyBad, OneLineFormatError) {
  TempDir dir;
  std::string path = dir.file("input");
  if (GetParam().content == "<dir>") path = dir.file("");
  else if (GetParam().content != "<none>") dir.write("input", GetParam().content);
  try {
    open_any(path);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    std::vector<std::string> parts = GetParam().parts;
    parts.push_back(dir.file("").substr(0, dir.file("").size() - 1));
    EXPECT_TRUE(contains_all(e.what(), parts));
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Inputs, OpenAnyBad,
    ::testing::Values(
        BadCase{"missing", "<none>", {"no such file"}}, BadCase{"directory", "<dir>", {"is a directory"}},
        BadCase{"empty", "", {"empty file"}}, BadCase{"white_space", " \n\t\n", {"empty file"}},
        BadCase{"text", "hello world\n1 2 3\n", {"unrecognised content", "'hello world'"}},
        BadCase{"binary", std::string("\x00\x01\x02\xff\xfe garbage", 14), {"unrecognised content"}},
        BadCase{"mercury_2d", "2 0 0 0 1 1\n0.5 0.5 0 0 0.5 0 0 0\n", {"2D MercuryDPM"}},
        BadCase{"eight_numbers_real_first", "2.5 0 0 0 0 1 1 1\n", {"unrecognised content"}},
        BadCase{"atoms_item_first", "ITEM: ATOMS id x y z\n", {"unrecognised content"}},
        BadCase{"hdf5_signature_then_garbage", std::string("\x89HDF\r\n\x1a\n", 8) + std::string(600, 'x'), {}}),
    [](const auto& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace jamlines
