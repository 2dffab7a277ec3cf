// fire: FIRE energy minimisation (Bitzek et al., PRL 97, 170201 (2006)) with the FIRE 2.0
// refinements (Guenole et al., Comput. Mater. Sci. 175, 109584 (2020)): the quasi-static
// protocol's relaxation of each state to mechanical equilibrium.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "formats/box.hpp"
#include "producer/elastic_forces.hpp"
#include "producer/particles.hpp"

namespace jamlines::producer {

/// FIRE's constants. The minimiser moves fictitious unit masses (the minimum does not
/// depend on the masses; equal ones keep the stiffest mode, and so the stable step,
/// independent of delta). Times in units of sqrt(m_u / kappa_u) for unit masses.
struct FireOptions {
  /// Converged when max_i |F_i| <= force_tolerance * the RMS contact force
  /// (ElasticSums::rms_contact_force), or when the state is unjammed: no pair overlaps,
  /// or the energy per particle is below energy_floor.
  double force_tolerance = 1e-6;
  /// Units of kappa_u (2 r_L)^2 per particle: overlaps of ~1e-10 diameter. A state below
  /// jamming keeps such residual overlaps on floppy modes for a long time; any jammed state
  /// of the protocol's grid has E/N above ~1e-12 (overlaps ~1e-6 at phi - phi_J ~ 1e-6).
  double energy_floor = 1e-20;
  std::int64_t max_iterations = 1000000;  ///< per state; a state that does not converge is reported
  double dt_start = 0.05;  ///< first step
  /// Largest step: below 2 / omega_max for the stiffest mode; a particle with ~40 contacts
  /// (a large one among small ones at delta = 0.15) has omega_max^2 ~ 2 * 40 kappa_n.
  double dt_max = 0.15;
  double dt_min = 0.001;    ///< FIRE 2.0: the step is not cut below this
  int n_delay = 20;         ///< FIRE 2.0: steps of P > 0 before dt grows and alpha shrinks
  double f_inc = 1.1;       ///< dt growth after n_delay steps downhill
  double f_dec = 0.5;       ///< dt cut at an uphill step (P <= 0)
  double alpha_start = 0.25;  ///< velocity mixing, FIRE 2.0's value
  double f_alpha = 0.99;      ///< mixing decay while downhill
  /// Throws std::invalid_argument naming the flag (--force-tolerance, --max-iterations) or
  /// the constant for values outside their range.
  void validate() const;
};

struct FireResult {
  std::int64_t iterations = 0;  ///< force evaluations after the first
  bool converged = false;
  bool unjammed = false;        ///< converged with no overlap left, or below the energy floor
  bool interrupted = false;     ///< stopped by `stop` before converging
  ElasticSums sums;             ///< at the returned positions
  double max_force = 0.0;       ///< max_i |F_i|, units of kappa_u 2 r_L
  /// max_force / the RMS contact force (0 without contacts): what force_tolerance bounds.
  double force_ratio() const;
};

/// Minimises E = sum kappa_n alpha^2 / 2 over the positions of `p` at a fixed box, starting
/// at rest. Each iteration: FIRE 2.0's power test (P = F . v; P <= 0: half a step back,
/// v = 0, dt cut, mixing reset), then a semi-implicit Euler step v += dt F, the FIRE
/// mixing v = (1 - alpha) v + alpha |v| F / |F|, x += dt v. Returns at convergence, after
/// max_iterations, or when `stop` (checked every 1024 iterations; may be empty) says so.
/// The velocities of `p` are left at zero; its forces are those of the returned positions.
FireResult minimise_fire(Particles& p, const Box& box, ElasticForces& forces, const FireOptions& options,
                         const std::function<bool()>& stop = {});

}  // namespace jamlines::producer
