// series: `jamlines series FILE -o series.tsv`: one row of snapshot quantities per frame
// (columns documented in the file's '#' header), frames analysed in parallel.
#include <fmt/core.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>

#include "analysis/cli/output_file.hpp"
#include "analysis/cli/integer_flag.hpp"
#include "analysis/cli/read_flags.hpp"
#include "analysis/cli/subcommand.hpp"
#include "analysis/position_resolution.hpp"
#include "analysis/series.hpp"
#include "analysis/series_tsv.hpp"

namespace jamlines::cli {
namespace {

struct SeriesArgs {
  std::string file, output, frames = ":";
  int k = 4, threads = 0;
  bool damping = false, quiet = false;
  std::optional<double> kappa_n, gamma_n;
  ReadFlags read;
};

/// A progress line on stderr for runs that take longer than a second: rewritten in place on
/// a terminal, one line every 10 s otherwise.
class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet), tty_(::isatty(fileno(stderr)) != 0) {}
  void operator()(std::size_t done, std::size_t total) {
    if (quiet_) return;
    const double t = elapsed();
    if (done < total && t < 1.0) return;
    if (done < total && !tty_ && t - last_ < 10.0) return;
    if (done == total && !shown_) return;  // short run: the summary line is enough
    last_ = t;
    shown_ = true;
    fmt::print(stderr, "{}jamlines series: {}/{} frames ({:.0f} %), {:.1f} frames/s{}", tty_ ? "\r" : "", done, total,
               100.0 * static_cast<double>(done) / static_cast<double>(total), static_cast<double>(done) / t,
               tty_ ? "" : "\n");
  }
  void finish(std::size_t total, const std::string& out) {
    if (quiet_) return;
    const double t = elapsed();
    fmt::print(stderr, "{}jamlines series: {} frames in {:.2f} s ({:.1f} frames/s) -> {}\n", shown_ && tty_ ? "\n" : "",
               total, t, t > 0 ? static_cast<double>(total) / t : 0.0, out);
  }
  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  bool quiet_, tty_, shown_ = false;
  double last_ = 0.0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

std::function<int()> setup(CLI::App& sub) {
  auto a = std::make_shared<SeriesArgs>();
  sub.add_option("FILE", a->file, "trajectory: H5MD, LAMMPS dump or MercuryDPM .data")->required();
  sub.add_option("-o,--output", a->output, "series.tsv to write (atomically: temp file, then rename)")->required();
  sub.add_option("--frames", a->frames, "frames A:B[:S], Python slice style, B exclusive (default all)");
  sub.add_option("--k", a->k, "rattlers: particles with fewer than k contacts are removed recursively")
      ->default_val(4)
      ->check(integer_in(1, INT32_MAX));
  sub.add_flag("--damping", a->damping, "add the column P_damp, the dashpot part of the pressure");
  sub.add_option("--threads", a->threads, "OpenMP threads (0 or absent: OMP_NUM_THREADS, else all cores)")
      ->check(integer_in(0, 4096));
  sub.add_option("--kappa-n", a->kappa_n, "normal stiffness when the file does not store kappa_n (default 1)");
  sub.add_option("--gamma-n", a->gamma_n, "normal damping when the file does not store gamma_n (for --damping)");
  sub.add_flag("-q,--quiet", a->quiet, "no progress line");
  a->read.add_to(sub);
  return [a] {
    analysis::SeriesOptions o;
    o.rattlers.k = a->k;
    o.rattlers.validate();
    if (a->kappa_n) o.partials.kappa_n = *a->kappa_n;
    o.partials.gamma_n = a->gamma_n;
    o.partials.damping = a->damping;
    o.partials.validate();
    try {
      o.frames = analysis::FrameRange::parse(a->frames);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--frames: ") + e.what());
    }
    o.threads = a->threads;
    refuse_overwriting_input("-o", a->output, {a->file});
    auto reader = open_any(a->file, a->read.options());
    for (const auto& w : reader->warnings()) fmt::print(stderr, "jamlines series: warning: {}\n", w);
    Progress progress(a->quiet);
    o.progress = [&progress](std::size_t done, std::size_t total) { progress(done, total); };
    const auto rows = analysis::compute_series(*reader, o);
    const RunInfo& info = reader->info();
    const auto used = analysis::with_run_parameters(o.partials, info);
    std::vector<std::string> notes = {
        fmt::format("source: {} ({}), {} of {} frames, --frames {}", info.path, info.format, rows.size(),
                    reader->frame_count(), a->frames),
        fmt::format("particles: N = {}, N_L = {}, N_S = {}, delta = {}, X_S = {}", info.size(),
                    info.count(Species::Large), info.count(Species::Small), info.size_ratio(),
                    info.small_volume_concentration()),
        fmt::format("k-core k = {}; kappa_n = {} ({}); length unit 2 r_L = {} (file units)", a->k, used.kappa_n,
                    info.parameters.has("kappa_n") ? "from the file" : "from --kappa-n / default",
                    rows.empty() ? 1.0 : rows.front().q.length_unit)};
    if (a->damping) notes.push_back(fmt::format("gamma_n = {} (P_damp uses the frame's velocities)", *used.gamma_n));
    const auto resolution = analysis::check_resolution(rows);
    notes.push_back(analysis::resolution_note(resolution));
    if (resolution.too_coarse())
      fmt::print(stderr, "jamlines series: warning: {}\n", analysis::resolution_warning(resolution, rows));
    write_output("-o", a->output, {a->file},
                 [&](std::ostream& out) { analysis::write_series_tsv(out, rows, a->damping, notes); });
    progress.finish(rows.size(), a->output);
    return 0;
  };
}

const Registration reg{"series", "one row of snapshot quantities per frame of a run -> series.tsv", setup};

}  // namespace
}  // namespace jamlines::cli
