// partials: one pass over the contacts and one over the particles of a snapshot.
#include "analysis/partials.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace jamlines::analysis {

void PartialsOptions::validate() const {
  if (!std::isfinite(kappa_n) || kappa_n <= 0.0)
    throw std::invalid_argument("kappa_n must be finite and > 0, got " + std::to_string(kappa_n));
  if (gamma_n && (!std::isfinite(*gamma_n) || *gamma_n < 0.0))
    throw std::invalid_argument("gamma_n must be finite and >= 0, got " + std::to_string(*gamma_n));
  if (!std::isfinite(strain_rate))
    throw std::invalid_argument("strain rate must be finite, got " + std::to_string(strain_rate));
  if (length_unit && (!std::isfinite(*length_unit) || *length_unit <= 0.0))
    throw std::invalid_argument("length unit 2 r_L must be finite and > 0, got " + std::to_string(*length_unit));
}

PartialsOptions with_run_parameters(PartialsOptions options, const RunInfo& info) {
  if (const auto k = info.parameters.get_double("kappa_n")) options.kappa_n = *k;
  if (const auto g = info.parameters.get_double("gamma_n")) options.gamma_n = *g;
  options.validate();
  return options;
}

double large_diameter(std::span<const double> radius, std::span<const Species> species) {
  double rl = 0.0, rall = 0.0;
  for (std::size_t i = 0; i < radius.size(); ++i) {
    rall = std::max(rall, radius[i]);
    if (species[i] == Species::Large) rl = std::max(rl, radius[i]);
  }
  return 2.0 * (rl > 0.0 ? rl : rall);
}

namespace {
/// s += w n n^T, computed once per pair (a <= b) so that the stress is exactly symmetric.
inline void add_dyad(Mat3& s, double w, const Vec3& n) {
  for (std::size_t a = 0; a < 3; ++a) {
    const double wa = w * n[a];
    for (std::size_t b = a; b < 3; ++b) {
      s[a][b] += wa * n[b];
      if (b != a) s[b][a] = s[a][b];
    }
  }
}
}  // namespace

Partials::Partials(PartialsOptions options) : options_(std::move(options)) { options_.validate(); }

const SnapshotQuantities& Partials::quantities() const {
  if (!computed_) throw std::logic_error("Partials::quantities() read before compute()");
  return q_;
}

void Partials::compute(const RunInfo& info, const Frame& frame, const ContactNetwork& network,
                       const Rattlers& rattlers) {
  auto observable = [&](const char* name) -> std::optional<double> {
    const auto it = frame.observables.find(name);
    if (it == frame.observables.end() || !std::isfinite(it->second)) return std::nullopt;
    return it->second;
  };
  compute(frame.box, info.radius, info.species, frame.velocity, network, rattlers, observable("kinetic_energy"),
          observable("strain_rate"));
}

void Partials::compute(const Box& box, std::span<const double> radius, std::span<const Species> species,
                       std::span<const Vec3> velocity, const ContactNetwork& network, const Rattlers& rattlers,
                       std::optional<double> kinetic_energy, std::optional<double> strain_rate) {
  computed_ = false;
  const std::size_t n = radius.size();
  if (species.size() != n || network.particle_count() != n || rattlers.non_rattler().size() != n)
    throw std::invalid_argument("partials: radii, species, contact network and rattlers disagree on the particle count");
  if (!velocity.empty() && velocity.size() != n)
    throw std::invalid_argument("partials: " + std::to_string(velocity.size()) + " velocities for " +
                                std::to_string(n) + " particles");
  if (options_.damping && velocity.empty())
    throw std::invalid_argument("damping pressure requested but the frame has no velocities");
  if (options_.damping && !options_.gamma_n)
    throw std::invalid_argument("damping pressure requested but gamma_n is unknown (not in the run's parameters; give it)");

  SnapshotQuantities q;
  q.n_particles = n;
  q.kappa_n = options_.kappa_n;
  q.gamma_n = options_.gamma_n;
  const double D = options_.length_unit ? *options_.length_unit : (n ? large_diameter(radius, species) : 1.0);
  q.length_unit = D;
  const double V = box.volume();
  const auto& keep = rattlers.non_rattler();
  const auto& deg = network.degree();

  // Particles: counts, non-rattlers, volumes (phi~ uses non-rattlers only).
  std::array<double, 2> r3_all{0.0, 0.0}, r3_core{0.0, 0.0};
  std::array<std::size_t, 2> count{0, 0}, core{0, 0}, touching{0, 0};
  double ekin = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t s = species[i] == Species::Large ? 0 : 1;
    const double r3 = radius[i] * radius[i] * radius[i];
    ++count[s];
    r3_all[s] += r3;
    if (keep[i]) {
      ++core[s];
      r3_core[s] += r3;
    }
    if (deg[i] > 0) ++touching[s];
    if (!velocity.empty()) {
      const Vec3& v = velocity[i];
      ekin += 0.5 * (4.0 / 3.0 * std::numbers::pi * r3) * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    }
  }
  const double vol = 4.0 / 3.0 * std::numbers::pi / V;
  q.n_large = count[0];
  q.n_small = count[1];
  q.ntilde_large = core[0];
  q.ntilde_small = core[1];
  q.phi = vol * (r3_all[0] + r3_all[1]);
  q.phi_tilde = vol * (r3_core[0] + r3_core[1]);
  auto frac = [](std::size_t a, std::size_t b) -> std::optional<double> {
    if (b == 0) return std::nullopt;
    return static_cast<double>(a) / static_cast<double>(b);
  };
  q.n_L = frac(core[0], count[0]);
  q.n_S = frac(core[1], count[1]);
  q.c_L = frac(touching[0], count[0]);
  q.c_S = frac(touching[1], count[1]);
  if (count[0]) q.phi_tilde_L = vol * r3_core[0];
  if (count[1]) q.phi_tilde_S = vol * r3_core[1];
  // Mass (4/3) pi r^3 (density 1) and velocity in units of 2 r_L: energy / D^5.
  if (kinetic_energy && std::isfinite(*kinetic_energy))
    q.E_kin = *kinetic_energy;
  else if (!velocity.empty())
    q.E_kin = ekin / (D * D * D * D * D);

  // Contacts: one pass. The branch vector l = |x_ij| n_ij and the force f = f_n n_ij are
  // parallel, so f_a l_b = f_n |x_ij| n_a n_b and tr(f l) = f_n |x_ij| (eq. B1).
  const double kappa = options_.kappa_n;
  const double gamma = options_.gamma_n.value_or(0.0);
  const double rate = strain_rate.value_or(options_.strain_rate);
  std::array<double, 3> sum_alpha{0, 0, 0}, max_alpha{0, 0, 0}, sum_fl{0, 0, 0}, sum_dfl{0, 0, 0};
  double sum_alpha2 = 0.0;
  for (const Contact& c : network.contacts()) {
    const auto t = static_cast<std::size_t>(c.type);
    ++q.contacts[t];
    if (keep[c.i] && keep[c.j]) ++q.core_contacts[t];
    sum_alpha[t] += c.overlap;
    max_alpha[t] = std::max(max_alpha[t], c.overlap);
    sum_alpha2 += c.overlap * c.overlap;
    const double fl = kappa * c.overlap * c.distance;
    sum_fl[t] += fl;
    add_dyad(q.stress_by_type[t], fl, c.normal);
    if (options_.damping) {
      // d(alpha)/dt = -(v_i - v_j + rate l) . n_ij (docs/conventions.md §2, with the affine part of the
      // relative velocity when v is peculiar); f = gamma_n d(alpha)/dt n_ij.
      const Vec3& vi = velocity[c.i];
      const Vec3& vj = velocity[c.j];
      const double vn = (vi[0] - vj[0]) * c.normal[0] + (vi[1] - vj[1]) * c.normal[1] + (vi[2] - vj[2]) * c.normal[2];
      const double alpha_dot = -vn - rate * c.distance;
      const double dfl = gamma * alpha_dot * c.distance;
      sum_dfl[t] += dfl;
      add_dyad(q.damping_stress_by_type[t], dfl, c.normal);
    }
  }

  // Reported in units of 2 r_L: sigma = D sigma', alpha = alpha' / D, E = E' / D^2.
  const double stress_scale = D / V;
  const bool possible[3] = {count[0] > 0, count[0] > 0 && count[1] > 0, count[1] > 0};
  double P = 0.0, Pd = 0.0;
  for (std::size_t t = 0; t < 3; ++t) {
    for (auto& row : q.stress_by_type[t])
      for (auto& x : row) x *= stress_scale;
    for (auto& row : q.damping_stress_by_type[t])
      for (auto& x : row) x *= stress_scale;
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t b = 0; b < 3; ++b) {
        q.stress[a][b] += q.stress_by_type[t][a][b];
        q.damping_stress[a][b] += q.damping_stress_by_type[t][a][b];
      }
    const double pt = stress_scale * sum_fl[t] / 3.0;
    const double pdt = stress_scale * sum_dfl[t] / 3.0;
    P += pt;
    Pd += pdt;
    if (possible[t]) {
      q.pressure_by_type[t] = pt;
      if (options_.damping) q.damping_pressure_by_type[t] = pdt;
    }
    if (q.contacts[t] > 0) {
      q.alpha_mean[t] = sum_alpha[t] / static_cast<double>(q.contacts[t]) / D;
      q.alpha_max[t] = max_alpha[t] / D;
    }
  }
  q.P = P;
  const double p_ls = q.pressure_by_type[1].value_or(0.0);
  if (count[0]) q.P_L = q.pressure_by_type[0].value_or(0.0) + 0.5 * p_ls;
  if (count[1]) q.P_S = q.pressure_by_type[2].value_or(0.0) + 0.5 * p_ls;
  if (options_.damping) {
    q.has_damping = true;
    q.P_damp = Pd;
  }
  q.E_pot = 0.5 * kappa * sum_alpha2 / (D * D);

  // Contact numbers: Z over everything, Z~ over contacts whose two ends are non-rattlers.
  const std::size_t total = q.contacts[0] + q.contacts[1] + q.contacts[2];
  const std::size_t core_total = q.core_contacts[0] + q.core_contacts[1] + q.core_contacts[2];
  if (n) q.Z = 2.0 * static_cast<double>(total) / static_cast<double>(n);
  if (core[0] + core[1]) q.Z_tilde = 2.0 * static_cast<double>(core_total) / static_cast<double>(core[0] + core[1]);
  if (core[0]) {
    q.Z_tilde_LL = 2.0 * static_cast<double>(q.core_contacts[0]) / static_cast<double>(core[0]);  // eq. (4)
    q.Z_tilde_LS = static_cast<double>(q.core_contacts[1]) / static_cast<double>(core[0]);        // eq. (5)
  }
  if (core[1]) {
    q.Z_tilde_SS = 2.0 * static_cast<double>(q.core_contacts[2]) / static_cast<double>(core[1]);  // eq. (6)
    q.Z_tilde_SL = static_cast<double>(q.core_contacts[1]) / static_cast<double>(core[1]);        // eq. (7)
  }
  q_ = std::move(q);
  computed_ = true;
}

}  // namespace jamlines::analysis
