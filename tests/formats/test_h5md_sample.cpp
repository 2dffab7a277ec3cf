// data/sample_small.h5: the generator of the H5MD sample (the particles and frames of
// data/sample.lammpstrj, written by H5mdWriter) and the check that the committed file
// still reads to exactly what it generates (schema version 1 stays readable).
// Regenerate: JAMLINES_REGENERATE_SAMPLES=1 build/bin/formats_test_h5md_sample
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>

#include "formats/h5md_reader.hpp"
#include "formats/h5md_writer.hpp"
#include "formats/lammps_dump.hpp"
#include "test_h5md_util.hpp"

namespace jamlines {
namespace {

const std::string kLammps = std::string(JAMLINES_DATA_DIR) + "/sample.lammpstrj";
const std::string kSample = std::string(JAMLINES_DATA_DIR) + "/sample_small.h5";

struct Sample {
  RunInfo info;
  std::vector<Frame> frames;
  std::vector<std::int64_t> trace_step;
  std::vector<double> trace_time;
  std::vector<std::map<std::string, double>> trace;
};

/// The sample's content: the LAMMPS sample's particles and frames, with the parameters
/// and observables jamlines' producer writes (density 1: m = 4/3 pi r^3), phase
/// "compression" (the box shrinks), and a trace sample at every frame.
Sample make_sample() {
  LammpsDumpReader dump(kLammps);
  Sample s;
  s.info = dump.info();
  s.info.format.clear();
  s.info.path.clear();
  const auto nl = static_cast<std::int64_t>(s.info.count(Species::Large));
  const auto ns = static_cast<std::int64_t>(s.info.count(Species::Small));
  Parameters p;
  p.set("n", nl + ns);
  p.set("n_large", nl);
  p.set("n_small", ns);
  p.set("delta", s.info.size_ratio());
  p.set("x_s", s.info.small_volume_concentration());
  p.set("dt", 0.005);
  p.set("source", std::string("data/sample.lammpstrj (LAMMPS 29 Sep 2021, data/sample.lammps.in)"));
  s.info.parameters = p;
  for (std::size_t k = 0; k < dump.frame_count(); ++k) {
    Frame f = dump.read_frame(k);
    f.phase = Phase::Compression;
    double ekin = 0.0;
    for (std::size_t i = 0; i < s.info.size(); ++i) {
      const double r = s.info.radius[i];
      const double m = 4.0 / 3.0 * std::numbers::pi * r * r * r;
      const Vec3& v = f.velocity[i];
      ekin += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    }
    f.observables = {{"volume_fraction", f.volume_fraction(s.info)}, {"kinetic_energy", ekin}};
    s.trace_step.push_back(f.step);
    s.trace_time.push_back(f.time);
    s.trace.push_back({{"phi", f.volume_fraction(s.info)}, {"E_kin", ekin}});
    s.frames.push_back(std::move(f));
  }
  return s;
}

void write_sample(const std::string& path, const Sample& s) {
  H5mdWriterOptions opt;
  opt.overwrite = true;
  opt.author = "jamlines test_h5md_sample";
  H5mdWriter w(path, s.info, opt);
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    w.append_trace(s.trace_step[k], s.trace_time[k], s.trace[k]);
    w.append(s.frames[k]);
  }
}

TEST(H5mdSample, CommittedFileReadsAsGenerated) {
  const Sample s = make_sample();
  ASSERT_EQ(s.frames.size(), 6u);
  if (std::getenv("JAMLINES_REGENERATE_SAMPLES") != nullptr) {
    write_sample(kSample, s);
    std::printf("wrote %s (%ju bytes)\n", kSample.c_str(), static_cast<std::uintmax_t>(std::filesystem::file_size(kSample)));
  }
  ASSERT_TRUE(std::filesystem::exists(kSample)) << kSample << " missing: run with JAMLINES_REGENERATE_SAMPLES=1";
  H5mdReader r(kSample);
  EXPECT_TRUE(r.warnings().empty());
  EXPECT_EQ(r.schema_version(), 1);
  EXPECT_EQ(r.info().species, s.info.species);
  EXPECT_EQ(r.info().radius, s.info.radius);
  EXPECT_EQ(r.info().parameters, s.info.parameters);
  ASSERT_EQ(r.frame_count(), s.frames.size());
  for (std::size_t k = 0; k < s.frames.size(); ++k) test::expect_same_frame(r.read_frame(k), s.frames[k], k);
  const auto trace = r.read_trace();
  ASSERT_EQ(trace.at("step").size(), s.frames.size());
  for (std::size_t k = 0; k < s.frames.size(); ++k) {
    EXPECT_EQ(trace.at("step")[k], static_cast<double>(s.trace_step[k]));
    EXPECT_EQ(trace.at("phi")[k], s.trace[k].at("phi"));
    EXPECT_EQ(trace.at("E_kin")[k], s.trace[k].at("E_kin"));
  }
  EXPECT_LT(std::filesystem::file_size(kSample), 200u * 1024u);  // data/README.md's limit
}

TEST(H5mdSample, SameFramesAsTheLammpsSample) {
  // Phi of the first and last frame as data/README.md states them for sample.lammpstrj.
  H5mdReader r(kSample);
  EXPECT_NEAR(r.read_frame(0).observables.at("volume_fraction"), 0.161200549, 1e-9);
  EXPECT_NEAR(r.read_frame(5).observables.at("volume_fraction"), 0.3148448222, 1e-10);
  EXPECT_EQ(r.info().count(Species::Large), 105u);
  EXPECT_EQ(r.info().count(Species::Small), 105u);
  EXPECT_EQ(r.read_frame(5).step, 2000);
}

}  // namespace
}  // namespace jamlines
