// H5MD writer/reader: bit-exact round trips, appending after reopen, the on-disk layout
// of SCHEMA.md, schema versioning, and what h5py and MDAnalysis read from a jamlines file.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <cstdio>
#include <cstdlib>
#include <chrono>
#include <fstream>
#include <iterator>
#include <thread>
#include <limits>
#include <sstream>

#include "formats/error.hpp"
#include "formats/h5md_reader.hpp"
#include "formats/h5md_writer.hpp"
#include "test_h5md_util.hpp"

namespace jamlines {
namespace {

using test::expect_same_frame;
using test::make_frame;
using test::make_run;
using test::TempDir;

/// Writes `frames` frames of make_frame with a trace sample at every 50 steps before each,
/// varying the set of observables: frame 2 lacks "pressure", frames >= 3 add "pressure_damping".
std::vector<Frame> write_run(const std::string& path, const RunInfo& info, std::size_t frames,
                             const H5mdWriterOptions& opt = {}) {
  H5mdWriter w(path, info, opt);
  std::vector<Frame> written;
  for (std::size_t k = 0; k < frames; ++k) {
    Frame f = make_frame(k, info.size(), opt.write_velocities);
    if (k == 2) f.observables.erase("pressure");
    if (k >= 3) f.observables["pressure_damping"] = -1e-3 * static_cast<double>(k);
    for (int s = 0; s < 2; ++s) {
      const std::int64_t step = f.step - 50 + 50 * s;
      w.append_trace(step, 0.001 * static_cast<double>(step),
                     {{"phi", 0.3 + 1e-4 * static_cast<double>(step)}, {"E_kin", std::exp(-0.01 * static_cast<double>(step))}});
    }
    w.append(f);
    written.push_back(f);
    if (!opt.write_velocities) written.back().velocity.clear();
  }
  EXPECT_EQ(w.frames_written(), frames);
  return written;
}

TEST(H5mdRoundTrip, FramesInfoParametersObservablesTraceBitExact) {
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const RunInfo info = make_run(4, 3);
  const auto written = write_run(path, info, 5);

  H5mdReader r(path);
  EXPECT_TRUE(r.warnings().empty()) << r.warnings().front();
  EXPECT_EQ(r.schema_version(), kH5mdSchemaVersion);
  EXPECT_EQ(r.particle_group(), "all");
  EXPECT_EQ(r.info().format, "h5md");
  EXPECT_EQ(r.info().path, path);
  EXPECT_EQ(r.info().species, info.species);
  EXPECT_EQ(r.info().radius, info.radius);
  EXPECT_EQ(r.info().parameters, info.parameters);  // int64, double and string, keys and values
  ASSERT_EQ(r.frame_count(), 5u);
  for (std::size_t k = 0; k < 5; ++k) expect_same_frame(r.read_frame(k), written[k], k);
  EXPECT_EQ(r.read_frame(2).observables.count("pressure"), 0u);
  EXPECT_EQ(r.read_frame(1).observables.count("pressure_damping"), 0u);
  EXPECT_THROW(r.read_frame(5), std::out_of_range);

  ASSERT_TRUE(r.has_trace());
  const auto trace = r.read_trace();
  ASSERT_EQ(trace.size(), 4u);  // phi, E_kin, step, time
  ASSERT_EQ(trace.at("step").size(), 10u);
  for (std::size_t j = 0; j < 10; ++j) {
    const double step = static_cast<double>(100 * (j / 2)) - 50.0 + 50.0 * static_cast<double>(j % 2);
    EXPECT_EQ(trace.at("step")[j], step);
    EXPECT_EQ(trace.at("time")[j], 0.001 * step);
    EXPECT_EQ(trace.at("phi")[j], 0.3 + 1e-4 * step);
    EXPECT_EQ(trace.at("E_kin")[j], std::exp(-0.01 * step));
  }
}

struct OptionCase {
  const char* name;
  H5mdWriterOptions options;
};

class H5mdWriterOptionsTest : public ::testing::TestWithParam<OptionCase> {};

TEST_P(H5mdWriterOptionsTest, RoundTripsBitExact) {
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const RunInfo info = make_run(3, 5, 0.15);
  const auto written = write_run(path, info, 3, GetParam().options);
  H5mdReader r(path);
  ASSERT_EQ(r.frame_count(), 3u);
  for (std::size_t k = 0; k < 3; ++k) expect_same_frame(r.read_frame(k), written[k], k);
  EXPECT_EQ(r.read_frame(0).velocity.empty(), !GetParam().options.write_velocities);
}

H5mdWriterOptions with(bool velocities, std::size_t frames, std::vector<std::string> observables = {}) {
  H5mdWriterOptions o;
  o.write_velocities = velocities;
  o.frame_capacity = frames;
  o.observables = std::move(observables);
  return o;
}

INSTANTIATE_TEST_SUITE_P(Options, H5mdWriterOptionsTest,
                         ::testing::Values(OptionCase{"defaults", {}}, OptionCase{"no_velocities", with(false, 0)},
                                           OptionCase{"exact_room", with(true, 3)},
                                           OptionCase{"room_for_one", with(true, 1)},
                                           OptionCase{"declared_observables",
                                                      with(true, 8, {"pressure", "kinetic_energy", "unused"})}),
                         [](const auto& p) { return std::string(p.param.name); });

TEST(H5mdWriter, SameRunTwiceGivesTheSameBytes) {
  // No object carries a timestamp (HDF5 stores creation and modification times by
  // default, to the second): the root group's did until its creation list was untimed.
  TempDir tmp;
  auto write = [&](const std::string& path) {
    H5mdWriterOptions opt;
    opt.overwrite = true;
    H5mdWriter w(path, make_run(6, 4), opt);
    for (std::size_t k = 0; k < 3; ++k) w.append(make_frame(k, 10));
  };
  auto bytes = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  write(tmp.file("a.h5"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // the next second
  write(tmp.file("b.h5"));
  const std::string a = bytes(tmp.file("a.h5")), b = bytes(tmp.file("b.h5"));
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "the files differ";
}

TEST(H5mdWriter, RefusesToOverwriteUnlessAsked) {
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const RunInfo info = make_run(2, 2);
  { H5mdWriter w(path, info); }
  try {
    H5mdWriter w(path, info);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  H5mdWriterOptions opt;
  opt.overwrite = true;
  EXPECT_NO_THROW(H5mdWriter(path, info, opt));
  EXPECT_THROW(H5mdWriter(tmp.path().string(), info, opt), FormatError);  // a directory
}

TEST(H5mdWriter, RejectsInconsistentFrames) {
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const RunInfo info = make_run(2, 2);
  H5mdWriter w(path, info);
  w.append(make_frame(0, 4));
  Frame f = make_frame(1, 4);
  f.position.pop_back();
  EXPECT_THROW(w.append(f), FormatError);
  f = make_frame(1, 4);
  f.position[2][1] = std::numeric_limits<double>::quiet_NaN();
  try {
    w.append(f);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.frame(), 1);
    EXPECT_NE(std::string(e.what()).find("particle 2"), std::string::npos) << e.what();
  }
  f = make_frame(1, 4);
  f.velocity.clear();
  EXPECT_THROW(w.append(f), FormatError);
  f = make_frame(1, 4);
  f.observables["a/b"] = 1.0;
  EXPECT_THROW(w.append(f), FormatError);
  // The rejected frames left nothing behind: the next good frame is frame 1.
  w.append(make_frame(1, 4));
  EXPECT_EQ(w.frames_written(), 2u);
  RunInfo bad = info;
  bad.radius[0] = -1.0;
  EXPECT_THROW(H5mdWriter(tmp.file("bad.h5"), bad), FormatError);
  bad = info;
  bad.parameters.set("jamlines_schema_version", std::int64_t{3});
  EXPECT_THROW(H5mdWriter(tmp.file("bad2.h5"), bad), FormatError);
}

TEST(H5mdWriter, ReopenDropsFramesBeyondKeepAndContinues) {
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const RunInfo info = make_run(4, 3);
  const auto first = write_run(path, info, 6);
  std::vector<Frame> expected(first.begin(), first.begin() + 3);
  {
    auto w = H5mdWriter::reopen(path, 3);
    EXPECT_EQ(w->frames_written(), 3u);
    EXPECT_EQ(w->path(), path);
    for (std::size_t k = 3; k < 5; ++k) {
      Frame f = make_frame(k + 50, info.size());  // other content than before the reopen
      f.step = static_cast<std::int64_t>(100 * k);
      f.observables = {{"pressure_damping", 7.0}, {"new_observable", 1.5}};
      w->append_trace(f.step, 0.5, {{"phi", 0.61}});  // E_kin missing: NaN in the file
      w->append(f);
      expected.push_back(f);
    }
    EXPECT_EQ(w->frames_written(), 5u);
  }
  H5mdReader r(path);
  ASSERT_EQ(r.frame_count(), 5u);
  for (std::size_t k = 0; k < 5; ++k) expect_same_frame(r.read_frame(k), expected[k], k);
  const auto trace = r.read_trace();
  // Samples up to the last kept frame's step (200): -50, 0, 50, 100, 150, 200; then 300, 400.
  const std::vector<double> steps{-50, 0, 50, 100, 150, 200, 300, 400};
  EXPECT_EQ(trace.at("step"), steps);
  EXPECT_EQ(trace.at("phi")[6], 0.61);
  EXPECT_TRUE(std::isnan(trace.at("E_kin")[7]));
  EXPECT_EQ(trace.at("E_kin")[5], std::exp(-0.01 * 200.0));
}

TEST(H5mdWriter, ReopenToZeroFramesAndItsErrors) {
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const RunInfo info = make_run(2, 1);
  write_run(path, info, 2);
  EXPECT_THROW(H5mdWriter::reopen(path, 3), FormatError);
  EXPECT_THROW(H5mdWriter::reopen(tmp.file("missing.h5"), 0), FormatError);
  {
    auto w = H5mdWriter::reopen(path, 0);
    w->append(make_frame(9, 3));
  }
  H5mdReader r(path);
  ASSERT_EQ(r.frame_count(), 1u);
  expect_same_frame(r.read_frame(0), make_frame(9, 3), 0);
  for (const auto& [name, v] : r.read_trace()) EXPECT_TRUE(v.empty()) << name;  // none at or before a kept frame
}

TEST(H5mdWriter, NewColumnsAndMoreRoomRebuildTheFile) {
  // A file built with room for 2 frames and no declared columns: the first frame, the
  // third (more room), a new observable and a new trace column each rebuild it.
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  H5mdWriterOptions opt;
  opt.frame_capacity = 2;
  opt.trace_capacity = 1;
  std::vector<Frame> written;
  {
    H5mdWriter w(path, make_run(3, 2), opt);
    for (std::size_t k = 0; k < 5; ++k) {
      Frame f = make_frame(k, 5);
      if (k == 3) f.observables["late"] = 7.0;
      w.append_trace(f.step, f.time, k == 4 ? std::map<std::string, double>{{"x", 1.0}, {"y", 2.0}}
                                           : std::map<std::string, double>{{"x", 0.5}});
      w.append(f);
      written.push_back(f);
      EXPECT_EQ(w.frames_written(), k + 1);
    }
  }
  H5mdReader r(path);
  ASSERT_EQ(r.frame_count(), 5u);
  for (std::size_t k = 0; k < 5; ++k) expect_same_frame(r.read_frame(k), written[k], k);
  EXPECT_EQ(r.read_frame(2).observables.count("late"), 0u);  // NaN before it appeared
  const auto trace = r.read_trace();
  ASSERT_EQ(trace.at("x").size(), 5u);
  EXPECT_TRUE(std::isnan(trace.at("y")[3]));
  EXPECT_EQ(trace.at("y")[4], 2.0);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

// ---- The layout on disk (SCHEMA.md), checked with the HDF5 C API ----

hid_t open_ds(hid_t f, const char* p) { return H5Dopen2(f, p, H5P_DEFAULT); }

std::vector<hsize_t> dims(hid_t ds) {
  const hid_t s = H5Dget_space(ds);
  std::vector<hsize_t> d(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s)));
  H5Sget_simple_extent_dims(s, d.data(), nullptr);
  H5Sclose(s);
  return d;
}

haddr_t address(hid_t f, const char* p) {
  H5O_info_t oi;
  EXPECT_GE(H5Oget_info_by_name2(f, p, &oi, H5O_INFO_BASIC, H5P_DEFAULT), 0) << p;
  return oi.addr;
}

TEST(H5mdLayout, MatchesSchema) {
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const RunInfo info = make_run(4, 3);
  write_run(path, info, 3);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  int version[2] = {0, 0};
  const hid_t av = H5Aopen_by_name(f, "/h5md", "version", H5P_DEFAULT, H5P_DEFAULT);
  H5Aread(av, H5T_NATIVE_INT, version);
  H5Aclose(av);
  EXPECT_EQ(version[0], 1);
  EXPECT_EQ(version[1], 1);
  EXPECT_GT(H5Aexists_by_name(f, "/h5md/author", "name", H5P_DEFAULT), 0);
  EXPECT_GT(H5Aexists_by_name(f, "/h5md/creator", "version", H5P_DEFAULT), 0);

  // box: dimension 3, boundary as fixed-length strings, edges [T][3][3] diagonal.
  const hid_t ab = H5Aopen_by_name(f, "/particles/all/box", "boundary", H5P_DEFAULT, H5P_DEFAULT);
  const hid_t tb = H5Aget_type(ab);
  EXPECT_EQ(H5Tis_variable_str(tb), 0);
  char boundary[3][8];
  H5Aread(ab, tb, boundary);
  EXPECT_EQ(std::string(boundary[2], 8), "periodic");
  H5Tclose(tb);
  H5Aclose(ab);
  const hid_t edges = open_ds(f, "/particles/all/box/edges/value");
  EXPECT_EQ(dims(edges), (std::vector<hsize_t>{3, 3, 3}));
  double e[3][3][3];
  H5Dread(edges, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, e);
  const Frame f1 = make_frame(1, 7);
  EXPECT_EQ(e[1][0][0], f1.box.edge(0));
  EXPECT_EQ(e[1][2][2], f1.box.edge(2));
  EXPECT_EQ(e[1][0][1], 0.0);
  H5Dclose(edges);

  // step/time of box, velocity, phase and observables are hard links to position's.
  const haddr_t step = address(f, "/particles/all/position/step");
  for (const char* p : {"/particles/all/box/edges/step", "/particles/all/velocity/step", "/observables/phase/step",
                        "/observables/pressure/step"})
    EXPECT_EQ(address(f, p), step) << p;
  EXPECT_EQ(address(f, "/particles/all/box/edges/time"), address(f, "/particles/all/position/time"));
  EXPECT_EQ(address(f, "/jamlines/trace/E_kin/step"), address(f, "/jamlines/trace/phi/step"));

  // position: float64, [T][N][3], unfiltered, one chunk spanning the whole room
  // (maxdims), allocated up front; the oldest file format (superblock 0).
  const hid_t pos = open_ds(f, "/particles/all/position/value");
  EXPECT_EQ(dims(pos), (std::vector<hsize_t>{3, 7, 3}));
  const hid_t pt = H5Dget_type(pos);
  EXPECT_GT(H5Tequal(pt, H5T_IEEE_F64LE), 0);
  H5Tclose(pt);
  const hid_t dcpl = H5Dget_create_plist(pos);
  hsize_t chunk[3];
  ASSERT_EQ(H5Pget_chunk(dcpl, 3, chunk), 3);
  EXPECT_EQ(H5Pget_nfilters(dcpl), 0);
  H5D_fill_time_t fill_time;
  H5Pget_fill_time(dcpl, &fill_time);
  EXPECT_EQ(fill_time, H5D_FILL_TIME_ALLOC);
  H5Pclose(dcpl);
  const hid_t ps = H5Dget_space(pos);
  hsize_t maxd[3];
  H5Sget_simple_extent_dims(ps, nullptr, maxd);
  EXPECT_EQ(chunk[0], maxd[0]);
  EXPECT_GE(maxd[0], 3u);
  EXPECT_EQ(chunk[1], 7u);
  EXPECT_EQ(chunk[2], 3u);
  H5Sclose(ps);
  EXPECT_EQ(H5Dget_storage_size(pos), maxd[0] * 7 * 3 * sizeof(double));
  H5Dclose(pos);
  H5F_info2_t fi;
  ASSERT_GE(H5Fget_info2(f, &fi), 0);
  EXPECT_EQ(fi.super.version, 0u);

  // species int32 [N], radius float64 [N]; phase int32.
  const hid_t sp = open_ds(f, "/particles/all/species");
  const hid_t st = H5Dget_type(sp);
  EXPECT_GT(H5Tequal(st, H5T_STD_I32LE), 0);
  H5Tclose(st);
  H5Dclose(sp);

  // parameters: int64, double, string attributes and the schema version.
  const hid_t pg = H5Gopen2(f, "/parameters", H5P_DEFAULT);
  auto type_class = [&](const char* name) {
    const hid_t a = H5Aopen(pg, name, H5P_DEFAULT);
    const hid_t t = H5Aget_type(a);
    const H5T_class_t c = H5Tget_class(t);
    const std::size_t size = H5Tget_size(t);
    H5Tclose(t);
    H5Aclose(a);
    return std::make_pair(c, size);
  };
  EXPECT_EQ(type_class("seed"), std::make_pair(H5T_INTEGER, std::size_t{8}));
  EXPECT_EQ(type_class("delta"), std::make_pair(H5T_FLOAT, std::size_t{8}));
  EXPECT_EQ(type_class("command_line").first, H5T_STRING);
  int schema = 0;
  const hid_t as = H5Aopen(pg, "jamlines_schema_version", H5P_DEFAULT);
  H5Aread(as, H5T_NATIVE_INT, &schema);
  H5Aclose(as);
  EXPECT_EQ(schema, 1);
  H5Gclose(pg);
  H5Fclose(f);
}

void set_schema_version(const std::string& path, int v) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  // Replaced rather than rewritten in place (H5Awrite on this attribute fails in 1.10.8
  // with "can't locate open attribute"; h5py's attrs.modify also re-creates it).
  const hid_t g = H5Gopen2(f, "/parameters", H5P_DEFAULT);
  ASSERT_GE(H5Adelete(g, "jamlines_schema_version"), 0);
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(g, "jamlines_schema_version", H5T_STD_I32LE, s, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(H5Awrite(a, H5T_NATIVE_INT, &v), 0);
  H5Aclose(a);
  H5Sclose(s);
  H5Gclose(g);
  H5Fclose(f);
}

TEST(H5mdSchema, RejectsUnknownVersionsWithClearMessage) {
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  write_run(path, make_run(2, 2), 1);
  for (const int v : {kH5mdSchemaVersion + 1, 0}) {
    set_schema_version(path, v);
    try {
      H5mdReader r(path);
      FAIL() << "version " << v << " accepted";
    } catch (const FormatError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(path), std::string::npos) << m;
      EXPECT_NE(m.find("schema version " + std::to_string(v)), std::string::npos) << m;
    }
  }
}

// ---- Other tools: h5py and MDAnalysis read what jamlines writes ----

/// Runs a command, returns (exit status, stdout).
std::pair<int, std::string> run(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, out};
  char buf[4096];
  while (const std::size_t got = std::fread(buf, 1, sizeof buf, p)) out.append(buf, got);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

/// Runs `script` with /usr/bin/python3 (written to a file: no shell quoting), stderr included.
std::pair<int, std::string> run_python(const TempDir& tmp, const std::string& script) {
  const std::string file = tmp.file("check.py");
  std::ofstream(file) << script;
  return run("/usr/bin/python3 " + file + " 2>&1");
}

bool python_has(const std::string& module) {
  if (!std::ifstream("/usr/bin/python3")) return false;
  return run("/usr/bin/python3 -c 'import " + module + "' >/dev/null 2>&1").first == 0;
}

TEST(H5mdInterop, H5pyReadsPositionsBoxAndParameters) {
  if (!python_has("h5py")) GTEST_SKIP() << "/usr/bin/python3 with h5py not available";
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const auto written = write_run(path, make_run(4, 3), 3);
  const std::string script =
      "import h5py\n"
      "f = h5py.File('" + path + "', 'r')\n"
      "x = f['particles/all/position/value'][2, 5, 1]\n"
      "L = f['particles/all/box/edges/value'][1]\n"
      "print(repr(float(x)), repr(float(L[1, 1])), int(f['parameters'].attrs['seed']),\n"
      "      f['parameters'].attrs['command_line'].split()[0], list(f['particles/all/species'][:]),\n"
      "      int(f['observables/phase/value'][2]), [b.decode() for b in f['particles/all/box'].attrs['boundary']])\n";
  const auto [status, out] = run_python(tmp, script);
  ASSERT_EQ(status, 0) << out;
  // repr() prints the shortest string that round-trips; compare as numbers.
  std::istringstream got(out);
  double x = 0, l = 0;
  got >> x >> l;
  EXPECT_EQ(x, written[2].position[5][1]) << out;
  EXPECT_EQ(l, written[1].box.edge(1)) << out;
  std::string rest;
  std::getline(got, rest);
  EXPECT_EQ(rest, " -42 jamlines-produce [0, 0, 0, 0, 1, 1, 1] 2 ['periodic', 'periodic', 'periodic']") << out;
}

TEST(H5mdInterop, MDAnalysisReadsPositionsAndBox) {
  if (!python_has("MDAnalysis")) GTEST_SKIP() << "/usr/bin/python3 with MDAnalysis (python3-mdanalysis) not available";
  TempDir tmp;
  const std::string path = tmp.file("run.h5");
  const auto written = write_run(path, make_run(4, 3), 3);
  const std::string script =
      "import warnings\n"
      "warnings.simplefilter('ignore')\n"
      "from MDAnalysis.coordinates.H5MD import H5MDReader\n"
      "r = H5MDReader('" + path + "', convert_units=False)\n"
      "ts = r[2]\n"
      "print('RESULT', r.n_frames, r.n_atoms, repr(float(ts.positions[5, 1])), *[repr(float(v)) for v in ts.dimensions])\n";
  const auto [status, out] = run_python(tmp, script);
  ASSERT_EQ(status, 0) << out;
  // Parse after the marker: Debian's MDAnalysis prints deprecation warnings on import.
  std::istringstream got(out.substr(std::min(out.size(), out.find("RESULT") + 6)));
  int frames = 0, atoms = 0;
  double x = 0;
  std::vector<double> dim(6);
  got >> frames >> atoms >> x >> dim[0] >> dim[1] >> dim[2] >> dim[3] >> dim[4] >> dim[5];
  EXPECT_EQ(frames, 3) << out;
  EXPECT_EQ(atoms, 7) << out;
  // MDAnalysis holds positions in float32.
  EXPECT_EQ(x, static_cast<double>(static_cast<float>(written[2].position[5][1]))) << out;
  for (int a = 0; a < 3; ++a)
    EXPECT_EQ(dim[static_cast<std::size_t>(a)], static_cast<double>(static_cast<float>(written[2].box.edge(a)))) << out;
  EXPECT_EQ(dim[3], 90.0) << out;
  EXPECT_EQ(dim[5], 90.0) << out;
}

}  // namespace
}  // namespace jamlines
