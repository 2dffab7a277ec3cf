// lammps_deck: the scene and protocol of a Setup as a LAMMPS input deck, so that
// the same start can be run by LAMMPS and its dumps read by `jamlines series`.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formats/box.hpp"
#include "producer/particles.hpp"
#include "producer/run_setup.hpp"

namespace jamlines::producer {

/// File names inside the deck directory (the deck reads and writes them relative to it:
/// run it from there, `cd DIR && lmp -in in.jamlines`).
struct LammpsDeckFiles {
  static constexpr const char* deck = "in.jamlines";
  static constexpr const char* data = "start.data";
  static constexpr const char* loading_steps = "loading.steps";
  static constexpr const char* unloading_steps = "unloading.steps";
  static constexpr const char* loading_dump = "loading.lammpstrj";
  static constexpr const char* unloading_dump = "unloading.lammpstrj";
};

/// The steps at which jamlines-produce writes a frame during phase `ph` (Protocol::writes_frame):
/// the deck dumps at the same steps, hence at the same phi.
std::vector<std::int64_t> frame_steps(const Protocol& pr, Phase ph);

/// Writes the deck, its data file (the placed particles `start` in box `box`, ids 1..N in
/// the particles' order, type 1 large, type 2 small) and the dump step lists into `dir`,
/// which is created if missing. Throws std::invalid_argument naming --lammps-deck when
/// `dir` already holds a deck and !overwrite, std::runtime_error when a file cannot be written.
void write_lammps_deck(const std::string& dir, const Setup& setup, const Particles& start, const Box& box,
                       bool overwrite);

}  // namespace jamlines::producer
