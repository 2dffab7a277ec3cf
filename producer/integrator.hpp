// integrator: velocity Verlet with a second-order velocity prediction for the dissipative
// forces, background damping relative to the affine flow, and affine box motion.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>

#include "formats/box.hpp"
#include "producer/contact_model.hpp"
#include "producer/domain_balance.hpp"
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
  int threads = 1;               ///< OpenMP threads; also the number of thread domains (neighbor_list.hpp)
  /// Split the particles between the thread domains by the threads' measured speed, at
  /// each list build (threads > 1; domain_balance.hpp); false: equal shares. Never changes
  /// a result.
  bool balance_domains = true;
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
  /// bits), with the trace sums of the last one when observe_last. With threads > 1 the
  /// steps between two list builds run in one parallel region (integrator.cpp). Stops early
  /// after a step whose state is not finite (last.max_step_displacement NaN) or in which
  /// a particle moved by more than stop_displacement (units of 2 r_L); returns the steps
  /// made, `last` reporting the last of them.
  std::size_t advance(const StepBox* boxes, std::size_t count, bool observe_last, double stop_displacement,
                      StepReport& last);
  /// Sums over the touching pairs of the last observed step's force evaluation (the
  /// dashpot part with the predicted velocities v~), and its sum m v^2 / 2.
  const ContactSums& last_sums() const { return sums_; }
  double last_kinetic_energy() const { return ekin_; }
  /// The balancer of the domains' shares (balance_domains with threads > 1); the current
  /// shares are list().shares().
  const DomainBalancer& balancer() const { return balancer_; }
  /// The domains' shares for the next list build only, instead of the balancer's (tests:
  /// any split must give the same bits; one positive weight per domain).
  void set_next_shares(std::vector<double> shares) { next_shares_ = std::move(shares); }

  /// Replaces the whole dynamical state (checkpoint restore): positions, velocities and
  /// forces exactly as saved (in the particles' own order), the box scale and rate, and,
  /// with threads > 1, the internal order and the step count as order() and steps() gave
  /// them (an empty order: a new slab partition of `state`). Rebuilds the neighbour list;
  /// the forces are not recomputed (they depend on the previous step's prediction).
  /// Throws std::invalid_argument for an order that is not a permutation keeping the
  /// large particles first.
  void restore(const Particles& state, double scale, double rate, const std::vector<std::uint32_t>& order = {},
               std::int64_t steps = 0);

  /// With threads > 1 the particles are kept in an internal order of thin slabs
  /// (thread_domains.hpp) in which every thread domain is a contiguous slab whatever its
  /// share (domain_balance.hpp), made at construction and every
  /// kRepartitionSteps steps counted from it (a step count, not a list rebuild, so that a
  /// resumed run repartitions at the same steps). One thread: the given order, always.
  static constexpr std::int64_t kRepartitionSteps = 2000;
  /// A near list is built only when it would last at least this many steps at the current
  /// step's largest drift (near_list.hpp; the pair loop falls back to the Verlet list).
  static constexpr double kNearMinSteps = 4.0;
  /// The shell of a near-list build: the nominal one (DynamicsParams::near_shell), or
  /// kNearShellSlack times what lasts kNearMinSteps steps when that is wider, if below
  /// kNearMaxShell of the skin (else no near list in that step; a nominal shell wider than
  /// that is always built).
  static constexpr double kNearShellSlack = 1.0;
  static constexpr double kNearMaxShell = 0.5;
  /// The particles in their own order (the order given to the constructor).
  const Particles& particles() const;
  /// The particles in the internal order, which list() indexes; order()[k] is the index
  /// (in particles()) of internal particle k; empty: the same order.
  const Particles& state() const { return p_; }
  const std::vector<std::uint32_t>& order() const { return order_; }
  std::int64_t steps() const { return steps_; }
  const Box& box() const { return box_; }
  const Vec3& ref_edges() const { return ref_edges_; }
  double scale() const { return scale_; }
  double rate() const { return rate_; }
  const NeighborList& list() const { return list_; }
  /// The pair loop's records of the last force evaluation, in the internal order: the n
  /// particles' (x, y, z, r) and (v~, 0), then the ghost slots (list().ghosts(); slot s
  /// holds particle list().ghost_particles()[s]). For tests.
  const Packed4Array& position_records() const { return pos4_; }
  const Packed4Array& velocity_records() const { return vel4_; }
  /// The near list of the last force evaluation (null without one, or before the first
  /// step), and its builds (0 without one).
  const NearList* near_list() const { return near_ && !near_stale_ ? &*near_ : nullptr; }
  std::int64_t near_builds() const { return near_ ? near_->builds() : 0; }
  const DynamicsParams& params() const { return prm_; }
  double dt() const { return prm_.contact.dt; }

 private:
  PairForceInput force_input() const;                  // the pair loop's view of the current state
  void compute_contact_forces(bool observe = false);  // contacts at (x, v~) into force_
  void sum_forces(std::size_t i, double& fx, double& fy, double& fz) const;
  void pack_positions();
  void build_list();  // the list, and room for its ghost slots in the packed records
  void repartition();  // a new slab order of the current positions, and the list
  /// The drift loop's maxima over a thread's particles (squares, units of (2 r_L)^2): the
  /// displacement since the Verlet list's build (u2) or the near list's (n2), one step's
  /// drift (d2), the predicted velocity (p2); and a sum only to catch NaN or inf. A cache
  /// line per thread.
  struct alignas(64) StepMaxima {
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
    /// The step's forces are computed in its first parallel region (else after it: a list
    /// rebuild or the exact Verlet test).
    bool forces_in_region() const { return !bad && !exact_needed && !rebuild; }
  };
  /// The near list's state that a plan reads, as every thread of a region keeps it: stale
  /// before the step, the box edges of its last build, its verlet_offset().
  struct NearState {
    bool stale;
    Vec3 edges;
    double offset;
  };
  /// A pure function of the maxima and the state before the step (box: the new one, rate:
  /// its L'/L), so that every thread of the step's region makes the same plan. near: the
  /// drift tested the near list's displacement; s1: the largest box scale since its build;
  /// u2_exact: m.u2 is the exact Verlet displacement (else it is bounded from m.n2).
  StepPlan plan_step(const StepMaxima& m, bool near, double s1, bool u2_exact, double rate, const Box& box,
                     const NearState& ns) const;

  Particles p_;  // internal order
  std::vector<std::uint32_t> order_, inverse_;  // internal -> own index and back (empty: identity)
  std::int64_t steps_ = 0;
  mutable Particles own_order_;  // particles() in their own order, gathered when asked
  mutable bool own_order_valid_ = false;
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
  std::optional<NearList> near_;    // with params.near_shell > 0
  bool near_stale_ = true;          // rebuild the near list before the next force evaluation
  bool forces_zeroed_ = false;      // force_ is zero on every domain's own particles (the kick zeroes it)
  Packed4Array pos4_;              // (x, y, z, r): the pair loop's copy of the positions, then ghost slots
  Packed4Array vel4_;              // (v~, 0): predicted velocities, then ghost slots
  std::vector<Packed4Array> force_;  // per-domain contact forces (n + ghost slots each)
  // Ghost slots (threads > 1): the state from which drift_ghosts advances each slot's
  // records (v' and 1/m of the particle copied there), and the total force of its owner's
  // last kick (3 per slot, written by the owner); stale after a list build, until the
  // owners have copied their particles' records and state into the new slots.
  Packed4Array ghost_vel_;
  std::vector<double> ghost_force_;  // domain d's block at ghost_forces(d)
  std::vector<std::size_t> gf_base_;  // per domain: its block's offset from the aligned start (doubles, whole lines)
  double* ghost_forces(std::size_t d) {
    const auto a = (reinterpret_cast<std::uintptr_t>(ghost_force_.data()) + 63) & ~static_cast<std::uintptr_t>(63);
    return reinterpret_cast<double*>(a) + gf_base_[d];
  }
  bool ghosts_stale_ = true;
  std::vector<StepMaxima> drift_max_;  // two sets (by step parity) of one per thread, reduced in thread order
  /// Per domain: the last step whose forces its kick wrote for drift_ghosts (-1 after a
  /// list build). A cache line each; copyable as a value.
  struct alignas(64) ForceDone {
    std::atomic<std::int64_t> step{-1};
    ForceDone() = default;
    ForceDone(const ForceDone& o) : step(o.step.load()) {}
    ForceDone& operator=(const ForceDone& o) {
      step.store(o.step.load());
      return *this;
    }
  };
  std::vector<ForceDone> force_done_;
  DomainBalancer balancer_;            // the domains' shares (balance_domains, threads > 1)
  std::vector<double> next_shares_;    // set_next_shares(): for the next build only
};

}  // namespace jamlines::producer
