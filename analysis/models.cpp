// models: Furnas limits and Appendix A's contact duration and restitution.
#include "analysis/models.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace jamlines::analysis {

double furnas_large_skeleton(double phi_rcp, double x_s) {
  return phi_rcp / (1.0 - x_s);
}
double furnas_small_matrix(double phi_rcp, double x_s) {
  return phi_rcp / (x_s + phi_rcp * (1.0 - x_s));
}
double furnas_x_star(double phi_rcp) {
  return (1.0 - phi_rcp) / (2.0 - phi_rcp);
}
double furnas_phi(double phi_rcp, double x_s) {
  if (x_s >= 1.0) return furnas_small_matrix(phi_rcp, x_s);
  return std::min(furnas_large_skeleton(phi_rcp, x_s), furnas_small_matrix(phi_rcp, x_s));
}

const char* to_string(PairType t) {
  switch (t) {
    case PairType::LL:
      return "LL";
    case PairType::LS:
      return "LS";
    case PairType::SS:
      return "SS";
  }
  return "?";
}

double reduced_mass(PairType t, double delta) {
  const double ml = std::numbers::pi / 6.0;
  const double ms = ml * delta * delta * delta;
  switch (t) {
    case PairType::LL:
      return ml / 2.0;  // eq. (A2)
    case PairType::SS:
      return ms / 2.0;  // eq. (A3)
    case PairType::LS:
      return ml * ms / (ml + ms);  // eq. (A4)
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

std::optional<double> overdamped_below(PairType t, const ContactMaterial& m) {
  const double ml = std::numbers::pi / 6.0;
  const double c = m.gamma_n * m.gamma_n / (4.0 * m.kappa_n);  // critical reduced mass
  double d3 = 0.0;
  switch (t) {
    case PairType::LL:
      return std::nullopt;
    case PairType::SS:
      d3 = 2.0 * c / ml;
      break;            // m_SS = m_L delta^3 / 2
    case PairType::LS:  // m_LS = m_L delta^3 / (1 + delta^3)
      if (c >= ml) return std::nullopt;
      d3 = c / (ml - c);
      break;
  }
  const double d = std::cbrt(d3);
  if (!(d > 0.0) || d > 1.0) return std::nullopt;
  return d;
}

std::vector<FurnasRow> furnas_table(double phi_rcp, std::size_t points) {
  if (!(phi_rcp > 0.0 && phi_rcp < 1.0))
    throw std::invalid_argument("phi_RCP must lie in (0, 1), got " + std::to_string(phi_rcp));
  if (points < 2) throw std::invalid_argument("a Furnas table needs at least 2 points");
  std::vector<FurnasRow> rows;
  for (std::size_t i = 0; i < points; ++i) {
    FurnasRow r;
    r.x_s = static_cast<double>(i) / static_cast<double>(points - 1);
    r.large_skeleton =
        r.x_s < 1.0 ? furnas_large_skeleton(phi_rcp, r.x_s) : std::numeric_limits<double>::infinity();
    r.small_matrix = furnas_small_matrix(phi_rcp, r.x_s);
    r.phi = furnas_phi(phi_rcp, r.x_s);
    rows.push_back(r);
  }
  return rows;
}

std::vector<RestitutionRow> restitution_table(double delta_min, double delta_max, std::size_t points,
                                              const ContactMaterial& m) {
  if (!(delta_min > 0.0 && delta_min <= delta_max && delta_max <= 1.0))
    throw std::invalid_argument("need 0 < delta_min <= delta_max <= 1, got " + std::to_string(delta_min) +
                                " .. " + std::to_string(delta_max));
  if (points < 1) throw std::invalid_argument("a restitution table needs at least 1 point");
  if (!(m.kappa_n > 0.0) || !(m.gamma_n >= 0.0) || !std::isfinite(m.kappa_n) || !std::isfinite(m.gamma_n))
    throw std::invalid_argument("need kappa_n > 0 and gamma_n >= 0");
  std::vector<RestitutionRow> rows;
  for (std::size_t i = 0; i < points; ++i) {
    RestitutionRow r;
    r.delta = points == 1 ? delta_min
                          : delta_min + (delta_max - delta_min) * static_cast<double>(i) /
                                            static_cast<double>(points - 1);
    for (PairType t : {PairType::LL, PairType::LS, PairType::SS}) {
      r.t_c[static_cast<int>(t)] = contact_duration(t, r.delta, m);
      r.e[static_cast<int>(t)] = restitution(t, r.delta, m);
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace jamlines::analysis
