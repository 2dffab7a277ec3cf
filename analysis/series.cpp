// series: frame ranges, the per-frame analyzer and the batched parallel loop over a run.
#include "analysis/series.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <exception>
#include <stdexcept>

#include "analysis/bond_order.hpp"
#include "formats/error.hpp"

namespace jamlines::analysis {

namespace {
std::optional<std::size_t> parse_index(const std::string& part, const std::string& text) {
  if (part.empty()) return std::nullopt;
  std::size_t v = 0;
  const auto res = std::from_chars(part.data(), part.data() + part.size(), v);
  if (res.ec != std::errc() || res.ptr != part.data() + part.size())
    throw std::invalid_argument("frame range '" + text + "': '" + part + "' is not a non-negative integer");
  return v;
}
}  // namespace

FrameRange FrameRange::parse(const std::string& text) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t colon = text.find(':', start);
    parts.push_back(text.substr(start, colon == std::string::npos ? std::string::npos : colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  if (parts.size() > 3) throw std::invalid_argument("frame range '" + text + "': expected A:B[:S]");
  FrameRange r;
  if (parts.size() == 1) {
    const auto k = parse_index(parts[0], text);
    if (!k) throw std::invalid_argument("frame range is empty");
    r.first = *k;
    r.last = *k + 1;
    return r;
  }
  r.first = parse_index(parts[0], text).value_or(0);
  r.last = parse_index(parts[1], text);
  if (parts.size() == 3) {
    r.stride = parse_index(parts[2], text).value_or(1);
    if (r.stride == 0) throw std::invalid_argument("frame range '" + text + "': stride must be >= 1");
  }
  if (r.last && *r.last < r.first)
    throw std::invalid_argument("frame range '" + text + "': end is before start");
  return r;
}

std::vector<std::size_t> FrameRange::indices(std::size_t count) const {
  if (stride == 0) throw std::invalid_argument("frame range: stride must be >= 1");
  if (first >= count && !(count == 0 && first == 0))
    throw std::out_of_range("frame " + std::to_string(first) + " out of range: the file has " +
                            std::to_string(count) + " frame(s)" +
                            (count ? " (valid 0.." + std::to_string(count - 1) + ")" : std::string()));
  const std::size_t end = std::min(last.value_or(count), count);
  std::vector<std::size_t> out;
  for (std::size_t k = first; k < end; k += stride) out.push_back(k);
  return out;
}

void check_frame_index(const TrajectoryReader& reader, std::size_t frame) {
  const std::size_t n = reader.frame_count();
  if (frame < n) return;
  throw FormatError(reader.info().path, "frame " + std::to_string(frame) + " out of range: the file has " +
                                            std::to_string(n) + " frame(s)" +
                                            (n ? " (valid 0.." + std::to_string(n - 1) + ")" : std::string()));
}

std::size_t find_frame_by_step(TrajectoryReader& reader, std::int64_t step) {
  const std::size_t n = reader.frame_count();
  std::int64_t lo = 0, hi = 0;
  std::vector<std::size_t> matches;
  for (std::size_t k = 0; k < n; ++k) {
    const std::int64_t s = reader.read_frame(k).step;
    if (s == step) matches.push_back(k);
    lo = k ? std::min(lo, s) : s;
    hi = k ? std::max(hi, s) : s;
  }
  if (matches.size() == 1) return matches.front();
  if (matches.size() > 1) {
    std::string frames;
    for (const std::size_t k : matches) frames += (frames.empty() ? "" : ", ") + std::to_string(k);
    throw FormatError(reader.info().path, "step " + std::to_string(step) + " is on " + std::to_string(matches.size()) +
                                              " frames (" + frames +
                                              "): the file repeats steps (dumps concatenated?); choose one with --frame");
  }
  throw FormatError(reader.info().path, "no frame with step " + std::to_string(step) +
                                            (n ? " (steps run from " + std::to_string(lo) + " to " +
                                                     std::to_string(hi) + " over " + std::to_string(n) + " frames)"
                                               : std::string(" (the file has no frames)")));
}

SnapshotAnalyzer::SnapshotAnalyzer(RattlerOptions rattlers, PartialsOptions partials)
    : rattlers_(rattlers), partials_(std::move(partials)) {}

const SnapshotQuantities& SnapshotAnalyzer::analyze(const RunInfo& info, const Frame& frame) {
  network_.compute(info, frame);
  rattlers_.compute(network_);
  partials_.compute(info, frame, network_, rattlers_);
  q_ = partials_.quantities();
  const BondOrder order = bond_order(network_, info.species, PairType::LL, Species::Large);
  q_.Q6_LL = order.Q_global;
  q_.crystal_L = order.crystal_fraction;
  return q_;
}

std::vector<SnapshotRow> compute_series(TrajectoryReader& reader, const SeriesOptions& options) {
  const RunInfo& info = reader.info();
  options.rattlers.validate();
  const PartialsOptions popts = with_run_parameters(options.partials, info);
  if (popts.damping && !popts.gamma_n)
    throw FormatError(info.path, "the damping pressure needs gamma_n, which the file does not store: give it (--gamma-n)");
  std::vector<std::size_t> frames;
  try {
    frames = options.frames.indices(reader.frame_count());
  } catch (const std::out_of_range& e) {
    throw FormatError(info.path, e.what());
  }
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const std::size_t batch = options.batch > 0 ? options.batch : 8 * static_cast<std::size_t>(threads);

  std::vector<SnapshotRow> rows(frames.size());
  std::vector<SnapshotAnalyzer> analyzers;
  analyzers.reserve(static_cast<std::size_t>(threads));
  for (int t = 0; t < threads; ++t) analyzers.emplace_back(options.rattlers, popts);
  // Two buffers: while the threads analyse batch b, one of them reads batch b + 1 (the
  // reader is not thread-safe, so only ever one thread reads, in frame order) and then joins
  // the analysis. Each frame is analysed by one thread alone: results do not depend on the
  // number of threads or on the schedule.
  const std::size_t slots = std::min(batch, frames.size());
  std::array<std::vector<Frame>, 2> buffer{std::vector<Frame>(slots), std::vector<Frame>(slots)};
  std::vector<std::exception_ptr> errors(slots);
  auto read_batch = [&](std::size_t b0, std::vector<Frame>& into) {
    const std::size_t b1 = std::min(frames.size(), b0 + batch);
    for (std::size_t k = b0; k < b1; ++k) into[k - b0] = reader.read_frame(frames[k]);
  };
  if (!frames.empty()) read_batch(0, buffer[0]);
  std::size_t cur = 0;
  for (std::size_t b0 = 0; b0 < frames.size(); b0 += batch) {
    const std::size_t b1 = std::min(frames.size(), b0 + batch);
    const std::size_t next = b1;  // first frame of the following batch
    std::exception_ptr read_error;
    const auto m = static_cast<std::ptrdiff_t>(b1 - b0);
    const std::vector<Frame>& now = buffer[cur];
#pragma omp parallel num_threads(threads)
    {
#pragma omp single nowait
      {
        if (next < frames.size()) {
          try {
            read_batch(next, buffer[1 - cur]);
          } catch (...) {
            read_error = std::current_exception();
          }
        }
      }
#pragma omp for schedule(dynamic, 1)
      for (std::ptrdiff_t k = 0; k < m; ++k) {
        const auto uk = static_cast<std::size_t>(k);
        try {
          SnapshotAnalyzer& an = analyzers[static_cast<std::size_t>(omp_get_thread_num())];
          const Frame& f = now[uk];
          SnapshotRow& row = rows[b0 + uk];
          row.frame = frames[b0 + uk];
          row.step = f.step;
          row.time = f.time;
          row.phase = f.phase;
          row.q = an.analyze(info, f);
          row.position_resolution = f.position_resolution / row.q.length_unit;
          errors[uk] = nullptr;
        } catch (...) {
          errors[uk] = std::current_exception();
        }
      }
    }
    // Report the first failing frame, whatever thread met it first; a read error of the
    // next batch comes after every frame of this one.
    for (std::size_t k = 0; k < static_cast<std::size_t>(m); ++k) {
      if (!errors[k]) continue;
      try {
        std::rethrow_exception(errors[k]);
      } catch (const FormatError&) {
        throw;
      } catch (const std::exception& e) {
        throw FormatError(info.path, e.what(), static_cast<std::int64_t>(frames[b0 + k]));
      }
    }
    if (read_error) std::rethrow_exception(read_error);
    if (options.progress) options.progress(b1, frames.size());
    cur = 1 - cur;
  }
  return rows;
}

}  // namespace jamlines::analysis
