// contact_model: the frictionless linear spring-dashpot normal force (docs/conventions.md §2, paper
// Sec. II.B) as a small evaluator with a Params struct of derived constants (t_c, e, dt).
#pragma once

#include <array>
#include <cstdint>

#include "producer/scene.hpp"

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

  /// Normal force magnitude (positive = repulsive) of a pair with overlap alpha (units of
  /// 2 r_L; may be slightly negative for a pair within a step of touching) and overlap rate
  /// alpha_dot = -(v_i - v_j) . n_ij (units of 2 r_L / t_u).
  ///
  /// Spring: kappa_n max(alpha, 0). Dashpot: gamma_n alpha_dot while the pair touches over
  /// the whole step window [t - dt/2, t + dt/2] (|alpha| > |alpha_dot| dt/2, the usual case);
  /// in the step where the contact begins or ends the dashpot force jumps, and velocity
  /// Verlet would then apply it for a whole step whatever part of the step the contact
  /// lasted: an O(dt) error in e (about 1 % at t_c / 50). There the dashpot instead gives
  /// the impulse gamma_n [alpha+(t + dt/2) - alpha+(t - dt/2)] of the window, alpha+ =
  /// max(alpha, 0) extrapolated linearly, which keeps e second order in dt.
  static double normal_force(const Params& p, double alpha, double alpha_dot) {
    const double h = 0.5 * p.dt * alpha_dot;
    double f;
    if (alpha > (h < 0.0 ? -h : h)) {
      f = p.kappa_n * alpha + p.gamma_n * alpha_dot;
    } else {
      const double up = alpha + h > 0.0 ? alpha + h : 0.0;
      const double down = alpha - h > 0.0 ? alpha - h : 0.0;
      const double impulse = up - down;
      f = (alpha > 0.0 ? p.kappa_n * alpha : 0.0) + (impulse != 0.0 ? p.gamma_n * impulse / p.dt : 0.0);
    }
    return (p.clip_tensile && f < 0.0) ? 0.0 : f;
  }

  /// normal_force() without branches, for the vectorised pair loop: both cases are
  /// computed and one is selected, each with exactly the operations of normal_force(), so
  /// the two give bit-identical results (tests/producer/test_contact_model.cpp checks it).
  static double normal_force_select(const Params& p, double alpha, double alpha_dot) {
    const double h = 0.5 * p.dt * alpha_dot;
    const double ah = h < 0.0 ? -h : h;
    const double whole = p.kappa_n * alpha + p.gamma_n * alpha_dot;
    const double up = alpha + h > 0.0 ? alpha + h : 0.0;
    const double down = alpha - h > 0.0 ? alpha - h : 0.0;
    const double impulse = up - down;
    const double spring = alpha > 0.0 ? p.kappa_n * alpha : 0.0;
    const double part = spring + (impulse != 0.0 ? p.gamma_n * impulse / p.dt : 0.0);
    const double f = alpha > ah ? whole : part;
    return (p.clip_tensile && f < 0.0) ? 0.0 : f;
  }
};

/// Derives the Params of `scene` from a valid material (ContactMaterial::validate()) and
/// dt_factor >= 5. Throws std::invalid_argument naming the flag when a present pair type
/// is overdamped (t_c imaginary: --gamma-n too large for this delta).
ContactModel::Params make_contact_params(const Scene& scene, const ContactMaterial& material, double dt_factor);

}  // namespace jamlines::producer
