// series: a run -> one row of snapshot quantities per frame; frames read serially (readers
// are not thread-safe) in batches and analysed in parallel with OpenMP, identical to serial.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "analysis/contact_network.hpp"
#include "analysis/partials.hpp"
#include "analysis/rattlers.hpp"
#include "formats/snapshot.hpp"
#include "formats/trajectory_reader.hpp"

namespace jamlines::analysis {

/// Which frames to analyse: Python-slice style [first, last) with a stride.
struct FrameRange {
  std::size_t first = 0;
  std::optional<std::size_t> last;  ///< exclusive; nullopt = to the end (clamped to the count)
  std::size_t stride = 1;
  /// Parses "A:B[:S]" (each part may be empty: ":" is every frame, "10:" from 10, "::5" every
  /// fifth) or a single "K". Throws std::invalid_argument naming the text.
  static FrameRange parse(const std::string& text);
  /// The frame indices in a file of `count` frames. Throws std::out_of_range naming the valid
  /// range when `first` >= count (and count > 0).
  std::vector<std::size_t> indices(std::size_t count) const;
};

/// Index of the frame whose step is `step`. Throws FormatError naming the file and the range
/// of steps it holds when no frame has that step, and naming the frames when several have it.
std::size_t find_frame_by_step(TrajectoryReader& reader, std::int64_t step);

/// Checks a frame index against the file: FormatError naming the file and the valid range.
void check_frame_index(const TrajectoryReader& reader, std::size_t frame);

/// One snapshot's analysis: contacts -> rattlers (k-core) -> partials, with buffers reused
/// from frame to frame. Not thread-safe: one object per thread.
class SnapshotAnalyzer {
 public:
  SnapshotAnalyzer(RattlerOptions rattlers = {}, PartialsOptions partials = {});
  /// Throws what the kernels throw (std::invalid_argument, CoincidentParticlesError).
  const SnapshotQuantities& analyze(const RunInfo& info, const Frame& frame);
  const ContactNetwork& network() const { return network_; }
  const Rattlers& rattlers() const { return rattlers_; }
  const Partials& partials() const { return partials_; }
  const SnapshotQuantities& quantities() const { return q_; }

 private:
  ContactNetwork network_;
  Rattlers rattlers_;
  Partials partials_;
  SnapshotQuantities q_;  // the partials' quantities and the bond order
};

/// One row of series.tsv.
struct SnapshotRow {
  std::size_t frame = 0;  ///< frame index in the file
  std::int64_t step = 0;
  double time = 0.0;
  Phase phase = Phase::Unknown;
  SnapshotQuantities q;
  double position_resolution = 0.0;  ///< Frame::position_resolution, units of 2 r_L (0 = exact)
};

struct SeriesOptions {
  RattlerOptions rattlers;
  /// kappa_n and gamma_n here are fallbacks: the run's parameters win (with_run_parameters).
  PartialsOptions partials;
  FrameRange frames;
  int threads = 0;         ///< OpenMP threads; 0 = OpenMP's default
  std::size_t batch = 0;   ///< frames read per batch; 0 = 8 per thread
  /// Called after each batch with (frames done, frames in total), from the calling thread.
  std::function<void(std::size_t, std::size_t)> progress;
};

/// Analyses the frames of `reader` selected by options.frames. Results do not depend on the
/// number of threads. Throws FormatError "file: frame K: problem" for a frame the kernels
/// reject (e.g. two particles at identical positions), what the reader throws for bad
/// data, std::out_of_range for a frame range outside the file.
std::vector<SnapshotRow> compute_series(TrajectoryReader& reader, const SeriesOptions& options);

}  // namespace jamlines::analysis
