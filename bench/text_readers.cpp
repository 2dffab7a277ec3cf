// text_readers: speed of the LAMMPS dump and MercuryDPM .data readers on a generated file
// (index pass, read_frame), against reading the same bytes and against parsing them with
// iostreams, all measured in one run and printed as ratios.
#include <fmt/core.h>
#include <stdlib.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "formats/lammps_dump.hpp"
#include "formats/mercury_data.hpp"
#include "formats/text_scan.hpp"

namespace {

using clk = std::chrono::steady_clock;
double ms_since(clk::time_point t0) { return std::chrono::duration<double, std::milli>(clk::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// A dump of `n` atoms per frame, written the way LAMMPS does with `dump_modify format float %.17g`,
/// atoms in a new random order every frame; and the same as a MercuryDPM .data file.
void write_files(const std::string& lammps, const std::string& mercury, int n, int frames) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 20.0), v(-1.0, 1.0);
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 1);
  std::FILE* f = std::fopen(lammps.c_str(), "w");
  std::FILE* m = std::fopen(mercury.c_str(), "w");
  for (int k = 0; k < frames; ++k) {
    std::shuffle(order.begin(), order.end(), rng);
    fmt::print(f,
               "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS pp pp pp\n0 20\n0 20\n0 20\n"
               "ITEM: ATOMS id type radius x y z vx vy vz\n",
               100 * k, n);
    fmt::print(m, "{} {} 0 0 0 20 20 20\n", n, 0.1 * k);
    for (std::size_t i = 0; i < order.size(); ++i) {
      const int id = order[i];
      fmt::print(f, "{} {} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", id, 1 + id % 2, id % 2 ? 0.5 : 0.2,
                 u(rng), u(rng), u(rng), v(rng), v(rng), v(rng));
      // MercuryDPM keeps one particle order: the radius goes with the line.
      fmt::print(m, "{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {} 0 0 0 0 0 0 0\n", u(rng), u(rng), u(rng), v(rng),
                 v(rng), v(rng), i % 2 ? 0.5 : 0.2);
    }
  }
  std::fclose(f);
  std::fclose(m);
}

/// The same numbers parsed with an istringstream: what the readers avoid.
double iostream_parse(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  double sum = 0.0;
  for (int i = 0; i < 9 && std::getline(in, line); ++i) {
  }
  double x = 0.0;
  while (in >> x) sum += x;
  return sum;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"speed of the text-dump readers (LAMMPS dump, MercuryDPM .data)"};
  int n = 6000, frames = 20;
  app.add_option("--atoms", n, "atoms per frame")->check(CLI::PositiveNumber);
  app.add_option("--frames", frames, "frames in the generated files")->check(CLI::Range(2, 100000));
  CLI11_PARSE(app, argc, argv);

  std::string tmpl = (std::filesystem::temp_directory_path() / "jamlines-bench-text-XXXXXX").string();
  if (mkdtemp(tmpl.data()) == nullptr) return 1;
  const std::string lammps = tmpl + "/bench.lammpstrj", mercury = tmpl + "/bench.data";
  write_files(lammps, mercury, n, frames);
  const double mb_l = static_cast<double>(std::filesystem::file_size(lammps)) / 1e6;
  const double mb_m = static_cast<double>(std::filesystem::file_size(mercury)) / 1e6;

  auto t0 = clk::now();
  jamlines::LammpsDumpReader lr(lammps);
  const double open_l = ms_since(t0);
  std::vector<double> read_l, raw, ios;
  double sink = 0.0;
  std::string bytes;
  // Frame boundaries, for the baselines: where each "ITEM: TIMESTEP" starts.
  std::vector<std::uint64_t> start;
  {
    std::string all;
    jamlines::text::read_range(lammps, 0, std::filesystem::file_size(lammps), all);
    for (std::size_t p = all.find("ITEM: TIMESTEP"); p != std::string::npos; p = all.find("ITEM: TIMESTEP", p + 1))
      start.push_back(p);
    start.push_back(all.size());
  }
  for (std::size_t k = 0; k < lr.frame_count(); ++k) {
    t0 = clk::now();
    sink += lr.read_frame(k).position[0][0];
    read_l.push_back(ms_since(t0));
    t0 = clk::now();
    jamlines::text::read_range(lammps, start[k], start[k + 1] - start[k], bytes);
    raw.push_back(ms_since(t0));
    t0 = clk::now();
    sink += iostream_parse(bytes);
    ios.push_back(ms_since(t0));
  }
  t0 = clk::now();
  jamlines::MercuryDataReader mr(mercury);
  const double open_m = ms_since(t0);
  std::vector<double> read_m;
  for (std::size_t k = 0; k < mr.frame_count(); ++k) {
    t0 = clk::now();
    sink += mr.read_frame(k).position[0][0];
    read_m.push_back(ms_since(t0));
  }
  std::filesystem::remove_all(tmpl);

  fmt::print("text readers, {} atoms x {} frames (numbers written with %.17g); medians over frames\n", n, frames);
  fmt::print("{:<44} {:>10}\n", "measure", "value");
  fmt::print("{:<44} {:>8.1f} ms  ({:.0f} MB/s, {:.1f} MB)\n", "LAMMPS open: index pass + frame 0", open_l, mb_l / open_l * 1e3, mb_l);
  fmt::print("{:<44} {:>8.2f} ms\n", "LAMMPS read_frame", median(read_l));
  fmt::print("{:<44} {:>8.2f} ms\n", "  reading the frame's bytes only", median(raw));
  fmt::print("{:<44} {:>8.2f} ms\n", "  parsing them with istringstream >> double", median(ios));
  fmt::print("{:<44} {:>8.1f} x\n", "  ratio read_frame / reading the bytes", median(read_l) / median(raw));
  fmt::print("{:<44} {:>8.1f} x\n", "  ratio istringstream / read_frame", median(ios) / median(read_l));
  fmt::print("{:<44} {:>8.1f} ms  ({:.0f} MB/s, {:.1f} MB)\n", "MercuryDPM open: index pass + frame 0", open_m, mb_m / open_m * 1e3, mb_m);
  fmt::print("{:<44} {:>8.2f} ms\n", "MercuryDPM read_frame (14 columns)", median(read_m));
  return sink == 12345.678 ? 2 : 0;  // keeps the reads from being optimised away
}
