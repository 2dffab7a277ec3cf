// modulus: K from power-law fits with error propagation, and the five-point cross-check.
#include "analysis/modulus.hpp"

#include <fmt/core.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string_view>

#include "analysis/derivative.hpp"

namespace jamlines::analysis {

ModulusValue bulk_modulus(const PowerLawFit& fit, double phi) {
  if (!fit.params)
    throw std::invalid_argument("bulk modulus: the fit has no parameters (" + fit.message + ")");
  if (!std::isfinite(phi)) throw std::invalid_argument("bulk modulus: phi is not finite");
  const auto& q = *fit.params;
  ModulusValue v;
  v.phi = phi;
  const double d = phi - q.phi_j;
  if (!(d > 0.0)) return v;  // unjammed part: no stiffness
  v.jammed = true;
  v.k = phi * q.p0 * q.a * std::pow(d, q.a - 1.0);
  if (fit.covariance) {
    const Eigen::Vector3d g(-v.k * (q.a - 1.0) / d, v.k * (1.0 / q.a + std::log(d)), v.k / q.p0);
    const double var = g.dot(*fit.covariance * g);
    if (std::isfinite(var) && var >= 0.0) v.error = std::sqrt(var);
  }
  return v;
}

std::vector<double> bulk_modulus_five_point(std::span<const double> phi, std::span<const double> p) {
  auto k = five_point_derivative(phi, p);
  for (std::size_t i = 0; i < k.size(); ++i) k[i] *= phi[i];
  return k;
}

void ModulusOptions::validate() const {
  if (!(offset > 0.0) || !std::isfinite(offset))
    throw std::invalid_argument(fmt::format("offset must be > 0, got {}", offset));
  scan.validate();
}

ModulusReport compute_moduli(std::span<const double> phi,
                             const std::vector<std::pair<std::string, std::vector<double>>>& parts,
                             double phi_ref, const ModulusOptions& options) {
  options.validate();
  if (!std::isfinite(phi_ref)) throw std::invalid_argument("moduli: phi_ref is not finite");
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (!std::isfinite(phi[i]))
      throw std::invalid_argument(fmt::format("moduli: phi is not finite at entry {}", i));
  std::vector<std::size_t> order(phi.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return phi[a] < phi[b]; });
  ModulusReport rep;
  rep.phi_ref = phi_ref;
  rep.phi_eval = phi_ref + options.offset;
  for (std::size_t k : order) rep.phi.push_back(phi[k]);
  for (std::size_t i = 1; i < rep.phi.size(); ++i)
    if (!(rep.phi[i] > rep.phi[i - 1]))
      throw std::invalid_argument(fmt::format("moduli: phi = {} appears twice", rep.phi[i]));

  for (const auto& [name, values] : parts) {
    if (name.empty()) throw std::invalid_argument("moduli: a part without a name");
    if (values.size() != phi.size())
      throw std::invalid_argument(
          fmt::format("moduli: {} has {} values for {} frames", name, values.size(), phi.size()));
    if (std::all_of(values.begin(), values.end(), [](double v) { return std::isnan(v); })) continue;
    std::vector<double> p;
    for (std::size_t k : order) {
      if (!std::isfinite(values[k]))
        throw std::invalid_argument(fmt::format("moduli: {} is not finite at phi = {}", name, phi[k]));
      p.push_back(values[k]);
    }
    ModulusPart part;
    part.pressure = name;
    part.name = fmt::format("K{}", std::string_view(name).substr(1));  // P -> K, P_L -> K_L, ...
    RangeScanOptions so = options.scan;
    so.phi_start = phi_ref;
    part.scan = scan_fit_range(rep.phi, p, so);
    part.k_fit.assign(rep.phi.size(), std::nullopt);
    part.k_five_point.assign(rep.phi.size(), std::nullopt);
    if (part.scan.chosen) {
      const auto& fit = part.scan.rows[*part.scan.chosen].fit;
      if (fit.params) {
        part.fit = fit;
        part.at_eval = bulk_modulus(fit, rep.phi_eval);
        for (std::size_t i = 0; i < rep.phi.size(); ++i)
          if (rep.phi[i] > phi_ref) part.k_fit[i] = bulk_modulus(fit, rep.phi[i]).k;
      }
    }
    // Five-point K on the jammed side: frames above phi_ref and above the last unjammed one
    // there (P <= p_floor x max P, as in the scan), so the stencil never straddles the kink.
    double pmax = 0.0;
    for (std::size_t i = 0; i < rep.phi.size(); ++i)
      if (rep.phi[i] > phi_ref) pmax = std::max(pmax, p[i]);
    const double floor = options.scan.p_floor * pmax;
    std::size_t lo = rep.phi.size();
    for (std::size_t i = rep.phi.size(); i-- > 0 && rep.phi[i] > phi_ref;) {
      if (!(p[i] > floor)) break;
      lo = i;
    }
    if (rep.phi.size() - lo >= 5) {
      const auto k5 = bulk_modulus_five_point(std::span(rep.phi).subspan(lo), std::span(p).subspan(lo));
      for (std::size_t i = lo; i < rep.phi.size(); ++i) part.k_five_point[i] = k5[i - lo];
      const auto it =
          std::upper_bound(rep.phi.begin() + static_cast<std::ptrdiff_t>(lo), rep.phi.end(), rep.phi_eval);
      const auto j = static_cast<std::size_t>(it - rep.phi.begin());
      if (j > lo && j < rep.phi.size()) {
        const double t = (rep.phi_eval - rep.phi[j - 1]) / (rep.phi[j] - rep.phi[j - 1]);
        part.five_point_at_eval = k5[j - 1 - lo] + t * (k5[j - lo] - k5[j - 1 - lo]);
      }
    }
    rep.parts.push_back(std::move(part));
  }
  return rep;
}

}  // namespace jamlines::analysis
