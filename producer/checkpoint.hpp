// checkpoint: exact binary save/restore of a run's state for --resume (bit-identical
// continuation), independent of the neighbour list.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "producer/particles.hpp"

namespace jamlines::producer {

/// A trace sample held in the checkpoint: the writer keeps, on reopen, only the samples up
/// to the last kept frame, so the ones after it are re-appended from here.
struct TraceSample {
  std::int64_t step = 0;
  double time = 0.0;
  std::map<std::string, double> values;
};

/// Everything a resumed run needs to continue exactly: the dynamical state (positions,
/// velocities and the forces of the last step, which carry the previous step's velocity
/// prediction), box scale and rate, step, the random generator, the output bookkeeping and
/// a fingerprint of the run's parameters (a resume with other parameters is refused).
struct Checkpoint {
  static constexpr std::uint32_t kVersion = 3;  // the file format's version
  std::string fingerprint;  ///< canonical text of the run's parameters
  std::int64_t step = 0;
  double scale = 1.0;  ///< box edges = scale * reference edges
  double rate = 0.0;   ///< L'/L at `step`, units of 1/t_u
  Vec3 ref_edges{0.0, 0.0, 0.0};
  std::string rng_state;
  std::uint64_t frames_written = 0;
  std::int64_t last_frame_step = -1;  ///< step of the last written frame (-1: none)
  std::vector<TraceSample> trace_since_frame;  ///< trace samples after last_frame_step
  double wall_seconds = 0.0;                   ///< run time so far (for the statistics)
  double energy_max = 0.0;                     ///< largest E_kin + E_pot seen (blow-up test)
  std::int64_t list_builds = 0;
  // Particle state, in the particles' own order; radii, masses and species are rebuilt
  // from the scene.
  std::vector<double> x, y, z, vx, vy, vz, fx, fy, fz;
  std::int64_t dynamics_steps = 0;  ///< the integrator's step count (Dynamics::steps())
};

/// Writes `path` atomically (a temporary file renamed over it), so a kill during the write
/// leaves the previous checkpoint intact. Throws std::runtime_error naming the file.
void save_checkpoint(const std::string& path, const Checkpoint& c);
/// Reads a checkpoint; throws std::runtime_error naming the file for a missing, truncated,
/// corrupted (checksum) or unknown-version file.
Checkpoint load_checkpoint(const std::string& path);

/// Copies the state of `p` into `c` and back.
void store_particles(const Particles& p, Checkpoint& c);
void load_particles(const Checkpoint& c, Particles& p);  ///< throws if the sizes differ

}  // namespace jamlines::producer
