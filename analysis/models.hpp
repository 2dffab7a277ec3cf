// models: closed forms of the paper: Furnas (Sec. III), contact duration and
// restitution per pair type (Appendix A, eqs. A1-A5).
#pragma once

#include <optional>

namespace jamlines::analysis {

/// Furnas limit of a large-particle skeleton filled by small ones: phi = phi_RCP / (1 - X_S).
double furnas_large_skeleton(double phi_rcp, double x_s);
/// Furnas limit of a small-particle matrix holding large ones:
/// phi = phi_RCP / (X_S + phi_RCP (1 - X_S)).
double furnas_small_matrix(double phi_rcp, double x_s);
/// Where both limits meet: X_S* = (1 - phi_RCP) / (2 - phi_RCP).
double furnas_x_star(double phi_rcp);
/// The Furnas jamming line: the smaller of the two limits (the two meet at X_S*).
double furnas_phi(double phi_rcp, double x_s);

enum class PairType { LL = 0, LS = 1, SS = 2 };
const char* to_string(PairType t);

/// Material constants of the linear spring-dashpot law, dimensionless (SPEC.md 1-2).
struct ContactMaterial {
  double kappa_n = 1.0;     ///< normal stiffness, units of kappa_u
  double gamma_n = 0.0136;  ///< normal damping (absolute, force per velocity), units of m_u / t_u
};

/// Reduced mass m_ij = m_i m_j / (m_i + m_j) with m_L = pi/6, m_S = m_L delta^3 (eqs. A2-A4).
double reduced_mass(PairType t, double delta);
/// Contact duration t_c = pi / sqrt(kappa/m_ij - (gamma/(2 m_ij))^2) (eq. A5), units of t_u;
/// nullopt when the contact is overdamped (the root is imaginary).
std::optional<double> contact_duration(PairType t, double delta, const ContactMaterial& m = {});
/// Restitution e = exp(-gamma t_c / (2 m_ij)) (eq. A1); nullopt when overdamped.
std::optional<double> restitution(PairType t, double delta, const ContactMaterial& m = {});

}  // namespace jamlines::analysis
