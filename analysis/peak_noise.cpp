// peak_noise: robust noise of n from neighbour residuals, and a derivative peak's
// significance against the noise around it.
#include "analysis/peak_noise.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace jamlines::analysis {
namespace {

// r_i = (y_i - linear interpolation of its neighbours) / sqrt(1 + a^2 + b^2) for the interior
// points (index i - 1): for white noise of variance s^2 each has variance s^2.
std::vector<double> normalised_residuals(std::span<const double> x, std::span<const double> y) {
  std::vector<double> r;
  for (std::size_t i = 1; i + 1 < x.size(); ++i) {
    const double a = (x[i] - x[i - 1]) / (x[i + 1] - x[i - 1]), b = 1.0 - a;
    r.push_back(std::abs(y[i] - (b * y[i - 1] + a * y[i + 1])) / std::sqrt(1.0 + a * a + b * b));
  }
  return r;
}

// Trimmed RMS: the largest 10 % of |r| (jumps, kinks) are left out and the RMS of the rest
// is scaled to a Gaussian sigma (E[r^2 | |r| < 1.645 s] = 0.6231 s^2). Unlike the median
// of |r| it does not vanish for quantised n (n = N~/N), where most residuals are 0.
double trimmed_sigma(std::vector<double> r) {
  if (r.empty()) return 0.0;
  std::sort(r.begin(), r.end());
  const std::size_t keep = std::max<std::size_t>(1, (r.size() * 9 + 9) / 10);
  double ss = 0.0;
  for (std::size_t i = 0; i < keep; ++i) ss += r[i] * r[i];
  return std::sqrt(ss / static_cast<double>(keep) / 0.6231);
}

double weight_norm(const FivePointStencil& s) {
  double ss = 0.0;
  for (double w : s.w) ss += w * w;
  return std::sqrt(ss);
}

}  // namespace

double estimate_noise(std::span<const double> x, std::span<const double> y, double floor) {
  return std::max(trimmed_sigma(normalised_residuals(x, y)), floor);
}

BranchNoise::BranchNoise(std::span<const double> phi, std::span<const double> n,
                         std::vector<FivePointStencil> stencils, double floor)
    : phi_(phi.begin(), phi.end()),
      stencils_(std::move(stencils)),
      residual_(normalised_residuals(phi, n)),
      level_(std::max(trimmed_sigma(residual_), floor)) {}

std::vector<double> BranchNoise::derivative_noise() const {
  std::vector<double> s;
  s.reserve(stencils_.size());
  for (const auto& st : stencils_) s.push_back(level_ * weight_norm(st));
  return s;
}

// Fluctuations are not uniform along a branch (rearrangements cluster just above jamming), so
// a peak must stand out from the noise around it; but a broad jump of n is made of
// rearrangements too, and counting those (the peak itself) as noise would hide it.
double BranchNoise::local_level(std::size_t i, double window, double exclude_lo, double exclude_hi) const {
  std::vector<double> r;
  for (std::size_t j = 1; j + 1 < phi_.size(); ++j) {
    if (std::abs(phi_[j] - phi_[i]) > window || (phi_[j] >= exclude_lo && phi_[j] <= exclude_hi)) continue;
    r.push_back(residual_[j - 1]);
  }
  return r.size() >= 8 ? std::max(level_, trimmed_sigma(std::move(r))) : level_;
}

// Standard deviation of d_i - d_b for white noise of n: the two stencils may share nodes (the
// five-point derivative of noise is anti-correlated at lag 2, so this is ~1.7 x the noise of
// d_i alone for a nearby base).
double BranchNoise::difference_noise(std::size_t i, std::size_t b, double noise_n) const {
  const auto& si = stencils_[i];
  const auto& sb = stencils_[b];
  std::vector<std::pair<std::size_t, double>> w;
  for (std::size_t k = 0; k < 5; ++k) w.emplace_back(si.first + k, si.w[k]);
  for (std::size_t k = 0; k < 5; ++k) {
    const std::size_t idx = sb.first + k;
    auto it = std::find_if(w.begin(), w.end(), [&](const auto& e) { return e.first == idx; });
    if (it != w.end())
      it->second -= sb.w[k];
    else
      w.emplace_back(idx, -sb.w[k]);
  }
  double s = 0.0;
  for (const auto& e : w) s += e.second * e.second;
  return noise_n * std::sqrt(s);
}

void BranchNoise::assess(DerivativePeak& p, std::span<const double> d, double window) const {
  const std::size_t i = p.index, n = phi_.size();
  const double spacing3 = 3.0 * (phi_[std::min(i + 1, n - 1)] - phi_[i > 0 ? i - 1 : 0]) / 2.0;
  const double core = std::max({p.left_half.value_or(0.0), p.right_half.value_or(0.0), spacing3});
  const double lo = std::min(phi_[i] - core, p.left_base ? phi_[*p.left_base] : phi_[i]);
  const double hi = std::max(phi_[i] + core, p.right_base ? phi_[*p.right_base] : phi_[i]);
  p.noise_n = local_level(i, window, lo, hi);
  const auto b = p.base(d);
  p.noise = b ? difference_noise(i, *b, p.noise_n) : weight_norm(stencils_[i]) * p.noise_n;
  p.significance = p.noise > 0.0 ? p.prominence / p.noise : 0.0;
}

}  // namespace jamlines::analysis
