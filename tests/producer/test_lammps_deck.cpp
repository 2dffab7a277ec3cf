// lammps_deck: the files of a deck, the start as written (exact round trip), the dump steps
// against the producer's frames, and the refusal to overwrite (no LAMMPS needed: running the
// deck is tests/scripts/test_lammps_deck.py).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "producer/lammps_deck.hpp"
#include "producer/placement.hpp"
#include "producer/run.hpp"
#include "producer/run_setup.hpp"

using namespace jamlines::producer;
using jamlines::Box;
using jamlines::Phase;

namespace {

namespace fs = std::filesystem;

RunOptions short_run() {
  RunOptions o;
  o.scene = {500, 0.41, 0.3};
  o.protocol.time_scale = 0.05;
  o.dt_factor = 10.0;
  o.protocol.loading_fraction = 0.1;
  o.protocol.dphi = 0.002;
  return o;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::int64_t> steps_in(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::int64_t> v;
  for (std::int64_t k = 0; in >> k;) v.push_back(k);
  return v;
}

struct Deck : ::testing::Test {
  fs::path dir = fs::temp_directory_path() / ("jamlines-test-deck-" + std::to_string(::getpid()));
  jamlines::producer::Setup setup = make_setup(short_run());
  Particles start = Particles::of_scene(setup.scene);
  Box box;
  void SetUp() override {
    fs::remove_all(dir);
    Random rng(1);
    box = place_randomly(start, PlacementParams{setup.protocol.params().phi_ini, 0.1}, rng);
  }
  void TearDown() override { fs::remove_all(dir); }
};

}  // namespace

TEST_F(Deck, FrameStepsAreTheProducersFramesOfThePhase) {
  const Protocol& pr = setup.protocol;
  for (Phase ph : {Phase::Loading, Phase::Unloading}) {
    const auto steps = frame_steps(pr, ph);
    ASSERT_FALSE(steps.empty());
    EXPECT_GT(steps.front(), pr.begin(ph));
    EXPECT_EQ(steps.back(), pr.end(ph));  // the phase end is a frame
    std::int64_t frames = 0;
    for (std::int64_t k = pr.begin(ph) + 1; k <= pr.end(ph); ++k) frames += pr.writes_frame(k) ? 1 : 0;
    EXPECT_EQ(static_cast<std::int64_t>(steps.size()), frames);
  }
}

TEST_F(Deck, WritesTheDeckTheStartAndTheStepLists) {
  write_lammps_deck(dir.string(), setup, start, box, false);
  const std::string deck = slurp(dir / LammpsDeckFiles::deck);
  for (const char* s : {"pair_style      granular", "damping velocity", "fix             background all viscous",
                        "remap x", "read_data       start.data", "dump_modify     unloading every v_next_unloading"})
    EXPECT_NE(deck.find(s), std::string::npos) << s;
  EXPECT_NE(deck.find("What differs"), std::string::npos);  // the deck documents its differences

  const auto unloading = steps_in(dir / LammpsDeckFiles::unloading_steps);
  auto expected = frame_steps(setup.protocol, Phase::Unloading);
  expected.push_back(setup.protocol.total_steps() + 1);  // the sentinel after the last dump
  EXPECT_EQ(unloading, expected);

  // The start round-trips exactly: same ids, types, diameters and positions.
  std::ifstream data(dir / LammpsDeckFiles::data);
  std::string line;
  while (std::getline(data, line) && line.rfind("Atoms", 0) != 0) {}
  std::getline(data, line);  // blank
  for (std::size_t i = 0; i < start.size(); ++i) {
    std::int64_t id = 0;
    int type = 0;
    double d = 0, rho = 0, x = 0, y = 0, z = 0;
    ASSERT_TRUE(data >> id >> type >> d >> rho >> x >> y >> z) << "atom " << i;
    EXPECT_EQ(id, static_cast<std::int64_t>(i + 1));
    EXPECT_EQ(type, i < start.n_large ? 1 : 2);
    EXPECT_EQ(d, 2.0 * start.radius[i]);
    EXPECT_EQ(x, start.x[i]);
    EXPECT_EQ(y, start.y[i]);
    EXPECT_EQ(z, start.z[i]);
  }
}

TEST_F(Deck, RefusesToOverwriteADeckWithoutForce) {
  write_lammps_deck(dir.string(), setup, start, box, false);
  try {
    write_lammps_deck(dir.string(), setup, start, box, false);
    FAIL() << "an existing deck was overwritten";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--lammps-deck"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(write_lammps_deck(dir.string(), setup, start, box, true));
}

TEST(DeckOptions, OutputAndQuasistaticAreRefused) {
  RunOptions o = short_run();
  o.lammps_deck = "unused";
  o.output = "x.h5";
  EXPECT_THROW(write_deck(o), std::invalid_argument);
  o.output.clear();
  o.protocol_kind = ProtocolKind::Quasistatic;
  EXPECT_THROW(write_deck(o), std::invalid_argument);
}
