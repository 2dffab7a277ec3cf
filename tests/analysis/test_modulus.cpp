// modulus: K = phi P0 a (phi - phi_J)^(a-1) with propagated errors, the five-point
// cross-check, and the moduli at a transition: the sums to round-off, the errors with their
// fit-range part, the refusals (outside the data, outside the transition), and the second
// transition as the paper reads it (Sec. V, Appendix C, Fig. 14).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <stdexcept>
#include <vector>

#include "analysis/modulus.hpp"
#include "power_law_fixtures.hpp"

using namespace jamlines::analysis;

namespace {
PowerLawFit fit_with(PowerLawParams q, std::optional<Eigen::Matrix3d> cov) {
  PowerLawFit f;
  f.status = FitStatus::converged;
  f.params = q;
  f.covariance = cov;
  return f;
}
}  // namespace

TEST(BulkModulus, HandValue) {
  // phi = 0.655, phi_J = 0.645, a = 1.25, P0 = 2.5: K = 0.655 * 2.5 * 1.25 * 0.01^0.25.
  const auto v = bulk_modulus(fit_with({0.645, 1.25, 2.5}, std::nullopt), 0.655);
  EXPECT_TRUE(v.jammed);
  EXPECT_NEAR(v.k, 0.655 * 2.5 * 1.25 * std::pow(0.01, 0.25), 1e-14);
  EXPECT_NEAR(v.k, 0.6472787, 1e-6);
  EXPECT_FALSE(v.error);  // no covariance, no error
  // At or below phi_J a part carries no stiffness.
  const auto u = bulk_modulus(fit_with({0.645, 1.25, 2.5}, std::nullopt), 0.640);
  EXPECT_FALSE(u.jammed);
  EXPECT_EQ(u.k, 0.0);
  PowerLawFit none;
  EXPECT_THROW(bulk_modulus(none, 0.7), std::invalid_argument);
}

TEST(BulkModulus, ErrorIsTheLinearPropagationOfTheCovariance) {
  const PowerLawParams q{0.645, 1.25, 2.5};
  Eigen::Matrix3d c;
  c << 4e-8, -2e-6, -5e-5,  //
      -2e-6, 4e-4, 6e-3,    //
      -5e-5, 6e-3, 0.1;
  const double phi = 0.655;
  const auto v = bulk_modulus(fit_with(q, c), phi);
  ASSERT_TRUE(v.error);
  // Gradient by central differences.
  auto K = [&](PowerLawParams p) { return phi * p.p0 * p.a * std::pow(phi - p.phi_j, p.a - 1); };
  Eigen::Vector3d g;
  const double h[3] = {1e-7, 1e-6, 1e-6};
  for (int k = 0; k < 3; ++k) {
    PowerLawParams up = q, dn = q;
    double* pu = k == 0 ? &up.phi_j : k == 1 ? &up.a : &up.p0;
    double* pd = k == 0 ? &dn.phi_j : k == 1 ? &dn.a : &dn.p0;
    *pu += h[k];
    *pd -= h[k];
    g[k] = (K(up) - K(dn)) / (2 * h[k]);
  }
  EXPECT_NEAR(*v.error, std::sqrt(g.dot(c * g)), 1e-6 * *v.error);
}

TEST(BulkModulus, FivePointMatchesTheAnalyticDerivative) {
  const PowerLawParams q{0.645, 1.25, 2.5};
  std::vector<double> phi, p;
  for (double t = 0.655; t <= 0.70; t += 1e-3) {
    phi.push_back(t);
    p.push_back(power_law(q, t));
  }
  const auto k = bulk_modulus_five_point(phi, p);
  for (std::size_t i = 0; i < phi.size(); ++i) {
    const double exact = phi[i] * q.p0 * q.a * std::pow(phi[i] - q.phi_j, q.a - 1);
    const bool one_sided = i < 2 || i + 2 >= phi.size();  // larger error constant
    EXPECT_NEAR(k[i], exact, (one_sided ? 3e-5 : 3e-6) * exact) << i;
  }
}

namespace {
double pos(double x) {
  return x > 0 ? x : 0.0;
}

// A decompression branch (descending phi, as in a file) of contact-type pressures
// P_ij = c_ij (phi - j_ij)^a_ij with relative noise; species pressures by the half rule.
struct Law {
  double c, j, a;
};
struct Branch {
  std::vector<double> phi;
  PressureParts parts;
};
Branch branch(double from, double to, Law ll, Law ls, Law ss, double noise = 0.0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Branch b;
  auto law = [&](const Law& l, double t) { return l.c * std::pow(pos(t - l.j), l.a) * (1 + noise * g(rng)); };
  for (double t = to; t >= from - 1e-12; t -= 1e-3) {
    b.phi.push_back(t);
    const double pll = law(ll, t), pls = law(ls, t), pss = law(ss, t);
    b.parts.p_ll.push_back(pll);
    b.parts.p_ls.push_back(pls);
    b.parts.p_ss.push_back(pss);
    b.parts.p_l.push_back(pll + pls / 2);
    b.parts.p_s.push_back(pss + pls / 2);
    b.parts.p.push_back(pll + pls + pss);
  }
  return b;
}
// K = phi dP/dphi of the exact laws at phi.
double exact_k(const std::vector<std::pair<double, Law>>& terms, double phi) {
  double k = 0.0;
  for (const auto& [w, l] : terms)
    if (phi > l.j) k += w * phi * l.c * l.a * std::pow(phi - l.j, l.a - 1);
  return k;
}
const ModulusPart& part(const ModulusReport& r, const std::string& name) {
  const auto* p = r.part(name);
  if (!p) throw std::runtime_error("no part " + name);
  return *p;
}
}  // namespace

TEST(Moduli, OneTransitionPartsAgreeWithTheTruthAndTheFivePoint) {
  // Both species jam together at 0.645 with the same exponent: every modulus is exact.
  const Law ll{1.5, 0.645, 1.2}, ls{1.0, 0.645, 1.2}, ss{0.3, 0.645, 1.2};
  const auto b = branch(0.62, 0.75, ll, ls, ss);
  const auto rep = compute_moduli(b.phi, b.parts, {0.6452});
  EXPECT_NEAR(rep.phi_eval, 0.6552, 1e-12);
  EXPECT_NEAR(rep.resolution, 1e-3, 1e-9);
  for (const auto& [name, terms] : std::vector<std::pair<std::string, std::vector<std::pair<double, Law>>>>{
           {"K", {{1, ll}, {1, ls}, {1, ss}}},
           {"K_L", {{1, ll}, {0.5, ls}}},
           {"K_S", {{1, ss}, {0.5, ls}}},
           {"K_LL", {{1, ll}}},
           {"K_SS", {{1, ss}}},
           {"K_LS", {{1, ls}}}}) {
    const auto& p = part(rep, name);
    ASSERT_EQ(p.status, PartStatus::ok) << name << ": " << p.reason;
    const double k = exact_k(terms, rep.phi_eval);
    EXPECT_NEAR(p.k, k, 1e-6 * k) << name;
    ASSERT_TRUE(p.five_point_at_eval) << name;
    EXPECT_NEAR(*p.five_point_at_eval, k, 2e-3 * k) << name;
  }
  // The species' fits belong to this transition; the curve is defined above phi_ref only.
  EXPECT_EQ(part(rep, "K_L").belongs_to, "first");
  for (std::size_t i = 0; i < rep.phi.size(); ++i)
    if (rep.phi[i] <= 0.6452) {
      EXPECT_FALSE(part(rep, "K").k_fit[i] && *part(rep, "K").k_fit[i] != 0.0) << rep.phi[i];
      EXPECT_FALSE(part(rep, "K").k_five_point[i]);
    }
}

TEST(Moduli, SumsHoldToRoundOff) {
  // Different onsets and exponents per contact type, with noise: no single power law fits
  // P, yet K = K_L + K_S = K_LL + K_SS + K_LS to round-off.
  const auto b = branch(0.62, 0.80, {1.5, 0.645, 1.15}, {1.0, 0.643, 1.35}, {0.3, 0.640, 1.5}, 2e-3, 7);
  const auto rep = compute_moduli(b.phi, b.parts, {0.645});
  const auto &k = part(rep, "K"), &kl = part(rep, "K_L"), &ks = part(rep, "K_S");
  const auto &kll = part(rep, "K_LL"), &kss = part(rep, "K_SS"), &kls = part(rep, "K_LS");
  for (const auto* p : {&k, &kl, &ks, &kll, &kss, &kls}) ASSERT_EQ(p->status, PartStatus::ok) << p->name << ": " << p->reason;
  EXPECT_NEAR(kl.k + ks.k, k.k, 1e-13 * k.k);
  EXPECT_NEAR(kll.k + kss.k + kls.k, k.k, 1e-12 * k.k);
  ASSERT_TRUE(kll.share_l && kls.share_l && kls.share_s && kss.share_s);
  EXPECT_NEAR(*kll.share_l + *kls.share_l, 1.0, 1e-12);
  EXPECT_NEAR(*kss.share_s + *kls.share_s, 1.0, 1e-12);
  // The same along the curves.
  for (std::size_t i = 0; i < rep.phi.size(); ++i)
    if (k.k_fit[i] && kl.k_fit[i] && ks.k_fit[i] && kll.k_fit[i] && kss.k_fit[i] && kls.k_fit[i]) {
      EXPECT_NEAR(*kl.k_fit[i] + *ks.k_fit[i], *k.k_fit[i], 1e-12 * (1 + *k.k_fit[i]));
      EXPECT_NEAR(*kll.k_fit[i] + *kss.k_fit[i] + *kls.k_fit[i], *k.k_fit[i], 1e-12 * (1 + *k.k_fit[i]));
    }
}

TEST(Moduli, ErrorsIncludeTheFitRangeSystematic) {
  // A law that stiffens away from phi_J: the fit ranges of the plateau disagree on K by more
  // than the covariance says; the quoted error holds both.
  Branch b;
  for (double t = 0.745; t >= 0.62 - 1e-12; t -= 1e-3) {
    const double d = pos(t - 0.645);
    b.phi.push_back(t);
    b.parts.p_l.push_back(2.5 * std::pow(d, 1.25) * std::pow(1 + std::pow(d / 0.03, 2), 0.5));
  }
  const auto rep = compute_moduli(b.phi, b.parts, {0.645});
  const auto& k = part(rep, "K_L");
  ASSERT_EQ(k.status, PartStatus::ok) << k.reason;
  ASSERT_TRUE(k.error.stat && k.error.total());
  EXPECT_GT(k.error.sys, 0.0);
  EXPECT_GT(k.error.sys, *k.error.stat);  // noise-free data: the range is the whole error
  EXPECT_NEAR(*k.error.total(), std::hypot(*k.error.stat, k.error.sys), 1e-15);
  // K sums the species: its systematic part is theirs (one species here).
  EXPECT_DOUBLE_EQ(part(rep, "K").error.sys, k.error.sys);
  // The systematic is the spread of K at phi_eval over the window's fits that could give K
  // themselves (spanning phi_eval, phi_J within [0.625, 0.646], a <= 3).
  const auto& scan = *k.scan;
  double lo = 1e9, hi = -1e9;
  std::size_t n = 0;
  for (std::size_t i : scan.window_fits()) {
    const auto& f = scan.rows[i].fit;
    if (f.phi_max < rep.phi_eval || f.params->phi_j < 0.625 || f.params->phi_j > 0.646 || f.params->a > 3) continue;
    ++n;
    const double v = bulk_modulus(f, rep.phi_eval).k;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_GE(n, 3u);
  EXPECT_NEAR(k.error.sys, 0.5 * (hi - lo), 1e-12);
}

TEST(Moduli, NeverReadOutsideTheFittedData) {
  const auto b = branch(0.62, 0.75, {1.5, 0.645, 1.2}, {1.0, 0.645, 1.2}, {0.3, 0.645, 1.2});
  ModulusOptions far;
  far.offset = 0.5;  // phi_eval = 1.145, far past the data
  far.narrow_range = 0.6;
  const auto rep = compute_moduli(b.phi, b.parts, {0.645}, far);
  for (const auto& p : rep.parts) {
    EXPECT_EQ(p.status, PartStatus::failed) << p.name;
    EXPECT_FALSE(p.fit) << p.name;  // no fit may be used there
  }
  EXPECT_NE(part(rep, "K_L").reason.find("spanning phi = 1.145"), std::string::npos) << part(rep, "K_L").reason;
  EXPECT_NE(part(rep, "K").reason.find("K_L failed"), std::string::npos) << part(rep, "K").reason;
  // Every curve value of a fit lies inside that fit's points.
  const auto ok = compute_moduli(b.phi, b.parts, {0.645});
  const auto& kl = part(ok, "K_L");
  ASSERT_TRUE(kl.fit);
  for (std::size_t i = 0; i < ok.phi.size(); ++i)
    if (kl.k_fit[i] && *kl.k_fit[i] != 0.0) {
      EXPECT_GE(ok.phi[i], kl.fit->phi_min);
      EXPECT_LE(ok.phi[i], kl.fit->phi_max);
    }
  EXPECT_LE(kl.fit->phi_min, ok.phi_eval);
  EXPECT_GE(kl.fit->phi_max, ok.phi_eval);
}

TEST(Moduli, FitsOutsideTheirTransitionOrSteeperThanThreeFail) {
  // A transition placed 0.04 above where the pressure starts: the fit's phi_J (0.645) lies
  // below [phi_J - 0.02, phi_J], so it may not give K.
  const auto b = branch(0.62, 0.80, {1.5, 0.645, 1.2}, {1.0, 0.645, 1.2}, {0.3, 0.645, 1.2});
  const auto rep = compute_moduli(b.phi, b.parts, {0.685});
  const auto& kl = part(rep, "K_L");
  EXPECT_EQ(kl.status, PartStatus::failed);
  EXPECT_NE(kl.reason.find("outside [0.66500"), std::string::npos) << kl.reason;
  EXPECT_FALSE(kl.fit);
  EXPECT_EQ(part(rep, "K").status, PartStatus::failed);
  EXPECT_EQ(part(rep, "K_LL").status, PartStatus::failed);
  // An exponent of 4: not the jamming power law (Sec. V: a ~ 1.1-1.5).
  const auto steep = branch(0.62, 0.80, {1.5, 0.645, 4.0}, {1.0, 0.645, 4.0}, {0.3, 0.645, 4.0});
  const auto rs = compute_moduli(steep.phi, steep.parts, {0.645});
  EXPECT_EQ(part(rs, "K_L").status, PartStatus::failed);
  EXPECT_NE(part(rs, "K_L").reason.find("exceeds 3"), std::string::npos) << part(rs, "K_L").reason;
}

TEST(Moduli, APartUnjammedAtTheReadingPointIsZeroWithTheReason) {
  // Small particles carry nothing until 0.70: at the first transition K_S = 0, K = K_L.
  const Law ll{2.0, 0.645, 1.2}, none{0.0, 0.645, 1.2}, ss{0.5, 0.700, 1.3};
  const auto b = branch(0.62, 0.80, ll, none, ss);
  const auto rep = compute_moduli(b.phi, b.parts, {0.645});
  const auto& ks = part(rep, "K_S");
  EXPECT_EQ(ks.status, PartStatus::not_jammed);
  EXPECT_EQ(ks.k, 0.0);
  EXPECT_NE(ks.reason.find("up to phi = 0.70000"), std::string::npos) << ks.reason;
  EXPECT_EQ(part(rep, "K").status, PartStatus::ok);
  EXPECT_DOUBLE_EQ(part(rep, "K").k, part(rep, "K_L").k);
}

TEST(Moduli, SecondTransitionReadsKLFromTheFirstAndKSInANarrowRange) {
  // delta = 0.15, X_S = 0.1 (Fig. 4(a), Appendix B): large particles jam at 0.7102, mixed
  // contacts rise smoothly from 0.752, small-small contacts jump in at 0.8702. P_S above
  // the second transition starts from the mixed contacts' pressure, so a free fit of it (or
  // of P) runs away; the paper's reading gives K = K_L + K_S near the truth.
  const Law ll{2.2, 0.7102, 1.2}, ls{0.35, 0.752, 1.35}, ss{0.9, 0.8702, 1.25};
  const auto b = branch(0.70, 0.95, ll, ls, ss, 2e-3, 11);
  const ModulusSite second{0.870, 0.710, "second"};
  const auto rep = compute_moduli(b.phi, b.parts, second);
  const auto &k = part(rep, "K"), &kl = part(rep, "K_L"), &ks = part(rep, "K_S");
  ASSERT_EQ(kl.status, PartStatus::ok) << kl.reason;
  ASSERT_EQ(ks.status, PartStatus::ok) << ks.reason;
  EXPECT_EQ(kl.belongs_to, "first");
  EXPECT_EQ(ks.belongs_to, "second");
  EXPECT_NEAR(kl.fit->params->phi_j, 0.710, 0.02);
  EXPECT_GE(ks.fit->params->phi_j, 0.850 - 1e-12);  // bounded: the free fit runs below
  EXPECT_LE(ks.fit->params->phi_j, 0.871 + 1e-9);
  EXPECT_TRUE(ks.fit->a_prior_used);
  EXPECT_LE(ks.fit->phi_max, 0.870 + 0.03 + 1e-9);
  EXPECT_NEAR(ks.fit->params->a, kl.fit->params->a, 0.5) << ks.fit->message;  // the prior's pull
  const double truth = exact_k({{1, ll}, {1, ls}, {1, ss}}, rep.phi_eval);
  EXPECT_NEAR(k.k, truth, 0.15 * truth) << "K_L " << kl.k << " K_S " << ks.k;
  EXPECT_NEAR(k.k, kl.k + ks.k, 1e-13 * k.k);
  // ... and K rises above the first transition's, as in the paper.
  const auto first = compute_moduli(b.phi, b.parts, {0.710});
  EXPECT_EQ(part(first, "K_S").status, PartStatus::not_jammed) << part(first, "K_S").reason;
  EXPECT_GT(k.k, 1.2 * part(first, "K").k);
}

TEST(Moduli, NoisyErrorsCoverTheTruth) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1e-4);
  Branch b;
  for (double t = 0.6455; t <= 0.72; t += 1e-3) {
    b.phi.push_back(t);
    b.parts.p_l.push_back(2.5 * std::pow(t - 0.645, 1.25) + noise(rng));
  }
  const auto rep = compute_moduli(b.phi, b.parts, {0.645});
  const auto& k = part(rep, "K");
  ASSERT_EQ(k.status, PartStatus::ok) << k.reason;
  ASSERT_TRUE(k.error.total());
  const double truth = 0.655 * 2.5 * 1.25 * std::pow(0.01, 0.25);
  EXPECT_LT(std::abs(k.k - truth), 3 * *k.error.total());
  EXPECT_LT(*k.error.total(), 0.1 * truth);
}

TEST(Moduli, BadInput) {
  const std::vector<double> phi{0.70, 0.71, 0.72, 0.73, 0.74, 0.75};
  PressureParts nan_part;
  nan_part.p_l = {0, 1e-3, 2e-3, NAN, 4e-3, 5e-3};
  EXPECT_THROW(compute_moduli(phi, nan_part, {0.70}), std::invalid_argument);
  PressureParts short_part;
  short_part.p_l = {1.0, 2.0};
  EXPECT_THROW(compute_moduli(phi, short_part, {0.70}), std::invalid_argument);
  const std::vector<double> dup{0.70, 0.71, 0.71, 0.73, 0.74, 0.75};
  PressureParts ok;
  ok.p_l = phi;
  EXPECT_THROW(compute_moduli(dup, ok, {0.70}), std::invalid_argument);
  EXPECT_THROW(compute_moduli(phi, ok, {NAN}), std::invalid_argument);
  ModulusOptions bad;
  bad.offset = -0.01;
  EXPECT_THROW(compute_moduli(phi, ok, {0.70}, bad), std::invalid_argument);
}
