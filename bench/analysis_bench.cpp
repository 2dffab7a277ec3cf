// analysis_bench: speed of the analysis core at N = 6000, delta = 0.73 and 0.15: contact
// search, k-core and partials per frame; frames/s of `jamlines series` on a 700-frame H5MD
// run and on a LAMMPS dump of the same configurations; the Python baseline
// (bench/python/series_baseline.py: scipy cKDTree + numpy) on the same frames, checked to
// agree to 1e-12, and the ratio. Driven by bench/analysis_bench.sh.
//
// Configurations (no producer needed): uniform random positions at phi_hi, relaxed crudely
// by steepest descent on the elastic energy (60 steps, each particle moved by at most a
// tenth of its radius per step), then 700 frames that follow the cosine protocol of docs/conventions.md §3
// 3 affinely, phi_hi -> phi_lo -> phi_hi ... (loading then unloading), with 1e-4 r noise
// and small random velocities. phi ranges: delta = 0.73: 0.60 .. 0.75;
// delta = 0.15: 0.70 .. 0.88 (X_S = 0.3 both).
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <thread>

#include "analysis/contact_network.hpp"
#include "analysis/partials.hpp"
#include "analysis/rattlers.hpp"
#include "analysis/series.hpp"
#include "analysis/series_tsv.hpp"
#include "formats/h5md_writer.hpp"

namespace ja = jamlines::analysis;
namespace fs = std::filesystem;
using jamlines::Box;
using jamlines::Frame;
using jamlines::RunInfo;
using jamlines::Species;
using jamlines::Vec3;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// CPU time of this thread: the kernel timings do not depend on other load on the machine.
double thread_cpu() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// CPU time (user + system) of every child process waited for so far.
double children_cpu() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Run {
  RunInfo info;
  std::vector<Frame> frames;
  double phi_lo = 0, phi_hi = 0;
};

Run make_run(std::size_t n, double delta, double x_s, double phi_lo, double phi_hi, std::size_t frames,
             std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  const double ratio = x_s / ((1.0 - x_s) * delta * delta * delta);  // N_S / N_L (docs/conventions.md §1)
  const auto n_large = static_cast<std::size_t>(std::llround(static_cast<double>(n) / (1.0 + ratio)));
  Run run;
  run.phi_lo = phi_lo;
  run.phi_hi = phi_hi;
  RunInfo& info = run.info;
  for (std::size_t i = 0; i < n; ++i) {
    const bool large = i < n_large;
    info.radius.push_back(large ? 0.5 : 0.5 * delta);
    info.species.push_back(large ? Species::Large : Species::Small);
  }
  info.parameters.set("n", static_cast<std::int64_t>(n));
  info.parameters.set("n_large", static_cast<std::int64_t>(n_large));
  info.parameters.set("n_small", static_cast<std::int64_t>(n - n_large));
  info.parameters.set("delta", delta);
  info.parameters.set("x_s", x_s);
  info.parameters.set("kappa_n", 1.0);
  info.parameters.set("gamma_n", 0.0136);
  const double vs = info.solid_volume();
  const double L_hi = std::cbrt(vs / phi_hi), L_lo = std::cbrt(vs / phi_lo);
  // Random placement at phi_hi, then steepest descent on sum alpha^2 / 2.
  Frame base;
  base.box = Box::cubic(L_hi);
  for (std::size_t i = 0; i < n; ++i) base.position.push_back({u(rng) * L_hi, u(rng) * L_hi, u(rng) * L_hi});
  ja::ContactNetwork net;
  std::vector<Vec3> force(n);
  for (int it = 0; it < 60; ++it) {
    net.compute(info, base);
    std::fill(force.begin(), force.end(), Vec3{0, 0, 0});
    for (const auto& c : net.contacts())
      for (std::size_t a = 0; a < 3; ++a) {
        force[c.i][a] += c.overlap * c.normal[a];
        force[c.j][a] -= c.overlap * c.normal[a];
      }
    for (std::size_t i = 0; i < n; ++i) {
      Vec3 d{0.5 * force[i][0], 0.5 * force[i][1], 0.5 * force[i][2]};
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const double cap = 0.1 * info.radius[i];
      if (len > cap)
        for (auto& x : d) x *= cap / len;
      base.position[i] = base.box.wrap({base.position[i][0] + d[0], base.position[i][1] + d[1], base.position[i][2] + d[2]});
    }
  }
  // Frames: the cosine protocol, positions following the box affinely, plus small noise.
  for (std::size_t f = 0; f < frames; ++f) {
    const double s = static_cast<double>(f) / static_cast<double>(std::max<std::size_t>(frames - 1, 1));
    const double L = L_hi + (L_lo - L_hi) / 2.0 * (1.0 - std::cos(2.0 * std::numbers::pi * s));  // hi -> lo -> hi
    Frame fr;
    fr.step = static_cast<std::int64_t>(1000 * f);
    fr.time = 0.1 * static_cast<double>(f);
    fr.phase = s < 0.5 ? jamlines::Phase::Unloading : jamlines::Phase::Loading;
    fr.box = Box::cubic(L);
    const double scale = L / L_hi;
    for (std::size_t i = 0; i < n; ++i) {
      const double e = 1e-4 * info.radius[i];
      fr.position.push_back(fr.box.wrap({base.position[i][0] * scale + e * g(rng), base.position[i][1] * scale + e * g(rng),
                                         base.position[i][2] * scale + e * g(rng)}));
      fr.velocity.push_back({1e-3 * g(rng), 1e-3 * g(rng), 1e-3 * g(rng)});
    }
    run.frames.push_back(std::move(fr));
  }
  return run;
}

void write_lammps(const std::string& path, const Run& run, std::size_t frames) {
  std::ofstream out(path);
  out.precision(17);
  for (std::size_t k = 0; k < std::min(frames, run.frames.size()); ++k) {
    const Frame& f = run.frames[k];
    out << "ITEM: TIMESTEP\n" << f.step << "\nITEM: NUMBER OF ATOMS\n" << run.info.size() << "\nITEM: BOX BOUNDS pp pp pp\n";
    for (int a = 0; a < 3; ++a) out << 0.0 << " " << f.box.edge(a) << "\n";
    out << "ITEM: ATOMS id type radius x y z vx vy vz\n";
    for (std::size_t i = 0; i < run.info.size(); ++i)
      out << i + 1 << " " << (run.info.species[i] == Species::Large ? 1 : 2) << " " << run.info.radius[i] << " "
          << f.position[i][0] << " " << f.position[i][1] << " " << f.position[i][2] << " " << f.velocity[i][0] << " "
          << f.velocity[i][1] << " " << f.velocity[i][2] << "\n";
  }
}

struct KernelTimes {
  double contacts = 0, kcore = 0, partials = 0;
  double contacts_per_frame = 0, rattler_fraction = 0;
};

KernelTimes time_kernels(const Run& run, std::size_t frames) {
  ja::ContactNetwork net;
  ja::Rattlers rat;
  ja::Partials par(ja::with_run_parameters({}, run.info));
  KernelTimes t;
  const std::size_t m = std::min(frames, run.frames.size());
  const std::size_t stride = std::max<std::size_t>(1, run.frames.size() / m);
  std::size_t done = 0;
  for (std::size_t k = 0; k < run.frames.size() && done < m; k += stride, ++done) {
    const Frame& f = run.frames[k];
    const double t0 = thread_cpu();
    net.compute(run.info, f);
    const double t1 = thread_cpu();
    rat.compute(net);
    const double t2 = thread_cpu();
    par.compute(run.info, f, net, rat);
    const double t3 = thread_cpu();
    t.contacts += t1 - t0;
    t.kcore += t2 - t1;
    t.partials += t3 - t2;
    t.contacts_per_frame += static_cast<double>(net.size());
    t.rattler_fraction += 1.0 - static_cast<double>(rat.non_rattler_count()) / static_cast<double>(run.info.size());
  }
  const auto d = static_cast<double>(done);
  t.contacts /= d;
  t.kcore /= d;
  t.partials /= d;
  t.contacts_per_frame /= d;
  t.rattler_fraction /= d;
  return t;
}

struct Timing {
  double wall = 0, cpu = 0;  ///< seconds
};

Timing run_command(const std::string& cmd) {
  const double c0 = children_cpu(), t0 = now();
  const int rc = std::system(cmd.c_str());
  Timing t{now() - t0, children_cpu() - c0};
  if (rc != 0) throw std::runtime_error("command failed (" + std::to_string(rc) + "): " + cmd);
  return t;
}

/// Load average over the last minute: other work on the machine inflates wall times.
double load_average() {
  double l = 0;
  std::ifstream("/proc/loadavg") >> l;
  return l;
}

/// Largest relative difference over the columns both tables have, for the first `rows` rows;
/// a value NA in one and not in the other counts as infinite.
double max_rel_diff(const ja::SeriesTable& a, const ja::SeriesTable& b, std::size_t rows, std::string* worst) {
  double m = 0.0;
  for (const auto& c : b.columns) {
    if (!a.has(c) || c == "phase") continue;
    for (std::size_t r = 0; r < rows; ++r) {
      const auto x = a.value(r, c), y = b.value(r, c);
      double d = 0.0;
      if (x.has_value() != y.has_value())
        d = INFINITY;
      else if (x)
        d = *x == *y ? 0.0 : std::abs(*x - *y) / std::max(std::abs(*x), std::abs(*y));
      if (d > m) {
        m = d;
        *worst = fmt::format("{} (row {})", c, r);
      }
    }
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"analysis_bench: speed of contacts, k-core, partials and `jamlines series`, against Python"};
  std::size_t n = 6000, frames = 700, dump_frames = 100, python_frames = 10, kernel_frames = 40;
  int threads = 2;
  std::string workdir = (fs::temp_directory_path() / "jamlines-analysis-bench").string();
  std::string jamlines = JAMLINES_BIN_DIR "/jamlines";
  std::string script = JAMLINES_SOURCE_DIR "/bench/python/series_baseline.py";
  std::string python = "/usr/bin/python3";
  std::vector<double> deltas = {0.73, 0.15};
  bool keep = false;
  app.add_option("--n", n, "particles");
  app.add_option("--frames", frames, "frames of the H5MD run");
  app.add_option("--dump-frames", dump_frames, "frames of the LAMMPS dump");
  app.add_option("--python-frames", python_frames, "frames the Python baseline analyses");
  app.add_option("--kernel-frames", kernel_frames, "frames for the per-kernel timings");
  app.add_option("--threads", threads, "threads for `jamlines series`");
  app.add_option("--delta", deltas, "size ratios");
  app.add_option("--workdir", workdir, "where the generated files go");
  app.add_option("--jamlines", jamlines, "the jamlines executable");
  app.add_option("--script", script, "series_baseline.py");
  app.add_option("--python", python, "Python with numpy, scipy, h5py");
  app.add_flag("--keep", keep, "keep the generated files");
  CLI11_PARSE(app, argc, argv);
  fs::create_directories(workdir);

  std::vector<std::string> report;
  bool all_agree = true;
  for (const double delta : deltas) {
    const bool tiny = delta < 0.3;
    const double phi_lo = tiny ? 0.70 : 0.60, phi_hi = tiny ? 0.88 : 0.75;
    fmt::print("== N = {}, delta = {}, X_S = 0.3, phi {} .. {}, {} frames\n", n, delta, phi_lo, phi_hi, frames);
    double t0 = now();
    const Run run = make_run(n, delta, 0.3, phi_lo, phi_hi, frames, 2024);
    fmt::print("generated in {:.1f} s (N_L = {}, N_S = {})\n", now() - t0, run.info.count(Species::Large),
               run.info.count(Species::Small));
    const std::string tag = fmt::format("d{:03.0f}", delta * 100);
    const std::string h5 = workdir + "/run_" + tag + ".h5", dump = workdir + "/run_" + tag + ".lammpstrj";
    t0 = now();
    {
      jamlines::H5mdWriterOptions wo;
      wo.overwrite = true;
      jamlines::H5mdWriter w(h5, run.info, wo);
      for (const auto& f : run.frames) w.append(f);
    }
    write_lammps(dump, run, dump_frames);
    fmt::print("wrote {} ({:.0f} MB) and {} in {:.1f} s\n", h5, static_cast<double>(fs::file_size(h5)) / 1e6, dump,
               now() - t0);

    const KernelTimes kt = time_kernels(run, kernel_frames);
    fmt::print("kernels, 1 thread, mean over {} frames ({:.0f} contacts/frame, {:.0f} % rattlers):\n", kernel_frames,
               kt.contacts_per_frame, 100 * kt.rattler_fraction);
    fmt::print("  contact search {:8.3f} ms   k-core {:8.3f} ms   partials {:8.3f} ms   total {:8.3f} ms\n",
               1e3 * kt.contacts, 1e3 * kt.kcore, 1e3 * kt.partials, 1e3 * (kt.contacts + kt.kcore + kt.partials));

    const std::string out1 = workdir + "/series_" + tag + "_t1.tsv", out2 = workdir + "/series_" + tag + ".tsv";
    const std::string outd = workdir + "/series_" + tag + "_dump.tsv";
    const double load = load_average();
    const Timing s1 = run_command(fmt::format("{} series {} -o {} --damping --threads 1 -q", jamlines, h5, out1));
    const Timing s2 =
        run_command(fmt::format("{} series {} -o {} --damping --threads {} -q", jamlines, h5, out2, threads));
    const Timing sd = run_command(fmt::format("{} series {} -o {} --damping --gamma-n 0.0136 --dt 0.001 --threads {} -q",
                                              jamlines, dump, outd, threads));
    const auto nf = static_cast<double>(frames), nd = static_cast<double>(dump_frames);
    fmt::print("jamlines series, H5MD, {} frames (load average {:.1f} on {} cores):\n", frames, load,
               std::thread::hardware_concurrency());
    fmt::print("  1 thread:  {:.2f} s wall ({:.0f} frames/s), {:.2f} ms CPU/frame\n", s1.wall, nf / s1.wall,
               1e3 * s1.cpu / nf);
    fmt::print("  {} threads: {:.2f} s wall ({:.0f} frames/s), {:.2f} ms CPU/frame\n", threads, s2.wall, nf / s2.wall,
               1e3 * s2.cpu / nf);
    fmt::print("jamlines series, LAMMPS dump, {} frames, {} threads: {:.2f} s wall ({:.0f} frames/s), {:.2f} ms "
               "CPU/frame\n",
               dump_frames, threads, sd.wall, nd / sd.wall, 1e3 * sd.cpu / nd);

    const std::string pyout = workdir + "/python_" + tag + ".tsv", pytime = workdir + "/python_" + tag + ".time";
    run_command(fmt::format("{} {} {} -o {} --frames 0:{} --damping --timing {}", python, script, h5, pyout,
                            python_frames, pytime));
    double py_wall = 0, py_cpu = 0;
    std::ifstream(pytime) >> py_wall >> py_cpu;

    const auto tj = ja::read_series_tsv(out2), t1 = ja::read_series_tsv(out1), tp = ja::read_series_tsv(pyout);
    const auto td = ja::read_series_tsv(outd);
    std::string worst;
    const double diff_py = max_rel_diff(tj, tp, std::min(python_frames, tp.size()), &worst);
    std::string worst_t, worst_d;
    const double diff_threads = max_rel_diff(tj, t1, tj.size(), &worst_t);
    // The dump holds the same doubles (17 digits): identical apart from time and phase.
    double diff_dump = 0.0;
    for (const auto& c : td.columns)
      if (c != "time" && c != "phase")
        for (std::size_t r = 0; r < td.size(); ++r) {
          const auto x = tj.value(r, c), y = td.value(r, c);
          if (x.has_value() != y.has_value() || (x && *x != *y)) {
            diff_dump = 1.0;
            worst_d = c;
          }
        }
    const bool agree = diff_py <= 1e-12 && diff_threads == 0.0 && diff_dump == 0.0;
    all_agree = all_agree && agree;
    const double j1_cpu = s1.cpu / nf, j1_wall = s1.wall / nf, j2_wall = s2.wall / nf;
    fmt::print("python baseline (cKDTree + numpy), {} frames: {:.1f} ms/frame wall, {:.1f} ms/frame CPU\n",
               python_frames, 1e3 * py_wall, 1e3 * py_cpu);
    fmt::print("agreement: python vs jamlines max rel. diff {:.2e}{} (limit 1e-12); 1 vs {} threads {}; dump vs "
               "H5MD {}\n",
               diff_py, worst.empty() ? "" : " at " + worst, threads, diff_threads == 0 ? "identical" : worst_t,
               diff_dump == 0 ? "identical" : "DIFFER at " + worst_d);
    fmt::print("ratio python / jamlines per frame: {:.0f}x CPU (1 thread each), {:.0f}x wall 1 thread, {:.0f}x wall "
               "{} threads\n\n",
               py_cpu / j1_cpu, py_wall / j1_wall, py_wall / j2_wall, threads);
    report.push_back(fmt::format(
        "| {:5} | {:6.0f} | {:6.2f} | {:6.3f} | {:6.3f} | {:6.2f} | {:5.2f} | {:5.2f} | {:6.0f} | {:6.0f} | {:6.1f} | "
        "{:4.0f}x | {:4.0f}x | {:8.1e} |",
        delta, kt.contacts_per_frame, 1e3 * kt.contacts, 1e3 * kt.kcore, 1e3 * kt.partials, 1e3 * j1_cpu, s1.wall,
        s2.wall, nf / s2.wall, nd / sd.wall, 1e3 * py_cpu, py_cpu / j1_cpu, py_wall / j2_wall, diff_py));
    if (!keep)
      for (const auto& p : {h5, dump, out1, out2, outd, pyout, pytime}) fs::remove(p);
  }
  fmt::print("N = {}, {} frames; kernel times are CPU ms per frame, 1 thread; load average now {:.1f}\n", n, frames,
             load_average());
  fmt::print("| delta | contacts | search ms | k-core ms | partials ms | series CPU ms/frame | series 1t s | series {}t s | "
             "frames/s H5MD {}t | frames/s dump {}t | python CPU ms/frame | py/jl CPU | py/jl wall {}t | max rel diff |\n",
             threads, threads, threads, threads);
  for (const auto& r : report) fmt::print("{}\n", r);
  fmt::print("{}\n", all_agree ? "all results agree" : "RESULTS DISAGREE");
  return all_agree ? 0 : 1;
}
