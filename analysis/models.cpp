// models: Furnas limits and Appendix A's contact duration and restitution.
#include "analysis/models.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace jamlines::analysis {

double furnas_large_skeleton(double phi_rcp, double x_s) { return phi_rcp / (1.0 - x_s); }
double furnas_small_matrix(double phi_rcp, double x_s) { return phi_rcp / (x_s + phi_rcp * (1.0 - x_s)); }
double furnas_x_star(double phi_rcp) { return (1.0 - phi_rcp) / (2.0 - phi_rcp); }
double furnas_phi(double phi_rcp, double x_s) {
  if (x_s >= 1.0) return furnas_small_matrix(phi_rcp, x_s);
  return std::min(furnas_large_skeleton(phi_rcp, x_s), furnas_small_matrix(phi_rcp, x_s));
}

const char* to_string(PairType t) {
  switch (t) {
    case PairType::LL: return "LL";
    case PairType::LS: return "LS";
    case PairType::SS: return "SS";
  }
  return "?";
}

double reduced_mass(PairType t, double delta) {
  const double ml = std::numbers::pi / 6.0;
  const double ms = ml * delta * delta * delta;
  switch (t) {
    case PairType::LL: return ml / 2.0;  // eq. (A2)
    case PairType::SS: return ms / 2.0;  // eq. (A3)
    case PairType::LS: return ml * ms / (ml + ms);  // eq. (A4)
  }
  return 0.0;
}

std::optional<double> contact_duration(PairType t, double delta, const ContactMaterial& m) {
  const double mij = reduced_mass(t, delta);
  const double w2 = m.kappa_n / mij - std::pow(m.gamma_n / (2.0 * mij), 2);  // eq. (A5)
  if (!(w2 > 0.0)) return std::nullopt;
  return std::numbers::pi / std::sqrt(w2);
}

std::optional<double> restitution(PairType t, double delta, const ContactMaterial& m) {
  const auto tc = contact_duration(t, delta, m);
  if (!tc) return std::nullopt;
  return std::exp(-m.gamma_n * *tc / (2.0 * reduced_mass(t, delta)));  // eq. (A1)
}

}  // namespace jamlines::analysis
