#include "analysis/bond_order.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

namespace jamlines::analysis {

void BondOrderOptions::validate() const {
  if (!(l >= 1 && l <= 12)) throw std::invalid_argument(fmt::format("bond order: l must be in [1, 12], got {}", l));
  if (!(ordered_above > -1.0 && ordered_above < 1.0))
    throw std::invalid_argument(fmt::format("bond order: ordered_above must be in (-1, 1), got {}", ordered_above));
  if (min_ordered < 1)
    throw std::invalid_argument(fmt::format("bond order: min_ordered must be >= 1, got {}", min_ordered));
}

namespace {

// Y_lm(n) for m = 0 .. l (Y_l,-m = (-1)^m conj Y_lm carries the rest): the associated Legendre
// functions by their standard upward recurrences in l, e^{i m phi} sin^m theta as the powers
// of n_x + i n_y, so that no trigonometric function is evaluated per contact.
class Harmonics {
 public:
  explicit Harmonics(int l) : l_(l), norm_(static_cast<std::size_t>(l + 1)), y_(static_cast<std::size_t>(l + 1)) {
    for (int m = 0; m <= l; ++m)
      norm_[static_cast<std::size_t>(m)] =
          std::sqrt((2.0 * l + 1.0) / (4.0 * std::numbers::pi) * std::exp(std::lgamma(l - m + 1.0) - std::lgamma(l + m + 1.0)));
  }
  const std::vector<std::complex<double>>& operator()(const Vec3& n) {
    const double x = n[2];
    const std::complex<double> e(n[0], n[1]);  // sin(theta) e^{i phi}
    std::complex<double> em(1.0, 0.0);          // its m-th power
    double pmm = 1.0;                           // P_m^m / sin^m(theta) = (-1)^m (2m-1)!!
    for (int m = 0; m <= l_; ++m) {
      if (m > 0) {
        pmm *= -(2.0 * m - 1.0);
        em *= e;
      }
      // P_l^m / sin^m from P_m^m / sin^m upward in l (the sin^m factor is in em).
      double p_prev = pmm, p = pmm;
      if (l_ > m) {
        p = x * (2.0 * m + 1.0) * pmm;
        for (int ll = m + 2; ll <= l_; ++ll) {
          const double next = (x * (2.0 * ll - 1.0) * p - (ll + m - 1.0) * p_prev) / (ll - m);
          p_prev = p;
          p = next;
        }
      }
      y_[static_cast<std::size_t>(m)] = norm_[static_cast<std::size_t>(m)] * p * em;
    }
    return y_;
  }

 private:
  int l_;
  std::vector<double> norm_;
  std::vector<std::complex<double>> y_;
};

// sum over m = -l .. l of a_m conj(b_m), from the m >= 0 halves.
double dot(const std::complex<double>* a, const std::complex<double>* b, std::size_t size) {
  double s = (a[0] * std::conj(b[0])).real();
  for (std::size_t k = 1; k < size; ++k) s += 2.0 * (a[k] * std::conj(b[k])).real();
  return s;
}

}  // namespace

BondOrder bond_order(const ContactNetwork& network, std::span<const Species> species, PairType type, Species of,
                     const BondOrderOptions& options) {
  options.validate();
  const std::size_t n = network.particle_count();
  if (species.size() != n)
    throw std::invalid_argument(fmt::format("bond order: {} species for {} particles", species.size(), n));
  const std::size_t size = static_cast<std::size_t>(options.l + 1);  // m = 0 .. l
  // Phase 1: the sum of Y_lm per particle and over every contact of the type.
  std::vector<std::complex<double>> q(n * size);
  std::vector<int> count(n, 0);
  Harmonics harmonics(options.l);
  std::vector<std::complex<double>> total(size);
  BondOrder out;
  for (const Contact& c : network.contacts()) {
    if (c.type != type) continue;
    const auto& y = harmonics(c.normal);
    for (std::size_t k = 0; k < size; ++k) {
      q[c.i * size + k] += y[k];
      q[c.j * size + k] += y[k];
      total[k] += y[k];
    }
    ++count[c.i];
    ++count[c.j];
    ++out.bonds;
  }
  std::size_t members = 0;
  for (std::size_t i = 0; i < n; ++i) members += species[i] == of;
  if (members == 0) return out;
  out.crystal_fraction = 0.0;
  if (out.bonds == 0) return out;
  const double scale = std::sqrt(4.0 * std::numbers::pi / (2.0 * options.l + 1.0));
  out.Q_global = scale * std::sqrt(dot(total.data(), total.data(), size)) / static_cast<double>(out.bonds);
  // Phase 2: each particle's q_lm normalised, then the contacts whose ends agree.
  for (std::size_t i = 0; i < n; ++i) {
    const double norm = std::sqrt(dot(&q[i * size], &q[i * size], size));
    if (norm > 0.0)
      for (std::size_t k = 0; k < size; ++k) q[i * size + k] /= norm;
  }
  std::vector<int> ordered(n, 0);
  for (const Contact& c : network.contacts()) {
    if (c.type != type) continue;
    if (dot(&q[c.i * size], &q[c.j * size], size) > options.ordered_above) {
      ++ordered[c.i];
      ++ordered[c.j];
    }
  }
  std::size_t crystal = 0;
  for (std::size_t i = 0; i < n; ++i) crystal += species[i] == of && ordered[i] >= options.min_ordered;
  out.crystal_fraction = static_cast<double>(crystal) / static_cast<double>(members);
  return out;
}

}  // namespace jamlines::analysis
