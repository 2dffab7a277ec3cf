// snapshot: the in-memory model of a run (RunInfo) and of one snapshot (Frame),
// the one model that the producer writes and every reader returns.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "formats/box.hpp"

namespace jamlines {

/// Species code as stored in /particles/all/species: 0 large, 1 small.
enum class Species : std::uint8_t { Large = 0, Small = 1 };

/// Protocol phase of a frame (docs/conventions.md §3), stored as int32 in /observables/phase.
/// Foreign dumps carry no phase: Unknown.
enum class Phase : std::int32_t {
  Unknown = -1,
  Initial = 0,      ///< random placement at phi_ini
  Compression = 1,  ///< isotropic compression phi_ini -> phi_0
  Relaxation = 2,   ///< constant phi_0
  Loading = 3,      ///< cosine compression phi_0 -> phi_max (first half period)
  Unloading = 4,    ///< cosine decompression phi_max -> phi_0 (second half period)
};
const char* to_string(Phase p);
/// Parses "unloading", "loading", ... (and the integer codes); nullopt when unknown.
std::optional<Phase> phase_from_string(const std::string& s);

/// One run parameter: integer, real or text. Stored as attributes of /parameters.
using ParamValue = std::variant<std::int64_t, double, std::string>;

/// Named run parameters (N, N_L, N_S, delta, X_S, kappa_n, gamma_n, gamma_b, dt, seed,
/// protocol values, version, command line). Ordered so that output is stable.
class Parameters {
 public:
  void set(const std::string& key, ParamValue v) { values_[key] = std::move(v); }
  bool has(const std::string& key) const { return values_.count(key) != 0; }
  /// Value as double (integers convert); nullopt if absent or text.
  std::optional<double> get_double(const std::string& key) const;
  std::optional<std::int64_t> get_int(const std::string& key) const;
  std::optional<std::string> get_string(const std::string& key) const;
  const std::map<std::string, ParamValue>& all() const { return values_; }
  friend bool operator==(const Parameters&, const Parameters&) = default;

 private:
  std::map<std::string, ParamValue> values_;
};

/// What does not change over a run: the particles' species and radii, and the run's parameters.
/// Lengths in units of the large diameter 2 r_L (jamlines' own files have r_L = 1/2;
/// a foreign dump keeps its own length unit, and analysis divides by 2 r_L where the
/// unit matters).
struct RunInfo {
  std::vector<Species> species;  ///< per particle, in particle order
  std::vector<double> radius;    ///< per particle, units of 2 r_L
  Parameters parameters;         ///< empty for foreign dumps without parameters
  std::string format;            ///< "h5md", "lammps-dump", "mercury-data"
  std::string path;              ///< file it was read from (empty in memory)

  std::size_t size() const { return radius.size(); }
  std::size_t count(Species s) const;
  /// Radius of each species; nullopt where the species is absent.
  std::optional<double> radius_of(Species s) const;
  /// Size ratio delta = r_S / r_L (1 when one species is absent).
  double size_ratio() const;
  /// Volume concentration of small particles X_S = N_S r_S^3 / (N_L r_L^3 + N_S r_S^3).
  double small_volume_concentration() const;
  /// Sum of particle volumes (4/3) pi r^3.
  double solid_volume() const;
};

/// One snapshot. Positions are wrapped into the box; velocities may be empty when the
/// source has none. Observables are named scalars (e.g. "volume_fraction",
/// "kinetic_energy", "potential_energy", "pressure"), dimensionless.
struct Frame {
  std::int64_t step = 0;
  double time = 0.0;  ///< dimensionless time (units of t_u, docs/conventions.md §1)
  Phase phase = Phase::Unknown;
  Box box;
  std::vector<Vec3> position;  ///< units of 2 r_L, wrapped into [0, L)
  std::vector<Vec3> velocity;  ///< units of 2 r_L / t_u; empty if absent
  std::map<std::string, double> observables;
  /// The step in which the source writes a coordinate, in the frame's length unit, as the
  /// reader estimates it (text dumps: from the digits written; float32 H5MD: its ulp at the
  /// largest coordinate); 0 = exact doubles (jamlines' own files).
  double position_resolution = 0.0;

  /// phi = solid volume / V.
  double volume_fraction(const RunInfo& info) const { return info.solid_volume() / box.volume(); }
};

}  // namespace jamlines
