// quasistatic: the reference protocol of the limit of zero rate. The same phases and phi
// grid as the DEM protocol (protocol.hpp), each state reached by an affine step of the box
// and FIRE energy minimisation (fire.hpp) instead of dynamics.
#pragma once

#include <cstddef>
#include <vector>

#include "formats/snapshot.hpp"
#include "producer/fire.hpp"
#include "producer/protocol.hpp"

namespace jamlines::producer {

/// Options of the quasi-static protocol (--protocol quasistatic).
struct QuasistaticOptions {
  FireOptions fire;  ///< --force-tolerance, --max-iterations
  /// --refine-phi-j: where the unloading branch first finds an unjammed state, bisect in phi
  /// between it and the last jammed one down to this width (O'Hern et al., PRE 68, 011306
  /// (2003)), writing each jammed state found; 0: off. Dimensionless.
  double refine_phi_j = 0.0;
  /// The compression phi_ini -> phi_0 in affine steps of at most this much (unjammed
  /// states: each relaxes in a few hundred iterations).
  static constexpr double kCompressionStep = 0.01;
  void validate() const;  ///< throws std::invalid_argument naming the flag
};

/// One state of the protocol: where the box goes and whether the state is written.
struct QuasistaticState {
  Phase phase = Phase::Initial;
  double phi = 0.0;     ///< target volume fraction
  bool minimise = true;  ///< false only for the random placement itself (state 0)
  bool frame = true;     ///< written as a frame (every state also gives a trace sample)
};

/// The states in order: the placement (not minimised), its relaxation at phi_ini, the
/// compression to phi_0 in steps of at most kCompressionStep (a frame at its end), the
/// relaxation at phi_0, then the loading and unloading branches on the DEM protocol's
/// frame grid (phi_0 + k dphi up to phi_max, phi_max - k dphi down to phi_0), every one a
/// frame. `protocol` supplies phi_ini, phi_0, phi_max, dphi and the grid's count.
std::vector<QuasistaticState> quasistatic_states(const Protocol& protocol);

}  // namespace jamlines::producer
