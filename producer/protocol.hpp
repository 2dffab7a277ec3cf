// protocol: the phases of docs/conventions.md §3 (paper Sec. II.C) as a box-scale schedule over steps,
// and which steps write a frame or a trace sample.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "formats/snapshot.hpp"
#include "producer/scene.hpp"

namespace jamlines::producer {

/// Protocol options as the user gives them. Times are in units of t_u before the
/// time_scale factor; volume fractions dimensionless.
struct ProtocolParams {
  double phi_ini = 0.3;  ///< random placement (paper: 0.3)
  /// Start/end of the cosine loading; NaN = the paper's default for delta: (0.60, 0.82) for
  /// delta >= 0.25 or a monodisperse scene, (0.70, 0.95) below (the paper's delta = 0.15).
  double phi0 = std::numeric_limits<double>::quiet_NaN();
  double phimax = std::numeric_limits<double>::quiet_NaN();
  /// Phase durations, units of t_u. The paper gives T ~ 12000 and not the others: these
  /// defaults are short next to T, as the paper's Fig. 2 shows them.
  double t_initial = 100.0;       ///< at phi_ini: random overlaps and velocities damp out
  double t_compression = 1000.0;  ///< phi_ini -> phi_0, smooth half cosine in L
  double t_relaxation = 1000.0;   ///< at phi_0
  double period = 12000.0;        ///< T of the cosine loading/unloading L(t) (paper eq. 1)
  /// The loading half of the cycle lasts loading_fraction x T/2, the unloading half T/2
  /// (each still a half cosine in L, eq. 1): the transitions are read on unloading, so a
  /// fast loading spends the time where the rate matters. 1: the paper's symmetric cycle.
  double loading_fraction = 1.0;
  double time_scale = 1.0;        ///< multiplies every duration above (and trace_interval)
  double dphi = 1e-3;             ///< frame spacing in phi on loading and unloading
  double trace_interval = 2.0;    ///< time between trace samples, units of t_u (scaled too)

  /// Throws std::invalid_argument naming the flag for out-of-range values: phi_ini
  /// outside (0, 1), phi0 or phimax outside (phi_ini, 1), phimax <= phi0, durations < 0
  /// (compression and period > 0), loading_fraction outside (0, 1], time_scale <= 0, dphi
  /// outside (0, phimax - phi0], trace_interval <= 0 (phi0, phimax: resolved for scene).
  void validate(const Scene& scene) const;
  /// phi0 and phimax resolved to the paper's defaults for scene where NaN.
  ProtocolParams resolved(const Scene& scene) const;
};

/// The schedule in steps for one dt. Phase p covers steps (begin(p), end(p)]; step 0 is
/// the random placement (Initial). L(step) = scale(step) * L_ini on every edge.
class Protocol {
 public:
  /// params valid (ProtocolParams::validate()); throws std::invalid_argument only for a
  /// schedule over 2^62 steps at this dt.
  Protocol(const ProtocolParams& params, const Scene& scene, double dt);

  const ProtocolParams& params() const { return p_; }  ///< with phi0, phimax resolved
  double dt() const { return dt_; }
  std::int64_t total_steps() const { return s_[5]; }
  /// First and last step of phase `ph` (Initial..Unloading): the phase ends at step end().
  std::int64_t begin(Phase ph) const { return s_[index(ph)]; }
  std::int64_t end(Phase ph) const { return s_[index(ph) + 1]; }
  /// The phase that step k completes (0 -> Initial).
  Phase phase_of(std::int64_t k) const;
  /// Box scale at step position k (fractional for mid-steps), relative to L_ini.
  double scale(double k) const;
  /// L'/L at step position k, units of 1/t_u.
  double rate(double k) const;
  double scale_of_phi(double phi) const;  ///< (phi_ini / phi)^(1/3)
  double phi_at(double k) const;          ///< phi_ini / scale^3
  std::int64_t trace_every() const { return trace_every_; }
  /// Loading/unloading frame targets: the k-th (k >= 1) phi of the loading branch is
  /// phi0 + k dphi, of the unloading branch phimax - k dphi; count excludes the end values.
  std::int64_t frame_targets() const { return targets_; }
  /// The largest affine strain of the box in one step on loading or unloading, max |L'/L| dt
  /// (dimensionless): how far apart neighbours are pushed per step, against overlaps of
  /// ~1e-4 diameter near jamming.
  double max_cycle_strain_per_step() const;
  /// Above this the dynamics cannot follow the box (run refused); above the warning value
  /// the results depend strongly on the rate (the file records a warning).
  static constexpr double kMaxStrainPerStep = 1e-3;
  static constexpr double kWarnStrainPerStep = 1e-4;
  /// Targets of the current branch reached at step k (0 outside loading/unloading).
  std::int64_t targets_reached(std::int64_t k) const;
  /// Whether step k writes a frame: a phase end, or a new phi target reached on loading or
  /// unloading. A pure function of k, so a resumed run needs no extra state for it.
  bool writes_frame(std::int64_t k) const;

 private:
  static std::size_t index(Phase ph);
  /// Position u in [0, 1] on the cosine cycle of eq. (1) at step k of loading/unloading,
  /// and du/dk.
  double cycle_position(double k) const;
  double cycle_speed(double k) const;
  ProtocolParams p_;
  double dt_;
  double scale0_ = 1.0, scalef_ = 1.0;  // scale at phi0 and phimax
  std::int64_t s_[6] = {0, 0, 0, 0, 0, 0};
  std::int64_t trace_every_ = 1;
  std::int64_t targets_ = 0;
};

/// The paper's (phi0, phimax) for a scene (see ProtocolParams).
void default_phi_range(const Scene& scene, double& phi0, double& phimax);

}  // namespace jamlines::producer
