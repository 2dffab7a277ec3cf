// test_series: parallel series equals serial; frame ranges; series.tsv written and read back
// exactly (NA included) and its reader's errors; the same configuration read from a LAMMPS
// dump and a MercuryDPM .data file gives identical results.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "analysis/series.hpp"
#include "analysis/series_tsv.hpp"
#include "formats/error.hpp"
#include "formats/trajectory_reader.hpp"

namespace ja = jamlines::analysis;
namespace fs = std::filesystem;
using jamlines::Box;
using jamlines::FormatError;
using jamlines::Frame;
using jamlines::Phase;
using jamlines::RunInfo;
using jamlines::Species;
using jamlines::Vec3;

namespace {

class MemoryReader : public jamlines::TrajectoryReader {
 public:
  MemoryReader(RunInfo info, std::vector<Frame> frames) : info_(std::move(info)), frames_(std::move(frames)) {}
  const RunInfo& info() const override { return info_; }
  std::size_t frame_count() const override { return frames_.size(); }
  Frame read_frame(std::size_t k) override {
    if (k >= frames_.size()) throw std::out_of_range("frame out of range");
    ++reads;
    return frames_[k];
  }
  int reads = 0;

 private:
  RunInfo info_;
  std::vector<Frame> frames_;
};

/// A run of `frames` frames: random bidisperse positions (delta = 0.41) in a box that
/// shrinks frame by frame (phi from 0.45 to 0.95), velocities random.
MemoryReader make_run(std::size_t n, std::size_t frames, std::uint64_t seed = 42) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  RunInfo info;
  info.path = "memory-run";
  double vol = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool small = i % 3 != 0;
    info.radius.push_back(small ? 0.205 : 0.5);
    info.species.push_back(small ? Species::Small : Species::Large);
    vol += 4.0 / 3.0 * M_PI * std::pow(info.radius.back(), 3);
  }
  info.parameters.set("gamma_n", 0.0136);
  std::vector<Vec3> unit(n);
  for (auto& x : unit) x = {u(rng), u(rng), u(rng)};
  std::vector<Frame> out;
  for (std::size_t f = 0; f < frames; ++f) {
    const double phi = 0.45 + 0.5 * static_cast<double>(f) / static_cast<double>(std::max<std::size_t>(frames - 1, 1));
    Frame fr;
    fr.step = static_cast<std::int64_t>(100 * f);
    fr.time = 0.5 * static_cast<double>(f);
    fr.phase = f < frames / 2 ? Phase::Loading : Phase::Unloading;
    fr.box = Box::cubic(std::cbrt(vol / phi));
    for (const auto& x : unit) fr.position.push_back(fr.box.wrap({x[0] * fr.box.edge(0), x[1] * fr.box.edge(1), x[2] * fr.box.edge(2)}));
    for (std::size_t i = 0; i < n; ++i) fr.velocity.push_back({u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5});
    out.push_back(std::move(fr));
  }
  return MemoryReader(std::move(info), std::move(out));
}

/// Column name -> the SnapshotRow member it must hold (independent of the writer's order).
using Getter = std::function<std::optional<double>(const ja::SnapshotRow&)>;
std::vector<std::pair<std::string, Getter>> column_getters() {
  auto sz = [](std::size_t v) { return std::optional<double>(static_cast<double>(v)); };
  std::vector<std::pair<std::string, Getter>> g = {
      {"frame", [=](const auto& r) { return sz(r.frame); }},
      {"step", [](const auto& r) { return std::optional<double>(static_cast<double>(r.step)); }},
      {"time", [](const auto& r) { return std::optional<double>(r.time); }},
      {"phase", [](const auto& r) { return std::optional<double>(static_cast<double>(static_cast<int>(r.phase))); }},
      {"phi", [](const auto& r) { return std::optional<double>(r.q.phi); }},
      {"phi_tilde", [](const auto& r) { return std::optional<double>(r.q.phi_tilde); }},
      {"phi_tilde_L", [](const auto& r) { return r.q.phi_tilde_L; }},
      {"phi_tilde_S", [](const auto& r) { return r.q.phi_tilde_S; }},
      {"N_L", [=](const auto& r) { return sz(r.q.n_large); }},
      {"N_S", [=](const auto& r) { return sz(r.q.n_small); }},
      {"Ntilde_L", [=](const auto& r) { return sz(r.q.ntilde_large); }},
      {"Ntilde_S", [=](const auto& r) { return sz(r.q.ntilde_small); }},
      {"n_L", [](const auto& r) { return r.q.n_L; }},
      {"n_S", [](const auto& r) { return r.q.n_S; }},
      {"c_L", [](const auto& r) { return r.q.c_L; }},
      {"c_S", [](const auto& r) { return r.q.c_S; }},
      {"Z", [](const auto& r) { return r.q.Z; }},
      {"Z_tilde", [](const auto& r) { return r.q.Z_tilde; }},
      {"Z_tilde_LL", [](const auto& r) { return r.q.Z_tilde_LL; }},
      {"Z_tilde_LS", [](const auto& r) { return r.q.Z_tilde_LS; }},
      {"Z_tilde_SS", [](const auto& r) { return r.q.Z_tilde_SS; }},
      {"Z_tilde_SL", [](const auto& r) { return r.q.Z_tilde_SL; }},
      {"contacts_LL", [=](const auto& r) { return sz(r.q.contacts[0]); }},
      {"contacts_LS", [=](const auto& r) { return sz(r.q.contacts[1]); }},
      {"contacts_SS", [=](const auto& r) { return sz(r.q.contacts[2]); }},
      {"alpha_LL", [](const auto& r) { return r.q.alpha_mean[0]; }},
      {"alpha_LS", [](const auto& r) { return r.q.alpha_mean[1]; }},
      {"alpha_SS", [](const auto& r) { return r.q.alpha_mean[2]; }},
      {"alpha_max_LL", [](const auto& r) { return r.q.alpha_max[0]; }},
      {"alpha_max_LS", [](const auto& r) { return r.q.alpha_max[1]; }},
      {"alpha_max_SS", [](const auto& r) { return r.q.alpha_max[2]; }},
      {"P", [](const auto& r) { return std::optional<double>(r.q.P); }},
      {"P_LL", [](const auto& r) { return r.q.pressure_by_type[0]; }},
      {"P_LS", [](const auto& r) { return r.q.pressure_by_type[1]; }},
      {"P_SS", [](const auto& r) { return r.q.pressure_by_type[2]; }},
      {"P_L", [](const auto& r) { return r.q.P_L; }},
      {"P_S", [](const auto& r) { return r.q.P_S; }},
      {"E_kin", [](const auto& r) { return r.q.E_kin; }},
      {"E_pot", [](const auto& r) { return std::optional<double>(r.q.E_pot); }},
  };
  return g;
}

void expect_rows_identical(const std::vector<ja::SnapshotRow>& a, const std::vector<ja::SnapshotRow>& b,
                           bool compare_step_time = true) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t r = 0; r < a.size(); ++r)
    for (const auto& [name, get] : column_getters()) {
      if (!compare_step_time && (name == "step" || name == "time" || name == "phase")) continue;
      const auto x = get(a[r]), y = get(b[r]);
      ASSERT_EQ(x.has_value(), y.has_value()) << name << " row " << r;
      if (x) {
        EXPECT_EQ(*x, *y) << name << " row " << r;  // bitwise, not approximately
      }
    }
}

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("jamlines_test_series_" + std::to_string(::getpid()) + "_" + name)).string();
}

TEST(Series, ParallelEqualsSerialForAnyThreadsAndBatch) {
  MemoryReader run = make_run(400, 13);
  ja::SeriesOptions serial;
  serial.threads = 1;
  serial.batch = 1;
  serial.partials.damping = true;
  const auto ref = ja::compute_series(run, serial);
  ASSERT_EQ(ref.size(), 13u);
  EXPECT_GT(ref.back().q.contacts[0] + ref.back().q.contacts[1] + ref.back().q.contacts[2], 0u);
  for (const auto& [threads, batch] : std::vector<std::pair<int, std::size_t>>{{2, 3}, {3, 5}, {2, 0}, {4, 13}}) {
    ja::SeriesOptions par = serial;
    par.threads = threads;
    par.batch = batch;
    std::size_t calls = 0, last_done = 0;
    par.progress = [&](std::size_t done, std::size_t total) {
      ++calls;
      EXPECT_GT(done, last_done);
      EXPECT_EQ(total, 13u);
      last_done = done;
    };
    const auto rows = ja::compute_series(run, par);
    expect_rows_identical(ref, rows);
    for (std::size_t r = 0; r < rows.size(); ++r) EXPECT_EQ(*rows[r].q.P_damp, *ref[r].q.P_damp);
    EXPECT_EQ(last_done, 13u);
    EXPECT_GE(calls, 1u);
  }
}

TEST(Series, FrameRanges) {
  EXPECT_EQ(ja::FrameRange::parse("2:10:3").indices(20), (std::vector<std::size_t>{2, 5, 8}));
  EXPECT_EQ(ja::FrameRange::parse(":").indices(3), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_EQ(ja::FrameRange::parse("::2").indices(5), (std::vector<std::size_t>{0, 2, 4}));
  EXPECT_EQ(ja::FrameRange::parse("3:").indices(5), (std::vector<std::size_t>{3, 4}));
  EXPECT_EQ(ja::FrameRange::parse("1:100").indices(4), (std::vector<std::size_t>{1, 2, 3}));  // end clamped
  EXPECT_EQ(ja::FrameRange::parse("4").indices(9), (std::vector<std::size_t>{4}));
  for (const char* bad : {"a:3", "3:1", "::0", "1:2:3:4", "-1:", "", "1.5"})
    EXPECT_THROW(ja::FrameRange::parse(bad), std::invalid_argument) << bad;
  try {
    ja::FrameRange::parse("7:").indices(5);
    FAIL();
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("valid 0..4"), std::string::npos) << e.what();
  }
  MemoryReader run = make_run(100, 4);
  ja::SeriesOptions o;
  o.frames = ja::FrameRange::parse("9");
  try {
    ja::compute_series(run, o);
    FAIL();
  } catch (const FormatError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("memory-run"), std::string::npos) << m;
    EXPECT_NE(m.find("4 frame(s) (valid 0..3)"), std::string::npos) << m;
  }
  o.frames = ja::FrameRange::parse("1:4:2");
  run.reads = 0;
  const auto rows = ja::compute_series(run, o);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].frame, 1u);
  EXPECT_EQ(rows[1].frame, 3u);
  EXPECT_EQ(rows[1].step, 300);
  EXPECT_EQ(run.reads, 2);  // frames outside the range are not read
}

TEST(Series, IdenticalPositionsNameFileFrameAndParticles) {
  RunInfo info;
  info.path = "broken.h5";
  info.radius = {0.5, 0.5, 0.3};
  info.species = {Species::Large, Species::Large, Species::Small};
  std::vector<Frame> frames(6);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    frames[f].box = Box::cubic(5.0);
    frames[f].position = {{1, 1, 1}, {1.9, 1, 1}, {3, 3, 3}};
  }
  frames[4].position[2] = frames[4].position[0];
  MemoryReader run(info, frames);
  for (int threads : {1, 2}) {
    ja::SeriesOptions o;
    o.threads = threads;
    o.batch = 4;
    try {
      ja::compute_series(run, o);
      FAIL();
    } catch (const FormatError& e) {
      EXPECT_EQ(std::string(e.what()),
                "broken.h5: frame 4: particles 0 and 2 are at identical positions (distance 0): contact normal "
                "undefined");
    }
  }
}

TEST(SeriesTsv, RoundTripIsExactAndKeepsNA) {
  MemoryReader run = make_run(200, 5);
  auto rows = ja::compute_series(run, {});
  // Add rows with absent values: one species only, and zero contacts.
  RunInfo mono;
  mono.radius.assign(20, 0.5);
  mono.species.assign(20, Species::Large);
  std::vector<Frame> mf(1);
  mf[0].box = Box::cubic(20.0);
  for (int i = 0; i < 20; ++i) mf[0].position.push_back({1.0 + i * 0.9, 3.0, 3.0});  // a chain with overlaps
  mf[0].phase = Phase::Relaxation;
  MemoryReader mrun(mono, mf);
  auto more = ja::compute_series(mrun, {});
  rows.insert(rows.end(), more.begin(), more.end());
  mf[0].position.clear();
  for (int i = 0; i < 20; ++i) mf[0].position.push_back({1.0 + i * 0.95, 3.0 + (i % 2) * 5.0, 3.0});
  MemoryReader zrun(mono, mf);
  more = ja::compute_series(zrun, {});
  rows.insert(rows.end(), more.begin(), more.end());

  for (bool damping : {false, true}) {
    if (damping)
      for (auto& r : rows) r.q.P_damp = r.q.P * 0.25;
    const std::string path = temp_path(damping ? "damp.tsv" : "plain.tsv");
    {
      std::ofstream out(path);
      ja::write_series_tsv(out, rows, damping, {"source: memory"});
    }
    const ja::SeriesTable t = ja::read_series_tsv(path);
    std::vector<std::string> names;
    for (const auto& c : ja::series_columns(damping)) names.push_back(c.name);
    EXPECT_EQ(t.columns, names);
    ASSERT_EQ(t.size(), rows.size());
    EXPECT_EQ(t.path, path);
    bool saw_na = false;
    for (std::size_t r = 0; r < rows.size(); ++r) {
      for (const auto& [name, get] : column_getters()) {
        const auto want = get(rows[r]);
        const auto got = t.value(r, name);
        ASSERT_EQ(want.has_value(), got.has_value()) << name << " row " << r;
        if (want) {
          EXPECT_EQ(*want, *got) << name << " row " << r;
        }
        saw_na = saw_na || !want;
      }
      EXPECT_EQ(t.phase[r], jamlines::to_string(rows[r].phase));
      if (damping) {
        EXPECT_EQ(t.at(r, "P_damp"), rows[r].q.P * 0.25);
      }
    }
    EXPECT_TRUE(saw_na);
    EXPECT_TRUE(std::isnan(t.at(rows.size() - 1, "alpha_LL")));  // zero contacts
    EXPECT_TRUE(t.is_na(rows.size() - 1, "n_S"));                 // no small particles
    EXPECT_EQ(t.column("frame").size(), rows.size());
    EXPECT_NO_THROW(t.require({"phi", "n_L", "n_S", "P"}));
    EXPECT_THROW(t.require({"phi", "no_such"}), FormatError);
    EXPECT_THROW(t.at(0, "no_such"), std::out_of_range);
    EXPECT_THROW(t.at(rows.size(), "phi"), std::out_of_range);
    bool documented = false;
    for (const auto& c : t.comments) documented = documented || c.find("P_L = P_LL + P_LS/2") != std::string::npos;
    EXPECT_TRUE(documented);
    fs::remove(path);
  }
}

TEST(SeriesTsv, ReaderErrorsNameFileAndLine) {
  auto write = [](const std::string& name, const std::string& text) {
    const std::string p = temp_path(name);
    std::ofstream(p) << text;
    return p;
  };
  auto expect_error = [](const std::string& path, const std::string& part) {
    try {
      ja::read_series_tsv(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const FormatError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(path), std::string::npos) << m;
      EXPECT_NE(m.find(part), std::string::npos) << m;
    }
    fs::remove(path);
  };
  expect_error(write("fields.tsv", "# c\nframe\tphi\n0\t0.5\n1\t0.6\t7\n"), "line 4: expected 2 tab-separated fields, found 3");
  expect_error(write("number.tsv", "frame\tphi\n0\t0.5x\n"), "line 2: column 'phi': '0.5x' is neither a number nor NA");
  expect_error(write("nan.tsv", "frame\tphi\n0\tnan\n"), "line 2");
  expect_error(write("empty.tsv", "# only comments\n"), "no header row");
  expect_error(write("dup.tsv", "frame\tphi\tphi\n"), "duplicate column 'phi'");
  expect_error(temp_path("does_not_exist.tsv"), "cannot open");
  // CRLF line ends and trailing blank lines are fine; a header without rows is an empty table.
  const std::string ok = write("crlf.tsv", "frame\tphase\tphi\r\n0\tunloading\tNA\r\n1\tloading\t0.25\r\n\r\n");
  const auto t = ja::read_series_tsv(ok);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_TRUE(t.is_na(0, "phi"));
  EXPECT_EQ(t.at(1, "phi"), 0.25);
  EXPECT_EQ(t.phase[0], "unloading");
  EXPECT_EQ(t.at(0, "phase"), 4.0);
  fs::remove(ok);
}

/// The same configuration written as a LAMMPS dump and a MercuryDPM .data file (17 digits:
/// the doubles read back exactly) and read back through open_any.
void write_lammps(const std::string& path, const RunInfo& info, const std::vector<Frame>& frames) {
  std::ofstream out(path);
  out.precision(17);
  for (const auto& f : frames) {
    out << "ITEM: TIMESTEP\n" << f.step << "\nITEM: NUMBER OF ATOMS\n" << info.size() << "\nITEM: BOX BOUNDS pp pp pp\n";
    for (int a = 0; a < 3; ++a) out << 0.0 << " " << f.box.edge(a) << "\n";
    out << "ITEM: ATOMS id type radius x y z vx vy vz\n";
    for (std::size_t i = 0; i < info.size(); ++i)
      out << i + 1 << " " << (info.species[i] == Species::Large ? 1 : 2) << " " << info.radius[i] << " "
          << f.position[i][0] << " " << f.position[i][1] << " " << f.position[i][2] << " " << f.velocity[i][0] << " "
          << f.velocity[i][1] << " " << f.velocity[i][2] << "\n";
  }
}

void write_mercury(const std::string& path, const RunInfo& info, const std::vector<Frame>& frames) {
  std::ofstream out(path);
  out.precision(17);
  for (const auto& f : frames) {
    out << info.size() << " " << f.time << " 0 0 0 " << f.box.edge(0) << " " << f.box.edge(1) << " " << f.box.edge(2)
        << "\n";
    for (std::size_t i = 0; i < info.size(); ++i)
      out << f.position[i][0] << " " << f.position[i][1] << " " << f.position[i][2] << " " << f.velocity[i][0] << " "
          << f.velocity[i][1] << " " << f.velocity[i][2] << " " << info.radius[i] << " 0 0 0 0 0 0 0\n";
  }
}

TEST(Formats, LammpsDumpAndMercuryDataGiveIdenticalResults) {
  MemoryReader mem = make_run(300, 4, 7);
  std::vector<Frame> frames;
  for (std::size_t k = 0; k < mem.frame_count(); ++k) frames.push_back(mem.read_frame(k));
  const std::string dump = temp_path("same.dump"), data = temp_path("same.data");
  write_lammps(dump, mem.info(), frames);
  write_mercury(data, mem.info(), frames);
  ja::SeriesOptions o;
  o.partials.damping = true;
  o.partials.gamma_n = 0.0136;
  const auto ref = ja::compute_series(mem, o);
  for (const auto& path : {dump, data}) {
    auto reader = jamlines::open_any(path);
    EXPECT_EQ(reader->info().species, mem.info().species) << path;
    const auto rows = ja::compute_series(*reader, o);
    expect_rows_identical(ref, rows, false);
    for (std::size_t r = 0; r < rows.size(); ++r) EXPECT_EQ(*rows[r].q.P_damp, *ref[r].q.P_damp);
  }
  fs::remove(dump);
  fs::remove(data);
}

}  // namespace
