// protocol: phase boundaries in steps, the box-scale law of each phase, frame targets.
#include "producer/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <numbers>
#include <stdexcept>

namespace jamlines::producer {

void default_phi_range(const Scene& scene, double& phi0, double& phimax) {
  // Paper Fig. 2: (0.60, 0.82) for delta = 0.41 and 0.73, (0.70, 0.95) for delta = 0.15.
  // A scene of one species is monodisperse whatever delta says.
  const bool mono = scene.n_large == 0 || scene.n_small == 0;
  if (!mono && scene.delta < 0.25) {
    phi0 = 0.70;
    phimax = 0.95;
  } else {
    phi0 = 0.60;
    phimax = 0.82;
  }
}

namespace {
std::int64_t steps_of(double duration, double dt, const char* name) {
  const double s = std::round(duration / dt);
  if (!(s < 4.0e18)) throw std::invalid_argument(fmt::format("{} = {} gives too many steps", name, duration));
  return static_cast<std::int64_t>(s);
}
}  // namespace

ProtocolParams ProtocolParams::resolved(const Scene& scene) const {
  ProtocolParams p = *this;
  double d0 = 0.0, dm = 0.0;
  default_phi_range(scene, d0, dm);
  if (std::isnan(p.phi0)) p.phi0 = d0;
  if (std::isnan(p.phimax)) p.phimax = dm;
  return p;
}

void ProtocolParams::validate(const Scene& scene) const {
  const ProtocolParams p = resolved(scene);
  auto finite = [](double v) { return std::isfinite(v); };
  if (!(p.phi_ini > 0.0 && p.phi_ini < 1.0))
    throw std::invalid_argument(fmt::format("--phi-ini must be in (0, 1), got {}", p.phi_ini));
  if (!(p.phi0 > p.phi_ini && p.phi0 < 1.0))
    throw std::invalid_argument(fmt::format("--phi0 must be in (phi_ini = {}, 1), got {}", p.phi_ini, p.phi0));
  if (!(p.phimax > p.phi_ini && p.phimax < 1.0))
    throw std::invalid_argument(fmt::format("--phimax must be in (phi_ini = {}, 1), got {}", p.phi_ini, p.phimax));
  if (!(p.phimax > p.phi0))
    throw std::invalid_argument(fmt::format("--phimax must be > --phi0 = {}, got {}", p.phi0, p.phimax));
  if (!(p.t_initial >= 0.0 && finite(p.t_initial)))
    throw std::invalid_argument(fmt::format("--t-initial must be >= 0, got {}", p.t_initial));
  if (!(p.t_compression > 0.0 && finite(p.t_compression)))
    throw std::invalid_argument(fmt::format("--t-compression must be > 0, got {}", p.t_compression));
  if (!(p.t_relaxation >= 0.0 && finite(p.t_relaxation)))
    throw std::invalid_argument(fmt::format("--t-relaxation must be >= 0, got {}", p.t_relaxation));
  if (!(p.period > 0.0 && finite(p.period)))
    throw std::invalid_argument(fmt::format("--period must be > 0, got {}", p.period));
  if (!(p.loading_fraction > 0.0 && p.loading_fraction <= 1.0))
    throw std::invalid_argument(fmt::format("--loading-fraction must be in (0, 1], got {}", p.loading_fraction));
  if (!(p.time_scale > 0.0 && finite(p.time_scale)))
    throw std::invalid_argument(fmt::format("--time-scale must be > 0, got {}", p.time_scale));
  if (!(p.dphi > 0.0 && p.dphi <= p.phimax - p.phi0))
    throw std::invalid_argument(
        fmt::format("--dphi must be in (0, phimax - phi0 = {}], got {}", p.phimax - p.phi0, p.dphi));
  if (!(p.trace_interval > 0.0 && finite(p.trace_interval)))
    throw std::invalid_argument(fmt::format("--trace-interval must be > 0, got {}", p.trace_interval));
}

Protocol::Protocol(const ProtocolParams& params, const Scene& scene, double dt) : p_(params.resolved(scene)), dt_(dt) {
  if (!(dt > 0.0 && std::isfinite(dt))) throw std::invalid_argument("time step must be > 0");

  const double ts = p_.time_scale;
  const std::int64_t n_ini = steps_of(ts * p_.t_initial, dt, "t_initial");
  const std::int64_t n_comp = std::max<std::int64_t>(1, steps_of(ts * p_.t_compression, dt, "t_compression"));
  const std::int64_t n_rel = steps_of(ts * p_.t_relaxation, dt, "t_relaxation");
  // An even number of steps per period, so that phimax falls exactly on a step.
  const std::int64_t n_per = std::max<std::int64_t>(2, 2 * steps_of(0.5 * ts * p_.period, dt, "period"));
  s_[0] = 0;
  s_[1] = n_ini;
  s_[2] = s_[1] + n_comp;
  s_[3] = s_[2] + n_rel;
  const auto n_load =
      std::max<std::int64_t>(1, std::llround(p_.loading_fraction * static_cast<double>(n_per / 2)));
  s_[4] = s_[3] + n_load;
  s_[5] = s_[4] + n_per / 2;
  if (s_[5] > (std::int64_t{1} << 62)) throw std::invalid_argument("the protocol needs more than 2^62 steps");
  trace_every_ = std::max<std::int64_t>(1, steps_of(ts * p_.trace_interval, dt, "--trace-interval"));
  scale0_ = scale_of_phi(p_.phi0);
  scalef_ = scale_of_phi(p_.phimax);
  targets_ = 0;
  while (p_.phi0 + static_cast<double>(targets_ + 1) * p_.dphi < p_.phimax - 1e-9 * p_.dphi) ++targets_;
}

std::size_t Protocol::index(Phase ph) {
  const int c = static_cast<int>(ph);
  if (c < 0 || c > 4) throw std::invalid_argument("Protocol: no such phase");
  return static_cast<std::size_t>(c);
}

Phase Protocol::phase_of(std::int64_t k) const {
  for (int p = 0; p < 5; ++p)
    if (k <= s_[p + 1]) return static_cast<Phase>(p);
  return Phase::Unloading;
}

std::int64_t Protocol::targets_reached(std::int64_t k) const {
  const Phase ph = phase_of(k);
  if (ph != Phase::Loading && ph != Phase::Unloading) return 0;
  const double phi = phi_at(static_cast<double>(k));
  const bool up = ph == Phase::Loading;
  // Target m: phi0 + m dphi (loading), phimax - m dphi (unloading), 1 <= m <= targets_.
  auto reached = [&](std::int64_t m) {
    const double t = up ? p_.phi0 + static_cast<double>(m) * p_.dphi : p_.phimax - static_cast<double>(m) * p_.dphi;
    return up ? phi >= t : phi <= t;
  };
  const double guess = up ? (phi - p_.phi0) / p_.dphi : (p_.phimax - phi) / p_.dphi;
  std::int64_t m = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(guess)), 0, targets_);
  while (m < targets_ && reached(m + 1)) ++m;
  while (m > 0 && !reached(m)) --m;
  return m;
}

bool Protocol::writes_frame(std::int64_t k) const {
  for (int p = 0; p < 5; ++p)
    if (k == s_[p + 1]) return true;
  const Phase ph = phase_of(k);
  if (ph != Phase::Loading && ph != Phase::Unloading) return false;
  return k > begin(ph) + 1 ? targets_reached(k) > targets_reached(k - 1) : targets_reached(k) > 0;
}

double Protocol::scale_of_phi(double phi) const { return std::cbrt(p_.phi_ini / phi); }

double Protocol::phi_at(double k) const {
  const double s = scale(k);
  return p_.phi_ini / (s * s * s);
}

double Protocol::scale(double k) const {
  const auto s = [this](int i) { return static_cast<double>(s_[i]); };
  if (k <= s(1)) return 1.0;
  if (k <= s(2)) {  // smooth half cosine from 1 to scale0 (no jerk at either end)
    const double u = (k - s(1)) / (s(2) - s(1));
    return scale0_ + 0.5 * (1.0 - scale0_) * (1.0 + std::cos(std::numbers::pi * u));
  }
  if (k <= s(3)) return scale0_;
  if (k <= s(5)) {  // paper eq. (1): L(t) = L_f + (L_0 - L_f)/2 (1 + cos(2 pi (t - t0) / T))
    const double u = cycle_position(k);
    return scalef_ + 0.5 * (scale0_ - scalef_) * (1.0 + std::cos(2.0 * std::numbers::pi * u));
  }
  return scale0_;
}

double Protocol::max_cycle_strain_per_step() const {
  double m = 0.0;
  const auto a = static_cast<double>(s_[3]), b = static_cast<double>(s_[5]);
  for (int i = 1; i < 256; ++i) m = std::max(m, std::abs(rate(a + (b - a) * i / 256.0)) * dt_);
  return m;
}

double Protocol::cycle_position(double k) const {
  const auto s = [this](int i) { return static_cast<double>(s_[i]); };
  if (s_[4] - s_[3] == s_[5] - s_[4]) return (k - s(3)) / (s(5) - s(3));  // the paper's cycle, as always
  return k <= s(4) ? 0.5 * (k - s(3)) / (s(4) - s(3)) : 0.5 + 0.5 * (k - s(4)) / (s(5) - s(4));
}

double Protocol::cycle_speed(double k) const {
  const auto s = [this](int i) { return static_cast<double>(s_[i]); };
  if (s_[4] - s_[3] == s_[5] - s_[4]) return 1.0 / (s(5) - s(3));
  return k <= s(4) ? 0.5 / (s(4) - s(3)) : 0.5 / (s(5) - s(4));
}

double Protocol::rate(double k) const {
  const auto s = [this](int i) { return static_cast<double>(s_[i]); };
  double dscale_dk = 0.0;
  if (k > s(1) && k <= s(2)) {
    const double len = s(2) - s(1);
    dscale_dk = -0.5 * (1.0 - scale0_) * std::sin(std::numbers::pi * (k - s(1)) / len) * std::numbers::pi / len;
  } else if (k > s(3) && k <= s(5) && s_[4] - s_[3] == s_[5] - s_[4]) {  // the paper's cycle, as always
    const double len = s(5) - s(3);
    dscale_dk =
        -0.5 * (scale0_ - scalef_) * std::sin(2.0 * std::numbers::pi * (k - s(3)) / len) * 2.0 * std::numbers::pi / len;
  } else if (k > s(3) && k <= s(5)) {
    dscale_dk = -0.5 * (scale0_ - scalef_) * std::sin(2.0 * std::numbers::pi * cycle_position(k)) * 2.0 *
                std::numbers::pi * cycle_speed(k);
  }
  return dscale_dk / dt_ / scale(k);
}

}  // namespace jamlines::producer
