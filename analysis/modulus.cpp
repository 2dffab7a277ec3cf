// modulus: the species' fits at a transition, the derived moduli, their errors and the
// five-point cross-check.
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
  if (!(phi_j_below > 0.0) || !std::isfinite(phi_j_below))
    throw std::invalid_argument(fmt::format("phi_j_below must be > 0, got {}", phi_j_below));
  if (!(a_max > 0.0) || !std::isfinite(a_max))
    throw std::invalid_argument(fmt::format("a_max must be > 0, got {}", a_max));
  if (!(narrow_range > offset) || !std::isfinite(narrow_range))
    throw std::invalid_argument(fmt::format("narrow_range must exceed the offset, got {}", narrow_range));
  if (!(share_half_width > 0.0) || !std::isfinite(share_half_width))
    throw std::invalid_argument(fmt::format("share_half_width must be > 0, got {}", share_half_width));
  if (!(a_prior_width > 0.0) || !std::isfinite(a_prior_width))
    throw std::invalid_argument(fmt::format("a_prior_width must be > 0, got {}", a_prior_width));
  scan.validate();
}

const char* to_string(PartStatus s) {
  switch (s) {
    case PartStatus::ok:
      return "ok";
    case PartStatus::not_jammed:
      return "not-jammed";
    case PartStatus::failed:
      return "failed";
  }
  return "?";
}

std::string why_not_for_k(const PowerLawFit& f, double phi_ref, double resolution, const ModulusOptions& o) {
  if (f.status != FitStatus::converged || !f.params)
    return fmt::format("the fit is {}: {}", to_string(f.status), f.message);
  const double lo = phi_ref - o.phi_j_below, hi = phi_ref + resolution;
  if (f.params->phi_j < lo || f.params->phi_j > hi)
    return fmt::format("the fit's phi_J = {:.5f} lies outside [{:.5f}, {:.5f}] of its transition", f.params->phi_j,
                       lo, hi);
  if (f.params->a > o.a_max) return fmt::format("the fit's a = {:.3g} exceeds {}", f.params->a, o.a_max);
  return {};
}

double frame_spacing(std::span<const double> phi) {
  std::vector<double> x(phi.begin(), phi.end()), d;
  std::sort(x.begin(), x.end());
  for (std::size_t i = 1; i < x.size(); ++i)
    if (x[i] > x[i - 1]) d.push_back(x[i] - x[i - 1]);
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

const ModulusPart* ModulusReport::part(const std::string& name) const {
  for (const auto& p : parts)
    if (p.name == name) return &p;
  return nullptr;
}

namespace {

// The branch sorted by phi, each present pressure column in that order.
struct Sorted {
  std::vector<double> phi;
  std::vector<double> p, p_l, p_s, p_ll, p_ss, p_ls;  // empty when absent
};

std::vector<double> sorted_column(const std::vector<double>& v, const std::vector<std::size_t>& order,
                                  std::span<const double> phi, const char* name) {
  if (v.empty() || std::all_of(v.begin(), v.end(), [](double x) { return std::isnan(x); })) return {};
  if (v.size() != phi.size())
    throw std::invalid_argument(fmt::format("moduli: {} has {} values for {} frames", name, v.size(), phi.size()));
  std::vector<double> out;
  for (std::size_t k : order) {
    if (!std::isfinite(v[k]))
      throw std::invalid_argument(fmt::format("moduli: {} is not finite at phi = {}", name, phi[k]));
    out.push_back(v[k]);
  }
  return out;
}

Sorted sort_branch(std::span<const double> phi, const PressureParts& parts) {
  if (phi.size() < 5) throw std::invalid_argument(fmt::format("moduli: {} frames (need >= 5)", phi.size()));
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (!std::isfinite(phi[i])) throw std::invalid_argument(fmt::format("moduli: phi is not finite at entry {}", i));
  std::vector<std::size_t> order(phi.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return phi[a] < phi[b]; });
  Sorted s;
  for (std::size_t k : order) s.phi.push_back(phi[k]);
  for (std::size_t i = 1; i < s.phi.size(); ++i)
    if (!(s.phi[i] > s.phi[i - 1])) throw std::invalid_argument(fmt::format("moduli: phi = {} appears twice", s.phi[i]));
  s.p = sorted_column(parts.p, order, phi, "P");
  s.p_l = sorted_column(parts.p_l, order, phi, "P_L");
  s.p_s = sorted_column(parts.p_s, order, phi, "P_S");
  s.p_ll = sorted_column(parts.p_ll, order, phi, "P_LL");
  s.p_ss = sorted_column(parts.p_ss, order, phi, "P_SS");
  s.p_ls = sorted_column(parts.p_ls, order, phi, "P_LS");
  return s;
}

// P -> K, P_L -> K_L, ... (fmt: GCC 12 warns falsely on "K" + substr).
std::string modulus_name(const std::string& pressure) {
  return fmt::format("K{}", std::string_view(pressure).substr(1));
}

// Context of one site, shared by the parts.
struct Site {
  const std::vector<double>* phi;
  double phi_eval, resolution;
  const ModulusOptions* options;
  double ref_l, ref_s;  ///< phi_J of the transitions P_L and P_S belong to
  bool second;          ///< a second transition (P_L's fit belongs to the first)
  std::string label;
};

std::string unusable_for_k(const PowerLawFit& f, double phi_ref, const Site& s) {
  return why_not_for_k(f, phi_ref, s.resolution, *s.options);
}

// The fit-range systematic of K: half the spread of K at phi_eval over the window's fits
// that could give K themselves.
double k_systematic(const RangeScan& scan, double phi_ref, const Site& s) {
  double lo = bulk_modulus(scan.rows[*scan.chosen].fit, s.phi_eval).k;
  double hi = lo;
  for (std::size_t k : scan.window_fits()) {
    const auto& f = scan.rows[k].fit;
    if (!(f.phi_min <= s.phi_eval && s.phi_eval <= f.phi_max) || !unusable_for_k(f, phi_ref, s).empty()) continue;
    const double v = bulk_modulus(f, s.phi_eval).k;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  return 0.5 * (hi - lo);
}

void set_not_jammed(ModulusPart& part, double last_unjammed, const Site& s) {
  part.status = PartStatus::not_jammed;
  part.k = 0.0;
  part.error = {0.0, 0.0};
  part.reason = fmt::format("not jammed at phi = {:.5f}: {} <= {:g} x its largest value up to phi = {:.5f}",
                            s.phi_eval, part.pressure, s.options->scan.p_floor, last_unjammed);
}

// A part fitted on its own above phi_ref (a species, or P without species columns).
ModulusPart fit_part(const std::string& pressure, const std::vector<double>& p, double phi_ref,
                     const std::string& belongs_to, const RangeScanOptions& so, const Site& s) {
  ModulusPart part;
  part.pressure = pressure;
  part.name = modulus_name(pressure);
  part.belongs_to = belongs_to;
  part.phi_ref = phi_ref;
  part.scan = scan_fit_range(*s.phi, p, so);
  const auto& scan = *part.scan;
  if (scan.last_unjammed_phi && *scan.last_unjammed_phi >= s.phi_eval) {
    set_not_jammed(part, *scan.last_unjammed_phi, s);
    return part;
  }
  if (!scan.chosen) {
    part.reason = "no fit for K: " + scan.choice;
    return part;
  }
  const auto& f = scan.rows[*scan.chosen].fit;
  if (const auto why = unusable_for_k(f, phi_ref, s); !why.empty()) {
    part.reason = "not used for K: " + why;
    return part;
  }
  part.fit = f;
  part.status = PartStatus::ok;
  const auto v = bulk_modulus(f, s.phi_eval);
  part.k = v.k;
  part.error = {v.error, k_systematic(scan, phi_ref, s)};
  part.reason = f.interpolation() ? "from its fit, which has 4 points or fewer: an interpolation, not a fit"
                                  : "from its fit";
  return part;
}

// Fits for K start above the phi_J of the transition the part belongs to and end within
// narrow_range above the site's phi_J, so that they describe the pressure near where K is read.
RangeScanOptions scan_for(double phi_ref, const Site& s) {
  RangeScanOptions so = s.options->scan;
  so.phi_start = phi_ref;
  so.must_cover = s.phi_eval;
  so.phi_max_limit = s.phi_eval - s.options->offset + s.options->narrow_range;
  return so;
}

// Least-squares slope of y against phi over the frames with |phi - at| <= h inside [lo, hi];
// none with fewer than 3 frames.
std::optional<double> local_slope(const std::vector<double>& phi, const std::vector<double>& y, double at, double h,
                                  double lo, double hi) {
  double sx = 0.0, sy = 0.0, n = 0.0;
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (std::abs(phi[i] - at) <= h && phi[i] >= lo && phi[i] <= hi) {
      sx += phi[i];
      sy += y[i];
      n += 1.0;
    }
  if (n < 3.0) return std::nullopt;
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (std::abs(phi[i] - at) <= h && phi[i] >= lo && phi[i] <= hi) {
      sxy += (phi[i] - sx / n) * (y[i] - sy / n);
      sxx += (phi[i] - sx / n) * (phi[i] - sx / n);
    }
  return sxy / sxx;
}

// Share of a species' stiffness carried by a contact type at `at`: the ratio of the local
// slopes dP_ij/dphi and dP_species/dphi of the data near it, inside the species fit's points
// (see the file comment). Linear in the data, so the shares of a species add to 1.
std::optional<double> local_share(const std::vector<double>& phi, const std::vector<double>& p_ij,
                                  const std::vector<double>& p_sp, const PowerLawFit& f, double at, double h) {
  const auto num = local_slope(phi, p_ij, at, h, f.phi_min, f.phi_max);
  const auto den = local_slope(phi, p_sp, at, h, f.phi_min, f.phi_max);
  if (!num || !den || !(*den > 0.0)) return std::nullopt;
  return *num / *den;
}

// A sum of parts c_i K_i: statistical errors in quadrature, systematic linearly.
void combine(ModulusPart& out, const std::vector<std::pair<double, const ModulusPart*>>& terms) {
  out.k = 0.0;
  double var = 0.0, sys = 0.0;
  bool stat = true, all_unjammed = true;
  for (const auto& [c, p] : terms) {
    if (p->status == PartStatus::failed) {
      out.status = PartStatus::failed;
      out.reason = p->name + " failed: " + p->reason;
      out.k = 0.0;
      out.error = {};
      return;
    }
    all_unjammed = all_unjammed && p->status == PartStatus::not_jammed;
    out.k += c * p->k;
    sys += std::abs(c) * p->error.sys;
    if (p->error.stat) var += c * c * *p->error.stat * *p->error.stat;
    else stat = false;
  }
  out.error = {stat ? std::optional(std::sqrt(var)) : std::nullopt, sys};
  out.status = all_unjammed ? PartStatus::not_jammed : PartStatus::ok;
}

// One term c K_species of a derived part: c = the share when the species has a fit, none
// when it is not jammed (it adds 0) or failed (the part fails with it); c_curve per frame
// (empty: c everywhere).
struct Term {
  std::optional<double> c;
  const ModulusPart* species = nullptr;
  std::vector<std::optional<double>> c_curve;
};

Term term_of(const std::vector<double>& phi, const std::vector<double>& p_ij, const std::vector<double>& p_sp,
             const std::optional<ModulusPart>& sp, const Site& s) {
  if (!sp) return {};
  Term t{std::nullopt, &*sp, std::vector<std::optional<double>>(phi.size())};
  if (sp->status != PartStatus::ok) return t;
  const double h = s.options->share_half_width;
  t.c = local_share(phi, p_ij, p_sp, *sp->fit, s.phi_eval, h);
  for (std::size_t i = 0; i < phi.size(); ++i) t.c_curve[i] = local_share(phi, p_ij, p_sp, *sp->fit, phi[i], h);
  return t;
}

ModulusPart contact_part(const std::string& pressure, const std::vector<Term>& terms) {
  ModulusPart out;
  out.pressure = pressure;
  out.name = modulus_name(pressure);
  std::vector<std::pair<double, const ModulusPart*>> sum;
  std::vector<std::string> how;
  for (const auto& t : terms) {
    if (!t.species) continue;
    if (t.species->status == PartStatus::ok && !t.c) {
      out.reason = fmt::format("fewer than 3 frames of {}'s fit near phi_eval for its local share", t.species->name);
      return out;
    }
    sum.emplace_back(t.c.value_or(0.0), t.species);
    if (t.c) how.push_back(fmt::format("{:.6g} {}", *t.c, t.species->name));
  }
  combine(out, sum);
  if (out.status == PartStatus::ok) {
    out.reason = "= ";
    for (std::size_t i = 0; i < how.size(); ++i) out.reason += (i ? " + " : "") + how[i];
    out.reason += " (local shares of the species' dP/dphi)";
  } else if (out.status == PartStatus::not_jammed) {
    out.reason = "not jammed: no species carrying it is jammed at phi_eval";
  }
  return out;
}

// Five-point K on the jammed side: frames above phi_ref and above the last unjammed one
// there (P <= p_floor x max P, as in the scan), so the stencil never straddles the kink.
void add_five_point(ModulusPart& part, const std::vector<double>& phi, const std::vector<double>& p, double phi_ref,
                    const Site& s) {
  part.k_five_point.assign(phi.size(), std::nullopt);
  double pmax = 0.0;
  for (std::size_t i = 0; i < phi.size(); ++i)
    if (phi[i] > phi_ref) pmax = std::max(pmax, p[i]);
  const double floor = s.options->scan.p_floor * pmax;
  std::size_t lo = phi.size();
  for (std::size_t i = phi.size(); i-- > 0 && phi[i] > phi_ref;) {
    if (!(p[i] > floor)) break;
    lo = i;
  }
  if (phi.size() - lo < 5) return;
  const auto k5 = bulk_modulus_five_point(std::span(phi).subspan(lo), std::span(p).subspan(lo));
  for (std::size_t i = lo; i < phi.size(); ++i) part.k_five_point[i] = k5[i - lo];
  const auto it = std::upper_bound(phi.begin() + static_cast<std::ptrdiff_t>(lo), phi.end(), s.phi_eval);
  const auto j = static_cast<std::size_t>(it - phi.begin());
  if (j > lo && j < phi.size()) {
    const double t = (s.phi_eval - phi[j - 1]) / (phi[j] - phi[j - 1]);
    part.five_point_at_eval = k5[j - 1 - lo] + t * (k5[j - lo] - k5[j - 1 - lo]);
  }
}

// K(phi) of a fitted part: from its fit inside the fit's points only, 0 where its data are
// unjammed above phi_ref, NA elsewhere.
void add_fit_curve(ModulusPart& part, const std::vector<double>& phi) {
  part.k_fit.assign(phi.size(), std::nullopt);
  const auto& scan = part.scan;
  for (std::size_t i = 0; i < phi.size(); ++i) {
    if (part.fit && phi[i] >= part.fit->phi_min && phi[i] <= part.fit->phi_max)
      part.k_fit[i] = bulk_modulus(*part.fit, phi[i]).k;
    else if (scan && scan->last_unjammed_phi && phi[i] > part.phi_ref && phi[i] <= *scan->last_unjammed_phi)
      part.k_fit[i] = 0.0;
  }
}

// K(phi) of a derived part: sum of c x the species' curves (a species without a share adds
// only where its curve is 0).
void add_derived_curve(ModulusPart& part, const std::vector<Term>& terms, std::size_t n) {
  part.k_fit.assign(n, std::nullopt);
  for (std::size_t i = 0; i < n; ++i) {
    double v = 0.0;
    bool defined = true;
    for (const auto& t : terms) {
      if (!t.species) continue;
      const auto& k = t.species->k_fit[i];
      const auto c = t.c_curve.empty() ? t.c : t.c_curve[i];
      if (!k || (!c && *k != 0.0)) defined = false;
      else v += c.value_or(0.0) * *k;
    }
    if (defined) part.k_fit[i] = v;
  }
}

struct Species {
  std::optional<ModulusPart> l, s;
};

// K_L and K_S from the species' own fits (see ModulusOptions for the ranges, bound and prior).
Species fit_species(const Sorted& b, const Site& s) {
  const auto& o = *s.options;
  const std::string range = fmt::format("range by the plateau criterion among fits spanning phi_eval, phi <= phi_J + {}",
                                        o.narrow_range);
  Species sp;
  if (!b.p_l.empty()) {
    sp.l = fit_part("P_L", b.p_l, s.ref_l, s.second ? "first" : s.label, scan_for(s.ref_l, s), s);
    sp.l->fit_rule = range;
  }
  if (!b.p_s.empty()) {
    RangeScanOptions so = scan_for(s.ref_s, s);
    std::string rule = range;
    if (s.second) {
      so.fit.phi_j_min = s.ref_s - o.phi_j_below;
      rule += fmt::format(", phi_J held >= phi_J - {}", o.phi_j_below);
      if (sp.l && sp.l->fit) {
        so.fit.a_prior = GaussianPrior{sp.l->fit->params->a, o.a_prior_width};
        rule += fmt::format(", prior a ~ N(a_L = {:.4f}, {})", sp.l->fit->params->a, o.a_prior_width);
      }
    }
    sp.s = fit_part("P_S", b.p_s, s.ref_s, s.label, so, s);
    sp.s->fit_rule = rule;
  }
  if (sp.l) {
    add_fit_curve(*sp.l, *s.phi);
    add_five_point(*sp.l, *s.phi, b.p_l, s.ref_l, s);
  }
  if (sp.s) {
    add_fit_curve(*sp.s, *s.phi);
    add_five_point(*sp.s, *s.phi, b.p_s, s.ref_s, s);
  }
  return sp;
}

// K = K_L + K_S, or P's own fit when the file has no species columns.
ModulusPart total_part(const Sorted& b, const Species& sp, const Site& s) {
  if (!sp.l && !sp.s) {
    ModulusPart k = fit_part("P", b.p, s.ref_l, s.label, scan_for(s.ref_l, s), s);
    add_fit_curve(k, *s.phi);
    add_five_point(k, *s.phi, b.p, s.ref_l, s);
    return k;
  }
  const std::vector<Term> t{{sp.l ? std::optional(1.0) : std::nullopt, sp.l ? &*sp.l : nullptr, {}},
                            {sp.s ? std::optional(1.0) : std::nullopt, sp.s ? &*sp.s : nullptr, {}}};
  ModulusPart k = contact_part("P", t);
  if (k.status == PartStatus::ok) k.reason = "= K_L + K_S";
  add_derived_curve(k, t, s.phi->size());
  if (!b.p.empty()) add_five_point(k, *s.phi, b.p, s.ref_l, s);
  return k;
}

// Contact types: local shares of the species' stiffness; mixed contacts half on each species.
std::vector<ModulusPart> contact_parts(const Sorted& b, const Species& sp, const Site& s) {
  std::vector<double> half_ls(b.p_ls.size());
  for (std::size_t i = 0; i < b.p_ls.size(); ++i) half_ls[i] = 0.5 * b.p_ls[i];
  struct Contact {
    const char* pressure;
    const std::vector<double>* p;
    std::vector<Term> terms;
    double ref;
  };
  const auto& phi = *s.phi;
  std::vector<Contact> contacts;
  if (!b.p_ll.empty()) contacts.push_back({"P_LL", &b.p_ll, {term_of(phi, b.p_ll, b.p_l, sp.l, s)}, s.ref_l});
  if (!b.p_ss.empty()) contacts.push_back({"P_SS", &b.p_ss, {term_of(phi, b.p_ss, b.p_s, sp.s, s)}, s.ref_s});
  if (!b.p_ls.empty())
    contacts.push_back(
        {"P_LS", &b.p_ls, {term_of(phi, half_ls, b.p_l, sp.l, s), term_of(phi, half_ls, b.p_s, sp.s, s)}, s.ref_l});
  std::vector<ModulusPart> out;
  for (const auto& c : contacts) {
    ModulusPart part = contact_part(c.pressure, c.terms);
    for (const auto& t : c.terms)
      if (t.c) (t.species->pressure == "P_L" ? part.share_l : part.share_s) = t.c;
    add_derived_curve(part, c.terms, phi.size());
    add_five_point(part, phi, *c.p, c.ref, s);
    out.push_back(std::move(part));
  }
  return out;
}

}  // namespace

ModulusReport compute_moduli(std::span<const double> phi, const PressureParts& parts, const ModulusSite& site,
                             const ModulusOptions& options) {
  options.validate();
  if (!std::isfinite(site.phi_j) || (site.phi_j_first && !std::isfinite(*site.phi_j_first)))
    throw std::invalid_argument("moduli: the transition's phi_J is not finite");
  const Sorted b = sort_branch(phi, parts);
  ModulusReport rep;
  rep.phi = b.phi;
  rep.phi_ref = site.phi_j;
  rep.phi_eval = site.phi_j + options.offset;
  rep.resolution = frame_spacing(b.phi);
  // P_L belongs to the first transition, P_S to the site's (the same unless it is a second).
  const Site s{&rep.phi, rep.phi_eval, rep.resolution, &options, site.phi_j_first.value_or(site.phi_j), site.phi_j,
               site.phi_j_first.has_value(), site.label};
  const Species sp = fit_species(b, s);
  rep.parts.push_back(total_part(b, sp, s));
  if (sp.l) rep.parts.push_back(*sp.l);
  if (sp.s) rep.parts.push_back(*sp.s);
  for (auto& c : contact_parts(b, sp, s)) rep.parts.push_back(std::move(c));
  return rep;
}

}  // namespace jamlines::analysis
