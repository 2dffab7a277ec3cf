// transitions: the unloading branch sorted, dn_L/dphi and dn_S/dphi with their noise, the first
// transition at the n_L peak, the second where the criterion holds, and the jammed-side values
// at each.
#include "analysis/transitions.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "analysis/derivative.hpp"

namespace jamlines::analysis {

void TransitionOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::invalid_argument(fmt::format("{} must be > 0, got {}", name, v));
  };
  positive(jammed_side_window, "jammed_side_window");
  positive(significance, "significance");
  positive(prominence_window, "prominence_window");
  second.validate();
  if (!(noise_floor_l >= 0.0) || !(noise_floor_s >= 0.0))
    throw std::invalid_argument("noise floors must be >= 0");
  if (!(duplicate_tol >= 0.0)) throw std::invalid_argument("duplicate_tol must be >= 0");
}

std::optional<JammedSideValue> jammed_side_value(std::span<const double> phi, std::span<const double> y,
                                                 double phi_j, double window, double exclude_up_to) {
  const double lower = std::max(phi_j, exclude_up_to);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  std::size_t n = 0;
  double only = 0.0;
  bool nonnegative = true;
  for (std::size_t i = 0; i < phi.size(); ++i) {
    if (!(phi[i] > lower && phi[i] <= phi_j + window) || !std::isfinite(y[i])) continue;
    nonnegative = nonnegative && y[i] >= 0.0;
    const double dx = phi[i] - phi_j;
    sx += dx;
    sy += y[i];
    sxx += dx * dx;
    sxy += dx * y[i];
    only = y[i];
    ++n;
  }
  if (n == 0) return std::nullopt;
  if (n == 1) return JammedSideValue{only, 1, false};
  const double nn = static_cast<double>(n);
  const double den = nn * sxx - sx * sx;
  if (!(den > 0.0)) return JammedSideValue{sy / nn, n, false};
  // Linear least squares y = c0 + c1 (phi - phi_J): the intercept c0 is the value at phi_J.
  const double c1 = (nn * sxy - sx * sy) / den;
  // A quantity that is >= 0 on every frame (overlaps, pressures, contact numbers) and
  // vanishes at unjamming is not carried below zero by a steep line through noisy frames.
  const double c0 = (sy - c1 * sx) / nn;
  return JammedSideValue{nonnegative ? std::max(c0, 0.0) : c0, n, true};
}

namespace {

// Which species the input holds; throws for mismatched lengths, non-finite phi, or a present
// n column with a non-finite entry.
struct Species {
  bool l = false, s = false;
};

Species check_input(const TransitionInput& in) {
  const std::size_t n = in.phi.size();
  auto check_len = [&](const std::vector<double>& v, const std::string& name, bool optional) {
    if (optional && v.empty()) return;
    if (v.size() != n)
      throw std::invalid_argument(fmt::format("transitions: {} has {} values for {} frames", name, v.size(), n));
  };
  check_len(in.n_l, "n_L", true);
  check_len(in.n_s, "n_S", true);
  check_len(in.time, "time", true);
  check_len(in.e_kin, "E_kin", true);
  check_len(in.e_pot, "E_pot", true);
  for (const auto& [name, v] : in.quantities) check_len(v, name, false);
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(in.phi[i]))
      throw std::invalid_argument(fmt::format("transitions: phi is not finite at entry {}", i));
  // A species is absent when its column is empty or NaN throughout.
  auto present = [&](const std::vector<double>& v, const char* name) {
    if (std::all_of(v.begin(), v.end(), [](double t) { return std::isnan(t); })) return false;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        throw std::invalid_argument(fmt::format("transitions: {} is not finite at entry {}", name, i));
    return true;
  };
  const Species sp{present(in.n_l, "n_L"), present(in.n_s, "n_S")};
  if (!sp.l && !sp.s) throw std::invalid_argument("transitions: neither n_L nor n_S is given");
  return sp;
}

// Frame indices sorted by phi (the unloading branch runs downwards in time), repeated states
// (phi within tol of the previous kept one) dropped.
std::vector<std::size_t> sorted_distinct(const std::vector<double>& phi, double tol) {
  std::vector<std::size_t> order(phi.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return phi[a] < phi[b]; });
  std::vector<std::size_t> keep;
  for (std::size_t k : order)
    if (keep.empty() || phi[k] - phi[keep.back()] > tol) keep.push_back(k);
  if (keep.size() < 5)
    throw std::invalid_argument(
        fmt::format("transitions: {} distinct unloading frames, need at least 5", keep.size()));
  return keep;
}

std::vector<double> gather(const std::vector<double>& v, const std::vector<std::size_t>& keep) {
  std::vector<double> o;
  if (v.empty()) return o;
  o.reserve(keep.size());
  for (std::size_t k : keep) o.push_back(v[k]);
  return o;
}

// One species on the sorted branch: n, dn/dphi and the noise model.
struct SpeciesCurve {
  std::vector<double> n, d;
  BranchNoise noise;
};

SpeciesCurve species_curve(const std::vector<double>& phi, const std::vector<FivePointStencil>& stencils,
                           std::vector<double> n, double floor) {
  auto d = apply_stencils(stencils, n);
  BranchNoise noise(phi, n, stencils, floor);
  return SpeciesCurve{std::move(n), std::move(d), std::move(noise)};
}

DerivativePeak assessed_peak(const std::vector<double>& phi, const SpeciesCurve& c, std::size_t i,
                             double window) {
  auto p = peak_geometry(phi, c.d, i, window);
  c.noise.assess(p, c.d, window);
  return p;
}

// One species: its curve, the global maximum of dn/dphi and the significant local maxima.
struct SpeciesAnalysis {
  SpeciesCurve curve;
  DerivativePeak main;
  std::vector<DerivativePeak> peaks;
};

SpeciesAnalysis analyse_species(const std::vector<double>& phi, const std::vector<FivePointStencil>& stencils,
                                std::vector<double> n, double floor, const TransitionOptions& o) {
  auto c = species_curve(phi, stencils, std::move(n), floor);
  auto main = assessed_peak(phi, c, global_maximum(c.d), o.prominence_window);
  std::vector<DerivativePeak> peaks;
  for (std::size_t i : local_maxima(c.d)) {
    auto p = assessed_peak(phi, c, i, o.prominence_window);
    if (p.significance >= o.significance) peaks.push_back(p);
  }
  return SpeciesAnalysis{std::move(c), main, std::move(peaks)};
}

void report(const SpeciesAnalysis& a, std::vector<double>& dn, std::vector<double>& noise_dn, double& noise_n,
            std::optional<DerivativePeak>& main, std::vector<DerivativePeak>& peaks) {
  dn = a.curve.d;
  noise_dn = a.curve.noise.derivative_noise();
  noise_n = a.curve.noise.level();
  main = a.main;
  peaks = a.peaks;
}

// Everything reported at one transition, from the sorted branch.
struct SortedBranch {
  std::vector<double> phi, time, e_kin, e_pot;
  std::vector<std::pair<std::string, std::vector<double>>> quantities;
};

Transition make_transition(const SortedBranch& b, const std::string& species, const DerivativePeak& p,
                           double window) {
  Transition t;
  t.species = species;
  t.peak = p;
  t.phi_j = p.phi;
  t.window_inside_jump = !p.right_half || *p.right_half > 0.5 * window;
  // The peak's grid frame is mid-jump: never part of the jammed side, even when the refined
  // phi_J lies just below it.
  const double exclude = p.phi_grid;
  for (const auto& [name, v] : b.quantities)
    t.at.emplace_back(name, jammed_side_value(b.phi, v, t.phi_j, window, exclude));
  const auto upper = [&](double x) {
    return static_cast<std::size_t>(std::upper_bound(b.phi.begin(), b.phi.end(), x) - b.phi.begin());
  };
  const std::size_t bracket = upper(t.phi_j);
  if (!b.time.empty() && bracket > 0 && bracket < b.phi.size()) {
    const double s = (t.phi_j - b.phi[bracket - 1]) / (b.phi[bracket] - b.phi[bracket - 1]);
    t.time = b.time[bracket - 1] + s * (b.time[bracket] - b.time[bracket - 1]);
  }
  const std::size_t above = upper(std::max(t.phi_j, exclude));  // first jammed-side frame
  if (!b.e_kin.empty() && !b.e_pot.empty() && above < b.phi.size() && std::isfinite(b.e_kin[above]) &&
      std::isfinite(b.e_pot[above]) && b.e_pot[above] > 0.0) {
    t.energy_ratio = b.e_kin[above] / b.e_pot[above];
    t.energy_ratio_phi = b.phi[above];
  }
  return t;
}

// The candidates for a second transition: every local maximum of dn_S/dphi above phi_J1.
SecondTransitionCheck second_transition(const std::vector<double>& phi, const SpeciesCurve& cl,
                                        const SpeciesCurve& cs, const DerivativePeak& first,
                                        const TransitionOptions& o) {
  SecondTransitionInput in{phi, cl.n, cs.n, cs.d, first, {}, o.significance};
  for (std::size_t i : local_maxima(cs.d))
    if (phi[i] > first.phi) in.candidates.push_back(assessed_peak(phi, cs, i, o.prominence_window));
  return judge_second_transition(in, o.second);
}

}  // namespace

TransitionResult find_transitions(const TransitionInput& in, const TransitionOptions& options) {
  options.validate();
  const Species species = check_input(in);
  const auto keep = sorted_distinct(in.phi, options.duplicate_tol);
  TransitionResult res;
  res.duplicates_dropped = in.phi.size() - keep.size();
  SortedBranch b{gather(in.phi, keep), gather(in.time, keep), gather(in.e_kin, keep), gather(in.e_pot, keep), {}};
  for (const auto& [name, v] : in.quantities) b.quantities.emplace_back(name, gather(v, keep));
  res.phi = b.phi;

  // Derivatives, their noise and their peaks per species.
  const auto stencils = five_point_stencils(b.phi);
  std::optional<SpeciesAnalysis> al, as;
  if (species.l) {
    al = analyse_species(b.phi, stencils, gather(in.n_l, keep), options.noise_floor_l, options);
    report(*al, res.dn_l, res.noise_dn_l, res.noise_n_l, res.main_l, res.peaks_l);
  }
  if (species.s) {
    as = analyse_species(b.phi, stencils, gather(in.n_s, keep), options.noise_floor_s, options);
    report(*as, res.dn_s, res.noise_dn_s, res.noise_n_s, res.main_s, res.peaks_s);
  }

  // The first transition: the n_L peak (the n_S peak with small particles only).
  res.first = al ? make_transition(b, "L", al->main, options.jammed_side_window)
                 : make_transition(b, "S", as->main, options.jammed_side_window);
  if (!al || !as) {
    res.second_verdict = "no second transition: one species only";
    res.second_check.verdict = res.second_verdict;
    return res;
  }
  res.second_check = second_transition(b.phi, al->curve, as->curve, al->main, options);
  res.second_verdict = res.second_check.verdict;
  if (res.second_check.found)
    res.second = make_transition(b, "S", res.second_check.candidate->peak, options.jammed_side_window);
  return res;
}

}  // namespace jamlines::analysis
