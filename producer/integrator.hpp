// integrator: velocity Verlet with a second-order velocity prediction for the dissipative
// forces, background damping relative to the affine flow, and affine box motion.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "formats/box.hpp"
#include "producer/contact_model.hpp"
#include "producer/near_list.hpp"
#include "producer/neighbor_list.hpp"
#include "producer/pair_forces.hpp"
#include "producer/particles.hpp"

namespace jamlines::producer {

struct DynamicsParams {
  ContactModel::Params contact;  ///< includes dt (units of t_u)
  double gamma_b = 0.0136;       ///< background damping, absolute, units of m_u / t_u
  double skin = 0.045;           ///< Verlet skin, units of 2 r_L
  /// Shell of the near list (near_list.hpp), units of 2 r_L; 0: none (the pair loop tests
  /// every pair of the Verlet list in every step). Must be below the skin.
  double near_shell = 0.0;
};

/// What one step saw, for the instability test and the statistics.
struct StepReport {
  double max_step_displacement = 0.0;  ///< largest |dt v| of the step, units of 2 r_L (NaN if any non-finite)
  bool rebuilt = false;                ///< the neighbour list was rebuilt in this step
};

/// Equations integrated (x: position, v: velocity relative to the affine flow, e(t) = L'/L):
///   dx/dt = v + e(t) x,     m dv/dt = F_contact(x, v) - gamma_b v.
/// Positions follow the box affinely (LAMMPS "fix deform remap x"); the p-SLLOD term -m e v
/// is left out: at the protocol's e ~ 1e-5 it is below 1e-3 of the background damping.
///
/// One step of dt (velocity Verlet, kick-drift-kick):
///   v'  = v(t) + dt/2 a(t)
///   x(t+dt) = s x(t) + s2 dt v',  s = L(t+dt)/L(t), s2 = L(t+dt)/L(t+dt/2)
///     (Strang splitting of the drift and the exactly solved affine flow: second order)
///   v~ = v' + dt/2 a(t)  (= v(t) + dt a(t) = v(t+dt) + O(dt^2): the prediction for the
///     velocity-dependent forces, so that the dashpot and the background damping are
///     evaluated with an O(dt^2) error and the scheme stays second order; LAMMPS and most
///     DEM codes use v', which is O(dt) off and makes the dissipation first order)
///   a(t+dt) = [F_contact(x(t+dt), v~) - gamma_b v~] / m
///   v(t+dt) = v' + dt/2 a(t+dt)
/// Without damping this is the symplectic velocity Verlet (energy error O(dt^2), bounded).
///
/// One thread: a sweep scales by running its points in parallel, one per core.
class Dynamics {
 public:
  /// Takes the particles (positions in [0, L) of `box`, velocities, no forces needed),
  /// builds the neighbour list and evaluates the forces with v~ = v.
  Dynamics(Particles particles, const Box& box, const DynamicsParams& params);

  /// Advances by dt while the box edges go from scale() * ref_edges to scale_new *
  /// ref_edges; scale_mid is the scale at t + dt/2 and rate_new = L'/L at t + dt.
  /// With `observe`, also the trace sums of the new state (last_sums(), last_kinetic_energy()).
  StepReport step(double scale_new, double scale_mid, double rate_new, bool observe = false);
  /// A step at a fixed box.
  StepReport step() { return step(scale_, scale_, 0.0); }
  /// The box of one step: edges scale_new * ref_edges() at t + dt and scale_mid * ref_edges()
  /// at t + dt/2; rate_new = L'/L at t + dt (units of 1 / t_u).
  struct StepBox {
    double scale_new, scale_mid, rate_new;
  };
  /// The steps of boxes[0 .. count), as many calls of step() would make them (the same
  /// bits), with the trace sums of the last one when observe_last. Stops early after a
  /// step whose state is not finite (last.max_step_displacement NaN) or in which a particle
  /// moved by more than stop_displacement (units of 2 r_L); returns the steps made, `last`
  /// reporting the last of them.
  std::size_t advance(const StepBox* boxes, std::size_t count, bool observe_last, double stop_displacement,
                      StepReport& last);
  /// Sums over the touching pairs of the last observed step's force evaluation (the
  /// dashpot part with the predicted velocities v~), and its sum m v^2 / 2.
  const ContactSums& last_sums() const { return sums_; }
  double last_kinetic_energy() const { return ekin_; }
  /// Replaces the whole dynamical state (checkpoint restore): positions, velocities and
  /// forces exactly as saved, the box scale and rate, and the step count. Rebuilds the
  /// neighbour list; the forces are not recomputed (they depend on the previous step's
  /// prediction).
  void restore(const Particles& state, double scale, double rate, std::int64_t steps = 0);

  /// A near list is built only when it would last at least this many steps at the current
  /// step's largest drift (near_list.hpp; the pair loop falls back to the Verlet list).
  static constexpr double kNearMinSteps = 4.0;
  /// The shell of a near-list build: the nominal one (DynamicsParams::near_shell), or
  /// kNearShellSlack times what lasts kNearMinSteps steps when that is wider, if below
  /// kNearMaxShell of the skin (else no near list in that step; a nominal shell wider than
  /// that is always built).
  static constexpr double kNearShellSlack = 1.0;
  static constexpr double kNearMaxShell = 0.5;
  /// The particles, in the order given to the constructor, which list() indexes.
  const Particles& particles() const { return p_; }
  std::int64_t steps() const { return steps_; }
  const Box& box() const { return box_; }
  const Vec3& ref_edges() const { return ref_edges_; }
  double scale() const { return scale_; }
  double rate() const { return rate_; }
  const NeighborList& list() const { return list_; }
  /// The pair loop's records of the last force evaluation: the particles' (x, y, z, r)
  /// and (v~, 0). For tests.
  const Packed4Array& position_records() const { return pos4_; }
  const Packed4Array& velocity_records() const { return vel4_; }
  /// The near list of the last force evaluation (null without one, or before the first
  /// step), and its builds (0 without one).
  const NearList* near_list() const { return near_ && !near_stale_ ? &*near_ : nullptr; }
  std::int64_t near_builds() const { return near_ ? near_->builds() : 0; }
  const DynamicsParams& params() const { return prm_; }
  double dt() const { return prm_.contact.dt; }

 private:
  /// The drift's maxima over the particles (squares, units of (2 r_L)^2): the
  /// displacement since the Verlet list's build (u2) or the near list's (n2), one step's
  /// drift (d2), the predicted velocity (p2); and a sum only to catch NaN or inf.
  struct StepMaxima {
    double u2 = 0.0, d2 = 0.0, p2 = 0.0, n2 = 0.0, probe = 0.0;
  };
  /// What a step does after its drift, decided from the maxima over all particles.
  struct StepPlan {
    StepMaxima maxima;
    bool bad = false;           ///< non-finite state: the step stops
    bool exact_needed = false;  ///< the Verlet test's bound failed: plan again with the exact maximum
    bool rebuild = false;       ///< rebuild the Verlet list
    bool near_stale = false;    ///< the near list is stale after this step's tests
    bool build_near = false;    ///< rebuild the near list, with shell near_shell (units of 2 r_L)
    bool uses_near = false;     ///< the pair loop runs over the near list
    double margin = 0.0;        ///< touch margin of this step's forces, units of 2 r_L
    double near_shell = 0.0;
  };
  /// The near list's state that a plan reads: stale before the step, the box edges of its
  /// last build, its verlet_offset().
  struct NearState {
    bool stale;
    Vec3 edges;
    double offset;
  };
  struct StepGeometry;  // a step's box and drift constants (integrator.cpp)

  // The phases of one step (advance()), in their order.
  StepGeometry geometry(const StepBox& sb) const;                           // the new box, the drift's constants
  StepMaxima drift(const StepGeometry& g);                                  // first kick and drift
  StepPlan plan(const StepMaxima& m, const StepGeometry& g, double rate) const;  // list tests, touch margin
  void rebuild_lists(const StepPlan& pl);                                   // the Verlet list, if the plan says
  void forces(const StepPlan& pl, bool observe);                            // contacts at (x, v~)
  void kick();                                                              // last kick, total forces kept
  StepMaxima kick_and_drift(const StepGeometry& next);                      // last kick and the next step's drift

  /// A pure function of the maxima and the state before the step (box: the new one, rate:
  /// its L'/L). near: the drift tested the near list's displacement; s1: the largest box
  /// scale since its build; u2_exact: m.u2 is the exact Verlet displacement (else it is
  /// bounded from m.n2).
  StepPlan plan_step(const StepMaxima& m, bool near, double s1, bool u2_exact, double rate, const Box& box,
                     const NearState& ns) const;
  PairForceInput force_input() const;  // the pair loop's view of the current state
  void pack_positions();
  void sync_positions();  // x, y, z from the records the drift wrote
  void build_list();

  Particles p_;
  std::int64_t steps_ = 0;
  DynamicsParams prm_;
  Vec3 ref_edges_;
  double scale_ = 1.0, rate_ = 0.0;
  double r_max_ = 0.0;
  double margin_ = 0.0;  // touch margin of the current forces (PairForceInput::touch_margin)
  ContactSums sums_;
  std::vector<ContactSums> row_sums_;  // per particle: the sums of its own row (observed steps)
  double ekin_ = 0.0;
  Box box_;
  NeighborList list_;
  std::optional<NearList> near_;  // with params.near_shell > 0
  bool near_stale_ = true;        // rebuild the near list before the next force evaluation
  bool forces_zeroed_ = false;    // force_ is zero (the kick zeroes it as it reads it)
  Packed4Array pos4_;             // (x, y, z, r): the pair loop's copy of the positions, written by the drift
  Packed4Array vel4_;             // (v~, 0): predicted velocities
  Packed4Array force_;            // contact forces of the last evaluation
};

}  // namespace jamlines::producer
