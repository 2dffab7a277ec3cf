// H5MD reader on what other writers produce (written here with the HDF5 C API: [3] and
// [3][3] edges, edges with their own step/time, float32, positions outside the box, no
// velocity, no species, another particle group name) and on bad input, which must give a
// FormatError naming the file (and the frame).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>

#include "formats/error.hpp"
#include "formats/h5md_reader.hpp"
#include "formats/h5md_writer.hpp"
#include "test_h5md_util.hpp"

namespace jamlines {
namespace {

using test::TempDir;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Minimal HDF5 writer for hand-made layouts (intermediate groups created on demand).
class Builder {
 public:
  explicit Builder(const std::string& path) : f_(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {
    lcpl_ = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl_, 1);
  }
  ~Builder() {
    H5Pclose(lcpl_);
    H5Fclose(f_);
  }
  Builder(const Builder&) = delete;
  Builder& operator=(const Builder&) = delete;

  void group(const std::string& p) { H5Gclose(H5Gcreate2(f_, p.c_str(), lcpl_, H5P_DEFAULT, H5P_DEFAULT)); }

  /// A dataset of `dims` (empty: scalar) stored as `file_type`, from doubles.
  void doubles(const std::string& p, const std::vector<hsize_t>& dims, const std::vector<double>& v,
               hid_t file_type = H5T_IEEE_F64LE) {
    write(p, dims, file_type, H5T_NATIVE_DOUBLE, v.data());
  }
  void ints(const std::string& p, const std::vector<hsize_t>& dims, const std::vector<std::int64_t>& v,
            hid_t file_type = H5T_STD_I64LE) {
    write(p, dims, file_type, H5T_NATIVE_INT64, v.data());
  }
  void attr_ints(const std::string& obj, const std::string& name, const std::vector<int>& v) {
    const hsize_t n = v.size();
    const hid_t s = v.size() == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
    const hid_t a = H5Acreate_by_name(f_, obj.c_str(), name.c_str(), H5T_STD_I32LE, s, H5P_DEFAULT, H5P_DEFAULT,
                                      H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT, v.data());
    H5Aclose(a);
    H5Sclose(s);
  }
  void attr_double(const std::string& obj, const std::string& name, double v) {
    const hid_t s = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate_by_name(f_, obj.c_str(), name.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT,
                                      H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    H5Sclose(s);
  }
  /// Fixed-length strings, as H5MD asks for box/boundary.
  void attr_strings(const std::string& obj, const std::string& name, const std::vector<std::string>& v) {
    std::size_t len = 1;
    for (const auto& s : v) len = std::max(len, s.size());
    std::vector<char> buf(len * v.size(), '\0');
    for (std::size_t i = 0; i < v.size(); ++i) v[i].copy(buf.data() + i * len, v[i].size());
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, len);
    const hsize_t n = v.size();
    const hid_t s = H5Screate_simple(1, &n, nullptr);
    const hid_t a = H5Acreate_by_name(f_, obj.c_str(), name.c_str(), t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, buf.data());
    H5Aclose(a);
    H5Sclose(s);
    H5Tclose(t);
  }
  void hard_link(const std::string& target, const std::string& name) {
    H5Lcreate_hard(f_, target.c_str(), f_, name.c_str(), lcpl_, H5P_DEFAULT);
  }
  void unlink(const std::string& name) { H5Ldelete(f_, name.c_str(), H5P_DEFAULT); }

 private:
  void write(const std::string& p, const std::vector<hsize_t>& dims, hid_t file_type, hid_t mem_type, const void* v) {
    const hid_t s = dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t d = H5Dcreate2(f_, p.c_str(), file_type, s, lcpl_, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(d);
    H5Sclose(s);
  }
  hid_t f_;
  hid_t lcpl_;
};

/// What a foreign H5MD file holds: T frames of N particles and how they are laid out.
struct Foreign {
  std::string group = "all";
  hid_t real = H5T_IEEE_F64LE;  ///< H5T_IEEE_F32LE for float32 files
  enum class Edges { Vector, Matrix, VectorPerFrame, MatrixPerFrame, VectorOwnSteps } edges = Edges::Vector;
  bool velocity = true, species = true, radius = true, fixed_interval_steps = false;
  std::vector<std::int64_t> steps{0, 10, 20, 30};
  std::vector<double> radii{0.5, 0.5, 0.2, 0.5, 0.2, 0.2};
  std::vector<std::int64_t> species_codes{0, 0, 1, 0, 1, 1};
  std::vector<std::string> boundary{"periodic", "periodic", "periodic"};
  /// Per frame k, particle i, axis a: a position that is outside [0, L) for some.
  static double position(std::size_t k, std::size_t i, std::size_t a) {
    return -3.0 + 0.37 * static_cast<double>(k) + 2.1 * static_cast<double>(i) + 1.3 * static_cast<double>(a) +
           1.0 / 3.0;
  }
  static double edge(std::size_t k, std::size_t a) { return 5.0 + static_cast<double>(a) + 0.5 * static_cast<double>(k); }
  std::size_t frames() const { return steps.size(); }
  std::size_t n() const { return radii.size(); }
};

void write_foreign(const std::string& path, const Foreign& spec) {
  Builder b(path);
  b.group("/h5md");
  b.attr_ints("/h5md", "version", {1, 1});
  const std::string g = "/particles/" + spec.group;
  const std::size_t t = spec.frames(), n = spec.n();
  std::vector<double> pos, vel;
  for (std::size_t k = 0; k < t; ++k)
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t a = 0; a < 3; ++a) {
        pos.push_back(Foreign::position(k, i, a));
        vel.push_back(0.01 * static_cast<double>(k + i + a));
      }
  std::vector<double> time;
  for (const auto s : spec.steps) time.push_back(0.25 * static_cast<double>(s));
  b.doubles(g + "/position/value", {t, n, 3}, pos, spec.real);
  if (spec.fixed_interval_steps) {
    b.ints(g + "/position/step", {}, {spec.steps[1] - spec.steps[0]});
    b.attr_ints(g + "/position/step", "offset", {static_cast<int>(spec.steps[0])});
    b.doubles(g + "/position/time", {}, {time[1] - time[0]});
    b.attr_double(g + "/position/time", "offset", time[0]);
  } else {
    b.ints(g + "/position/step", {t}, spec.steps, H5T_STD_I32LE);
    b.doubles(g + "/position/time", {t}, time, spec.real);
  }
  if (spec.velocity) {
    b.doubles(g + "/velocity/value", {t, n, 3}, vel, spec.real);
    b.hard_link(g + "/position/step", g + "/velocity/step");
    b.hard_link(g + "/position/time", g + "/velocity/time");
  }
  if (spec.species) b.ints(g + "/species", {spec.species_codes.size()}, spec.species_codes, H5T_STD_I32LE);
  if (spec.radius) b.doubles(g + "/radius", {n}, spec.radii, spec.real);
  b.group(g + "/box");
  b.attr_ints(g + "/box", "dimension", {3});
  b.attr_strings(g + "/box", "boundary", spec.boundary);
  using E = Foreign::Edges;
  auto edges_of = [&](std::size_t k, bool matrix) {
    std::vector<double> e;
    for (std::size_t a = 0; a < 3; ++a)
      if (matrix) {
        for (std::size_t c = 0; c < 3; ++c) e.push_back(a == c ? Foreign::edge(k, a) : 0.0);
      } else {
        e.push_back(Foreign::edge(k, a));
      }
    return e;
  };
  if (spec.edges == E::Vector) b.doubles(g + "/box/edges", {3}, edges_of(0, false), spec.real);
  if (spec.edges == E::Matrix) b.doubles(g + "/box/edges", {3, 3}, edges_of(0, true), spec.real);
  if (spec.edges == E::VectorPerFrame || spec.edges == E::MatrixPerFrame) {
    const bool m = spec.edges == E::MatrixPerFrame;
    std::vector<double> all;
    for (std::size_t k = 0; k < t; ++k)
      for (const double v : edges_of(k, m)) all.push_back(v);
    b.doubles(g + "/box/edges/value", m ? std::vector<hsize_t>{t, 3, 3} : std::vector<hsize_t>{t, 3}, all, spec.real);
    b.hard_link(g + "/position/step", g + "/box/edges/step");
    b.hard_link(g + "/position/time", g + "/box/edges/time");
  }
  if (spec.edges == E::VectorOwnSteps) {
    // The box is sampled at frames 0 and 2 only: frame 1 keeps frame 0's box, frame 3 frame 2's.
    std::vector<double> all = edges_of(0, false);
    for (const double v : edges_of(2, false)) all.push_back(v);
    b.doubles(g + "/box/edges/value", {2, 3}, all, spec.real);
    b.ints(g + "/box/edges/step", {2}, {spec.steps[0], spec.steps[2]});
    b.doubles(g + "/box/edges/time", {2}, {time[0], time[2]});
  }
}

/// The box a foreign frame k should read back with.
Box expected_box(const Foreign& spec, std::size_t k) {
  using E = Foreign::Edges;
  std::size_t kb = k;
  if (spec.edges == E::Vector || spec.edges == E::Matrix) kb = 0;
  if (spec.edges == E::VectorOwnSteps) kb = k < 2 ? 0 : 2;
  return Box({Foreign::edge(kb, 0), Foreign::edge(kb, 1), Foreign::edge(kb, 2)});
}

/// A stored number as the reader sees it (float32 files round every value).
double stored(double v, hid_t real) { return real == H5T_IEEE_F32LE ? static_cast<double>(static_cast<float>(v)) : v; }

void expect_reads_as_written(const std::string& path, const Foreign& spec) {
  H5mdReader r(path);
  ASSERT_EQ(r.frame_count(), spec.frames());
  ASSERT_EQ(r.info().size(), spec.n());
  EXPECT_EQ(r.particle_group(), spec.group);
  EXPECT_EQ(r.schema_version(), 0);
  for (std::size_t i = 0; i < spec.n(); ++i) {
    EXPECT_EQ(r.info().radius[i], stored(spec.radii[i], spec.real));
    EXPECT_EQ(r.info().species[i], spec.radii[i] == 0.5 ? Species::Large : Species::Small) << i;
  }
  for (std::size_t k = 0; k < spec.frames(); ++k) {
    SCOPED_TRACE("frame " + std::to_string(k));
    const Frame f = r.read_frame(k);
    EXPECT_EQ(f.step, spec.steps[k]);
    EXPECT_EQ(f.time, stored(0.25 * static_cast<double>(spec.steps[k]), spec.fixed_interval_steps ? H5T_IEEE_F64LE : spec.real));
    const Box box = expected_box(spec, k);  // edges are exact in float32 too
    EXPECT_EQ(f.box, box);
    ASSERT_EQ(f.position.size(), spec.n());
    for (std::size_t i = 0; i < spec.n(); ++i) {
      Vec3 raw{};
      for (std::size_t a = 0; a < 3; ++a) raw[a] = stored(Foreign::position(k, i, a), spec.real);
      const Vec3 want = box.wrap(raw);
      EXPECT_EQ(f.position[i], want) << "particle " << i;
      for (std::size_t a = 0; a < 3; ++a) {
        EXPECT_GE(f.position[i][a], 0.0);
        EXPECT_LT(f.position[i][a], box.edge(static_cast<int>(a)));
      }
    }
    if (spec.velocity) {
      ASSERT_EQ(f.velocity.size(), spec.n());
      EXPECT_EQ(f.velocity[2][1], stored(0.01 * static_cast<double>(k + 2 + 1), spec.real));
    } else {
      EXPECT_TRUE(f.velocity.empty());
    }
    EXPECT_EQ(f.phase, Phase::Unknown);
  }
}

struct ForeignCase {
  const char* name;
  std::function<void(Foreign&)> modify;
};

class H5mdForeign : public ::testing::TestWithParam<ForeignCase> {};

TEST_P(H5mdForeign, ReadsAsWritten) {
  TempDir tmp;
  const std::string path = tmp.file("foreign.h5");
  Foreign spec;
  GetParam().modify(spec);
  write_foreign(path, spec);
  expect_reads_as_written(path, spec);
}

using E = Foreign::Edges;
INSTANTIATE_TEST_SUITE_P(
    Layouts, H5mdForeign,
    ::testing::Values(
        ForeignCase{"vector_edges_float64", [](Foreign&) {}},
        ForeignCase{"float32_no_velocity_no_species",
                    [](Foreign& s) {
                      s.real = H5T_IEEE_F32LE;
                      s.velocity = false;
                      s.species = false;
                    }},
        ForeignCase{"matrix_edges", [](Foreign& s) { s.edges = E::Matrix; }},
        ForeignCase{"vector_edges_per_frame", [](Foreign& s) { s.edges = E::VectorPerFrame; }},
        ForeignCase{"matrix_edges_per_frame_float32",
                    [](Foreign& s) {
                      s.edges = E::MatrixPerFrame;
                      s.real = H5T_IEEE_F32LE;
                    }},
        ForeignCase{"edges_with_own_steps", [](Foreign& s) { s.edges = E::VectorOwnSteps; }},
        ForeignCase{"group_not_named_all",
                    [](Foreign& s) {
                      s.group = "atoms";
                      s.species = false;
                    }},
        ForeignCase{"fixed_interval_step_and_time",
                    [](Foreign& s) {
                      s.fixed_interval_steps = true;
                      s.steps = {100, 105, 110};
                    }},
        ForeignCase{"species_codes_not_jamlines", [](Foreign& s) { s.species_codes = {1, 1, 2, 1, 2, 2}; }}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(H5mdForeignDetails, Float32PositionsCarryTheirResolution) {
  TempDir tmp;
  Foreign spec;
  write_foreign(tmp.file("f64.h5"), spec);
  spec.real = H5T_IEEE_F32LE;
  write_foreign(tmp.file("f32.h5"), spec);
  EXPECT_EQ(H5mdReader(tmp.file("f64.h5")).read_frame(0).position_resolution, 0.0);
  // Frame 3: edges up to 8.5 and coordinates up to 11.5: float32 steps by 2^(3 - 23) there.
  EXPECT_EQ(H5mdReader(tmp.file("f32.h5")).read_frame(3).position_resolution, std::ldexp(1.0, -20));
}

TEST(H5mdForeignDetails, OneRadiusMeansAllLarge) {
  TempDir tmp;
  const std::string path = tmp.file("mono.h5");
  Foreign spec;
  spec.species = false;
  spec.radii.assign(6, 0.35);
  write_foreign(path, spec);
  H5mdReader r(path);
  EXPECT_EQ(r.info().count(Species::Large), 6u);
  EXPECT_EQ(r.info().size_ratio(), 1.0);
}

TEST(H5mdForeignDetails, RadiusFromSpeciesAndDelta) {
  TempDir tmp;
  const std::string path = tmp.file("noradius.h5");
  Foreign spec;
  spec.radius = false;
  write_foreign(path, spec);
  // Without a parameter to derive radii from: an error naming the file.
  try {
    H5mdReader r(path);
    FAIL() << "accepted a file without radius";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("radius"), std::string::npos) << e.what();
  }
  // With /parameters delta (jamlines' convention r_L = 1/2).
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t g = H5Gcreate2(f, "/parameters", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t s = H5Screate(H5S_SCALAR);
  const double delta = 0.4;
  const hid_t a = H5Acreate2(g, "delta", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &delta);
  H5Aclose(a);
  H5Sclose(s);
  H5Gclose(g);
  H5Fclose(f);
  H5mdReader r(path);
  EXPECT_EQ(r.info().radius, (std::vector<double>{0.5, 0.5, 0.2, 0.5, 0.2, 0.2}));
  EXPECT_EQ(r.info().parameters.get_double("delta"), 0.4);
  EXPECT_FALSE(r.warnings().empty());
}

TEST(H5mdForeignDetails, ObservablesShorterOrOtherwiseSampled) {
  TempDir tmp;
  const std::string path = tmp.file("obs.h5");
  Foreign spec;
  write_foreign(path, spec);
  {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    auto put = [&](const std::string& p, hid_t mtype, hid_t ftype, const void* v, hsize_t n) {
      const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
      H5Pset_create_intermediate_group(lcpl, 1);
      const hid_t s = H5Screate_simple(1, &n, nullptr);
      const hid_t d = H5Dcreate2(f, p.c_str(), ftype, s, lcpl, H5P_DEFAULT, H5P_DEFAULT);
      H5Dwrite(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
      H5Dclose(d);
      H5Sclose(s);
      H5Pclose(lcpl);
    };
    // "short": frames 0 and 1 only (a writer killed before the rest); "sparse": its own
    // steps, one of which (15) is no frame's.
    const double short_v[2] = {1.5, 2.5};
    const std::int64_t short_s[2] = {0, 10};
    const double short_t[2] = {0.0, 2.5};
    put("/observables/short/value", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, short_v, 2);
    put("/observables/short/step", H5T_NATIVE_INT64, H5T_STD_I64LE, short_s, 2);
    put("/observables/short/time", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, short_t, 2);
    const float sparse_v[2] = {7.0f, 8.0f};
    const std::int64_t sparse_s[2] = {15, 20};
    const double sparse_t[2] = {3.75, 5.0};
    put("/observables/sparse/value", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE, sparse_v, 2);
    put("/observables/sparse/step", H5T_NATIVE_INT64, H5T_STD_I64LE, sparse_s, 2);
    put("/observables/sparse/time", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, sparse_t, 2);
    H5Fclose(f);
  }
  H5mdReader r(path);
  ASSERT_EQ(r.frame_count(), 4u);
  EXPECT_EQ(r.read_frame(0).observables, (std::map<std::string, double>{{"short", 1.5}}));
  EXPECT_EQ(r.read_frame(1).observables, (std::map<std::string, double>{{"short", 2.5}}));
  EXPECT_EQ(r.read_frame(2).observables, (std::map<std::string, double>{{"sparse", 8.0}}));
  EXPECT_TRUE(r.read_frame(3).observables.empty());
  EXPECT_FALSE(r.has_trace());
  EXPECT_TRUE(r.read_trace().empty());
}

TEST(H5mdForeignDetails, PositionLongerThanStepCountsCompleteFramesOnly) {
  TempDir tmp;
  const std::string path = tmp.file("partial.h5");
  Foreign spec;
  write_foreign(path, spec);
  {
    // Replace position/step by one with 3 entries: the 4th frame is incomplete.
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Ldelete(f, "/particles/all/position/step", H5P_DEFAULT);
    const hsize_t n = 3;
    const std::int64_t steps[3] = {0, 10, 20};
    const hid_t s = H5Screate_simple(1, &n, nullptr);
    const hid_t d = H5Dcreate2(f, "/particles/all/position/step", H5T_STD_I64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, steps);
    H5Dclose(d);
    H5Sclose(s);
    H5Fclose(f);
  }
  H5mdReader r(path);
  EXPECT_EQ(r.frame_count(), 3u);
  ASSERT_FALSE(r.warnings().empty());
  EXPECT_NE(r.warnings().front().find("incomplete"), std::string::npos) << r.warnings().front();
}

// ---- Bad input: one FormatError naming the file (and frame) ----

struct BadCase {
  const char* name;
  std::function<void(const std::string& path)> make;
  const char* says;                 ///< a substring of the message
  std::optional<std::int64_t> frame;  ///< when the problem is in one frame
};

class H5mdBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(H5mdBadInput, FormatErrorNamesFileAndFrame) {
  TempDir tmp;
  const std::string path = tmp.file("bad.h5");
  GetParam().make(path);
  try {
    H5mdReader r(path);
    for (std::size_t k = 0; k < r.frame_count(); ++k) r.read_frame(k);
    FAIL() << "no error";
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(m.rfind(path, 0), 0u) << m;
    EXPECT_NE(m.find(GetParam().says), std::string::npos) << m;
    EXPECT_EQ(e.frame(), GetParam().frame) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << "one line: " << m;
  }
}

/// Writes a foreign file made from a modified specification.
std::function<void(const std::string&)> foreign_with(std::function<void(Foreign&)> modify) {
  return [modify](const std::string& path) {
    Foreign spec;
    modify(spec);
    write_foreign(path, spec);
  };
}

/// Replaces a dataset of an existing file.
void replace_doubles(const std::string& path, const std::string& name, const std::vector<hsize_t>& dims,
                     const std::vector<double>& v) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  H5Ldelete(f, name.c_str(), H5P_DEFAULT);
  const hid_t s = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(f, name.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  H5Sclose(s);
  H5Fclose(f);
}

void set_one(const std::string& path, const std::string& name, const std::vector<hsize_t>& start, double v) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  const hid_t fs = H5Dget_space(d);
  std::vector<hsize_t> count(start.size(), 1);
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  const hsize_t one = 1;
  const hid_t ms = H5Screate_simple(1, &one, nullptr);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, &v);
  H5Sclose(ms);
  H5Sclose(fs);
  H5Dclose(d);
  H5Fclose(f);
}

void text_file(const std::string& path, const std::string& content) { std::ofstream(path) << content; }

/// A jamlines file cut to `fraction` of its size (a copy interrupted mid-way).
void truncated_jamlines(const std::string& path, double fraction) {
  {
    H5mdWriter w(path, test::make_run(30, 30));
    for (std::size_t k = 0; k < 4; ++k) w.append(test::make_frame(k, 60));
  }
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, static_cast<std::uintmax_t>(static_cast<double>(size) * fraction));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, H5mdBadInput,
    ::testing::Values(
        BadCase{"not_hdf5", [](const std::string& p) { text_file(p, "ITEM: TIMESTEP\n0\n"); }, "not an HDF5 file", {}},
        BadCase{"empty_file", [](const std::string& p) { text_file(p, ""); }, "empty file", {}},
        BadCase{"directory", [](const std::string& p) { std::filesystem::create_directory(p); }, "directory", {}},
        BadCase{"missing_file", [](const std::string&) {}, "no such file", {}},
        BadCase{"hdf5_signature_then_garbage",
                [](const std::string& p) { text_file(p, std::string("\x89HDF\r\n\x1a\n", 8) + std::string(600, 'x')); },
                "an HDF5 signature but no valid superblock", {}},
        BadCase{"truncated_jamlines_file_half", [](const std::string& p) { truncated_jamlines(p, 0.5); },
                "truncated HDF5 file: it has", {}},
        BadCase{"truncated_jamlines_file_90pc", [](const std::string& p) { truncated_jamlines(p, 0.9); },
                "bytes, its superblock says", {}},
        BadCase{"position_far_outside_frame_1",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  set_one(p, "/particles/all/position/value", {1, 3, 0}, 1e300);
                },
                "particle 3: position (1e+300", 1},
        BadCase{"species_make_small_larger", foreign_with([](Foreign& s) { s.species_codes = {1, 1, 0, 1, 0, 0}; }),
                "species makes small particles larger than large ones", {}},
        BadCase{"no_particles",
                [](const std::string& p) {
                  Builder b(p);
                  b.group("/h5md");
                },
                "no /particles", {}},
        BadCase{"no_position",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
                  H5Ldelete(f, "/particles/all/position", H5P_DEFAULT);
                  H5Fclose(f);
                },
                "position", {}},
        BadCase{"position_not_an_element",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  replace_doubles(p, "/particles/all/position", {2, 6, 3}, std::vector<double>(36, 1.0));
                },
                "position", {}},
        BadCase{"position_without_step",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
                  H5Ldelete(f, "/particles/all/position/step", H5P_DEFAULT);
                  H5Ldelete(f, "/particles/all/velocity/step", H5P_DEFAULT);
                  H5Fclose(f);
                },
                "position/step is missing", {}},
        BadCase{"position_2d",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  replace_doubles(p, "/particles/all/position/value", {4, 6, 2}, std::vector<double>(48, 1.0));
                },
                "[T][N][3]", {}},
        BadCase{"radius_count_differs",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  replace_doubles(p, "/particles/all/radius", {5}, {0.5, 0.5, 0.2, 0.5, 0.2});
                },
                "radius has 5 particles but position has 6", {}},
        BadCase{"species_count_differs", foreign_with([](Foreign& s) { s.species_codes = {0, 0, 1, 0, 1, 1, 0}; }),
                "species has 7 particles but position has 6", {}},
        BadCase{"velocity_count_differs",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  replace_doubles(p, "/particles/all/velocity/value", {4, 5, 3}, std::vector<double>(60, 0.0));
                },
                "velocity/value must be [T][6][3]", {}},
        BadCase{"nan_position_frame_2",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  set_one(p, "/particles/all/position/value", {2, 4, 1}, kNaN);
                },
                "particle 4: position is not finite", 2},
        BadCase{"inf_position_frame_0",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  set_one(p, "/particles/all/position/value", {0, 0, 0}, -kInf);
                },
                "position is not finite", 0},
        BadCase{"nan_velocity_frame_3",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  set_one(p, "/particles/all/velocity/value", {3, 1, 2}, kNaN);
                },
                "velocity is not finite", 3},
        BadCase{"inf_box_frame_1",
                [](const std::string& p) {
                  write_foreign(p, [] {
                    Foreign s;
                    s.edges = E::MatrixPerFrame;
                    return s;
                  }());
                  set_one(p, "/particles/all/box/edges/value", {1, 2, 2}, kInf);
                },
                "box edge 2", 1},
        BadCase{"negative_static_box",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  replace_doubles(p, "/particles/all/box/edges", {3}, {5.0, -6.0, 7.0});
                },
                "box edge 1", {}},
        BadCase{"triclinic_box",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  replace_doubles(p, "/particles/all/box/edges", {3, 3}, {5, 0, 0, 1, 6, 0, 0, 0, 7});
                },
                "off-diagonal", {}},
        BadCase{"nan_radius",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  set_one(p, "/particles/all/radius", {3}, kNaN);
                },
                "particle 3: radius", {}},
        BadCase{"non_periodic_boundary",
                foreign_with([](Foreign& s) { s.boundary = {"periodic", "none", "periodic"}; }),
                "boundary of axis 1 is 'none'", {}},
        BadCase{"three_radii_without_species",
                foreign_with([](Foreign& s) {
                  s.species = false;
                  s.radii = {0.5, 0.5, 0.2, 0.5, 0.3, 0.2};
                }),
                "3 distinct radii", {}},
        BadCase{"species_codes_without_radius",
                foreign_with([](Foreign& s) {
                  s.radius = false;
                  s.species_codes = {0, 0, 2, 0, 2, 2};
                }),
                "species has code 2", {}},
        BadCase{"no_box",
                [](const std::string& p) {
                  write_foreign(p, Foreign{});
                  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
                  H5Ldelete(f, "/particles/all/box/edges", H5P_DEFAULT);
                  H5Fclose(f);
                },
                "box/edges", {}}),
    [](const auto& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace jamlines
