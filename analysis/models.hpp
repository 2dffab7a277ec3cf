// models: closed forms of the paper: Furnas (Sec. III), contact duration and
// restitution per pair type (Appendix A, eqs. A1-A5).
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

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

/// Material constants of the linear spring-dashpot law, dimensionless (docs/conventions.md §1-§2).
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
/// The size ratio below which pair type t is overdamped (t_c imaginary, eq. A5): where
/// m_ij = gamma_n^2 / (4 kappa_n). nullopt for LL (independent of delta) and when no delta in
/// (0, 1] is overdamped. About 0.056 for SS at gamma_n = 0.0136 (Appendix A, Fig. 13).
std::optional<double> overdamped_below(PairType t, const ContactMaterial& m = {});

/// One row of the Furnas table (Sec. III): both limits and the line (their minimum).
struct FurnasRow {
  double x_s = 0.0, large_skeleton = 0.0, small_matrix = 0.0, phi = 0.0;
};
/// Rows at `points` values of X_S evenly spaced in [0, 1] (points >= 2); the large-skeleton
/// limit diverges at X_S = 1 and is reported as +inf there. Throws std::invalid_argument
/// for phi_rcp outside (0, 1) or points < 2.
std::vector<FurnasRow> furnas_table(double phi_rcp, std::size_t points);

/// One row of Fig. 13: contact duration (units of t_u) and restitution per pair type.
struct RestitutionRow {
  double delta = 0.0;
  std::optional<double> t_c[3], e[3];  ///< indexed by PairType (LL, LS, SS); nullopt if overdamped
};
/// Rows at `points` values of delta evenly spaced in [delta_min, delta_max] (0 < min <= max
/// <= 1). Throws std::invalid_argument for a bad range, points < 1, or a material with
/// kappa_n <= 0 or gamma_n < 0.
std::vector<RestitutionRow> restitution_table(double delta_min, double delta_max, std::size_t points,
                                              const ContactMaterial& m = {});

}  // namespace jamlines::analysis
