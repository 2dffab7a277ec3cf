// run: the driver of one simulation through the whole protocol: writer, trace, progress
// line, checkpoints, signals and instability detection.
#pragma once

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "producer/contact_model.hpp"
#include "producer/placement.hpp"
#include "producer/protocol.hpp"
#include "producer/quasistatic.hpp"
#include "producer/scene.hpp"

namespace jamlines::producer {

struct Setup;  // run_setup.hpp

/// How the states between phi_0 and phi_max are reached: DEM dynamics at the protocol's
/// rate (the paper's), or the quasi-static limit (quasistatic.hpp).
enum class ProtocolKind { Dem, Quasistatic };
const char* to_string(ProtocolKind k);  ///< "dem", "quasistatic"

/// Every option of jamlines-produce, with the defaults of the paper (docs/conventions.md §1-§3).
struct RunOptions {
  ProtocolKind protocol_kind = ProtocolKind::Dem;  ///< --protocol
  QuasistaticOptions quasistatic;                  ///< with ProtocolKind::Quasistatic
  SceneParams scene;                 ///< --n, --delta, --xs
  ContactMaterial material;          ///< --kappa-n, --gamma-n, --clip-tensile
  /// Background damping, absolute, units of m_u / t_u; NaN = equal to gamma_n (paper).
  double gamma_b = std::numeric_limits<double>::quiet_NaN();
  double dt_factor = 50.0;           ///< dt = t_c(fastest pair type) / dt_factor
  ProtocolParams protocol;           ///< --phi-ini, --phi0, --phimax, durations, --dphi, ...
  double v_ini = 0.1;                ///< initial velocity scale, units of 2 r_L / t_u (placement.hpp)
  /// Verlet skin in units of the smallest diameter present (2 r_S, or 2 r_L without small ones).
  double skin = 0.6;
  /// Shell of the near list (near_list.hpp) in the same unit, below the skin; 0: none.
  /// Changes the speed only, never the result.
  double near_shell = 0.05;
  std::uint64_t seed = 1;
  std::string output;          ///< the H5MD file; its checkpoint is output + ".ckpt"
  /// Write a LAMMPS deck of the scene and protocol into this directory instead of simulating
  /// (lammps_deck.hpp); empty: simulate.
  std::string lammps_deck;
  bool force = false;          ///< overwrite an existing output
  bool resume = false;         ///< continue from output + ".ckpt"
  bool quiet = false;          ///< no progress line
  double checkpoint_interval = 300.0;  ///< wall-clock seconds between checkpoints
  double progress_interval = 2.0;      ///< wall-clock seconds between progress updates
  std::string command_line;            ///< recorded in /parameters
};

/// A run stopped because the dynamics became unstable; what() names the step and a remedy.
class InstabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A run stopped by SIGINT/SIGTERM after writing its checkpoint.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Checks every option (std::invalid_argument naming the flag), including that the output
/// exists only with --force or --resume, before any work.
void validate(const RunOptions& options);

/// Validates the options (validate()), then runs the protocol or resumes it; the
/// quasi-static one in run_quasistatic() (quasistatic_run.cpp). Throws std::invalid_argument for bad options,
/// InstabilityError, Interrupted, jamlines::FormatError or std::runtime_error for I/O.
void run(const RunOptions& options);

/// For --lammps-deck: validates the options as run() would (the DEM protocol only), places
/// the particles as run() does and writes the deck (lammps_deck.hpp) instead of simulating.
void write_deck(const RunOptions& options);

/// output + ".ckpt"
std::string checkpoint_path(const std::string& output);

/// run() for ProtocolKind::Quasistatic, with the Setup that validate() derived.
void run_quasistatic(const RunOptions& options, Setup setup);

}  // namespace jamlines::producer
