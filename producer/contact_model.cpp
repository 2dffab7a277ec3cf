// contact_model: derived constants of the linear spring-dashpot law (paper Appendix A).
#include "producer/contact_model.hpp"

#include <cmath>
#include <limits>
#include <fmt/core.h>
#include <numbers>
#include <stdexcept>

namespace jamlines::producer {

const char* to_string(PairType t) {
  switch (t) {
    case PairType::LL: return "LL";
    case PairType::LS: return "LS";
    case PairType::SS: return "SS";
  }
  return "?";
}

void ContactMaterial::validate() const {
  if (!(kappa_n > 0.0 && std::isfinite(kappa_n)))
    throw std::invalid_argument(fmt::format("--kappa-n must be > 0, got {}", kappa_n));
  if (!(gamma_n >= 0.0 && std::isfinite(gamma_n)))
    throw std::invalid_argument(fmt::format("--gamma-n must be >= 0, got {}", gamma_n));
}

ContactModel::Params make_contact_params(const Scene& scene, const ContactMaterial& material, double dt_factor) {
  // The options are checked where they enter (ContactMaterial::validate(), run_setup.cpp);
  // here only what they imply for this scene (an overdamped pair type).
  ContactModel::Params p;
  p.kappa_n = material.kappa_n;
  p.gamma_n = material.gamma_n;
  p.clip_tensile = material.clip_tensile;
  p.dt_factor = dt_factor;
  const double mL = scene.m_large, mS = scene.m_small;
  p.reduced_mass = {mL * mL / (mL + mL), mL * mS / (mL + mS), mS * mS / (mS + mS)};
  p.present = {scene.n_large >= 2, scene.n_large >= 1 && scene.n_small >= 1, scene.n_small >= 2};

  double tc_min = 0.0;
  bool any = false;
  for (int t = 0; t < 3; ++t) {
    const double mij = p.reduced_mass[static_cast<std::size_t>(t)];
    const double damp = p.gamma_n / (2.0 * mij);
    const double w2 = p.kappa_n / mij - damp * damp;  // eq. (A5)
    const auto ti = static_cast<std::size_t>(t);
    if (!(w2 > 0.0)) {
      if (p.present[ti])
        throw std::invalid_argument(fmt::format(
            "--gamma-n = {} overdamps {} contacts at delta = {} (kappa/m_ij < (gamma/2m_ij)^2): lower --gamma-n",
            p.gamma_n, to_string(static_cast<PairType>(t)), scene.delta));
      p.t_c[ti] = std::numeric_limits<double>::quiet_NaN();
      p.restitution[ti] = 0.0;
      continue;
    }
    p.t_c[ti] = std::numbers::pi / std::sqrt(w2);
    p.restitution[ti] = std::exp(-damp * p.t_c[ti]);  // eq. (A1)
    // The fastest response sets dt (Sec. II.B): SS when N_S >= 2, else LS, else LL.
    if (p.present[ti] && (!any || p.t_c[ti] < tc_min)) {
      tc_min = p.t_c[ti];
      p.fastest = static_cast<PairType>(t);
      any = true;
    }
  }
  // N >= 2 guarantees at least one present type (make_scene checks it).
  if (!any) throw std::invalid_argument("make_contact_params: the scene has fewer than two particles");
  p.dt = tc_min / dt_factor;
  return p;
}

}  // namespace jamlines::producer
