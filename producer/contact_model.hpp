// contact_model: the frictionless linear spring-dashpot normal force (docs/conventions.md §2, paper
// Sec. II.B) as a small evaluator with a Params struct of derived constants (t_c, e, dt).
#pragma once

#include <array>
#include <cstdint>

#include "producer/scene.hpp"
#include "producer/value_ops.hpp"

namespace jamlines::producer {

/// Contact pair types; the index into ContactModel::Params arrays.
enum class PairType : int { LL = 0, LS = 1, SS = 2 };
const char* to_string(PairType t);

/// Material constants of the contact law, dimensionless (docs/conventions.md §1-§2).
struct ContactMaterial {
  double kappa_n = 1.0;     ///< normal stiffness, units of kappa_u (= 1 by the choice of units)
  double gamma_n = 0.0136;  ///< normal dashpot, absolute (force per velocity), units of m_u / t_u
  bool clip_tensile = false;  ///< clip the (slightly tensile) dashpot force at zero; off as in the paper
  void validate() const;  ///< throws std::invalid_argument naming the flag
};

/// The evaluator: f_ij = (kappa_n alpha + gamma_n d(alpha)/dt) n_ij on particle i (docs/conventions.md §2,
/// paper Sec. II.B). Params holds what the pair loop and the protocol need, derived once.
struct ContactModel {
  struct Params {
    double kappa_n = 1.0;
    double gamma_n = 0.0136;
    bool clip_tensile = false;
    /// Reduced mass m_ij = m_i m_j / (m_i + m_j) per pair type (eqs. A2-A4), units of m_u.
    std::array<double, 3> reduced_mass{};
    /// Contact duration t_c = pi / sqrt(kappa/m_ij - (gamma/(2 m_ij))^2) (eq. A5), units of t_u.
    std::array<double, 3> t_c{};
    /// Restitution e = exp(-gamma t_c / (2 m_ij)) (eq. A1), dimensionless.
    std::array<double, 3> restitution{};
    /// Pair types that can occur: SS needs N_S >= 2, LS N_S, N_L >= 1, LL N_L >= 2.
    std::array<bool, 3> present{};
    PairType fastest = PairType::LL;  ///< the present type with the shortest t_c
    double dt_factor = 50.0;          ///< dt = t_c(fastest) / dt_factor (paper: 50)
    double dt = 0.0;                  ///< integration time step, units of t_u
  };

  /// The spring's force kappa_n alpha (units of kappa_u 2 r_L); also the elastic part the
  /// observables report (observables.cpp, pair_forces.cpp).
  template <class T>
  static T spring_force(const Params& p, T alpha) {
    return T(p.kappa_n) * alpha;
  }
  /// The dashpot's force gamma_n alpha_dot.
  template <class T>
  static T dashpot_force(const Params& p, T alpha_dot) {
    return T(p.gamma_n) * alpha_dot;
  }
  /// The spring's energy kappa_n alpha^2 / 2 of an overlap alpha > 0.
  template <class T>
  static T spring_energy(const Params& p, T alpha) {
    return T(0.5) * spring_force(p, alpha) * alpha;
  }

  /// Normal force magnitude (positive = repulsive) of a pair with overlap alpha (units of
  /// 2 r_L; may be slightly negative for a pair within a step of touching) and overlap rate
  /// alpha_dot = -(v_i - v_j) . n_ij (units of 2 r_L / t_u), docs/conventions.md §2. T is
  /// double or lanes::Lanes8 (avx512_lanes.hpp): both cases below are computed and one
  /// selected, no branch, so the same code runs one pair, a vectorised loop or 8 lanes.
  ///
  /// Spring: kappa_n max(alpha, 0). Dashpot: gamma_n alpha_dot while the pair touches over
  /// the whole step window [t - dt/2, t + dt/2] (|alpha| > |alpha_dot| dt/2, the usual case);
  /// in the step where the contact begins or ends the dashpot force jumps, and velocity
  /// Verlet would then apply it for a whole step whatever part of the step the contact
  /// lasted: an O(dt) error in e (about 1 % at t_c / 50). There the dashpot instead gives
  /// the impulse gamma_n [alpha+(t + dt/2) - alpha+(t - dt/2)] of the window, alpha+ =
  /// max(alpha, 0) extrapolated linearly, which keeps e second order in dt (docs/conventions.md §2).
  template <class T>
  static T normal_force(const Params& p, T alpha, T alpha_dot) {
    const T zero(0.0);
    const T h = T(0.5 * p.dt) * alpha_dot;
    const T whole = spring_force(p, alpha) + dashpot_force(p, alpha_dot);
    const T impulse = positive_part(alpha + h) - positive_part(alpha - h);
    const T spring = select(alpha > zero, spring_force(p, alpha), zero);
    const T part = spring + select(impulse != zero, dashpot_force(p, impulse) / T(p.dt), zero);
    const T f = select(alpha > magnitude(h), whole, part);  // |h| only compared: a zero's sign is moot
    return p.clip_tensile ? select(f < zero, zero, f) : f;
  }

  /// One pair's force and the observables' inputs (pair_forces.cpp).
  template <class T>
  struct PairForce {
    T fx, fy, fz;  ///< the force on i
    T alpha;       ///< the overlap, 0 for coincident centres (not in the sums)
    T fn, r;       ///< the normal force and the distance |x_ij|
  };

  /// The force on i of a pair with separation (dx, dy, dz) = x_i - x_j (minimum image),
  /// r2 = |x_ij|^2, rsum = r_i + r_j and relative velocity dv = v~_i - v~_j (peculiar
  /// velocities), under the affine strain rate `rate` (whose relative velocity along n_ij
  /// is rate r): docs/conventions.md §2. Coincident centres (possible in the random start)
  /// get the fixed direction (1, 0, 0) by selects, no branch; T as for normal_force().
  template <class T>
  static PairForce<T> pair_force(const Params& p, T dx, T dy, T dz, T rsum, T r2, T dvx, T dvy, T dvz,
                                 T rate) {
    using std::sqrt;
    const T zero(0.0);
    const auto coincident = r2 == zero;
    const T r = sqrt(r2);
    const T inv = T(1.0) / r;  // inf for coincident centres: everything it feeds is selected away
    const T vn = ((dvx * dx + dvy * dy) + dvz * dz) * inv;  // (v_i - v_j) . n_ij
    const T alpha = rsum - r;
    const T alpha_dot = select(coincident, -dvx, -vn - rate * r);
    const T fn = normal_force(p, alpha, alpha_dot);
    const T s = fn * inv;
    const auto apart = !coincident;
    return {select(coincident, fn, dx * s), select(apart, dy * s, zero), select(apart, dz * s, zero),
            select(apart, alpha, zero), fn, r};
  }
};

/// Derives the Params of `scene` from a valid material (ContactMaterial::validate()) and
/// dt_factor >= 5. Throws std::invalid_argument naming the flag when a present pair type
/// is overdamped (t_c imaginary: --gamma-n too large for this delta).
ContactModel::Params make_contact_params(const Scene& scene, const ContactMaterial& material, double dt_factor);

}  // namespace jamlines::producer
