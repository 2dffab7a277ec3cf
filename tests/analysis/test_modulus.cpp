// modulus: K = phi P0 a (phi - phi_J)^(a-1) with propagated errors, the five-point
// cross-check, and the per-part report (Sec. V, Fig. 14).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <stdexcept>
#include <vector>

#include "analysis/modulus.hpp"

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

TEST(Moduli, PartsTotalsAndCrossCheck) {
  // P_L = 2.0 d^1.2 and P_S = 0.5 d^1.2 (d = phi - 0.645), P = P_L + P_S; the contact
  // partials P_LL = 1.5 d^1.2, P_LS = 1.0 d^1.2 (so P_L = P_LL + P_LS/2), no SS contacts
  // (NA); and a part that only jams at 0.70, after phi_J + 0.01.
  const double pj = 0.645;
  std::vector<double> phi, P, PL, PS, PLL, PLS, PSS, late;
  for (int i = 0; i <= 130; ++i) {  // 0.62 .. 0.75, in time order of decompression
    const double t = 0.75 - 1e-3 * i;
    const double d = std::max(t - pj, 0.0);
    phi.push_back(t);
    PL.push_back(2.0 * std::pow(d, 1.2));
    PS.push_back(0.5 * std::pow(d, 1.2));
    P.push_back(PL.back() + PS.back());
    PLL.push_back(1.5 * std::pow(d, 1.2));
    PLS.push_back(1.0 * std::pow(d, 1.2));
    PSS.push_back(NAN);
    late.push_back(0.3 * std::pow(std::max(t - 0.70, 0.0), 1.5));
  }
  const std::vector<std::pair<std::string, std::vector<double>>> parts{
      {"P", P}, {"P_L", PL}, {"P_S", PS}, {"P_LL", PLL}, {"P_LS", PLS}, {"P_SS", PSS}, {"P_X", late}};
  const auto rep = compute_moduli(phi, parts, 0.6452);
  EXPECT_NEAR(rep.phi_eval, 0.6552, 1e-12);
  ASSERT_EQ(rep.parts.size(), 6u);  // P_SS skipped
  std::map<std::string, const ModulusPart*> by;
  for (const auto& p : rep.parts) by[p.name] = &p;
  ASSERT_TRUE(by.count("K") && by.count("K_L") && by.count("K_S") && by.count("K_LL") && by.count("K_LS") &&
              by.count("K_X"));
  auto exact = [&](double c, double a, double j) {
    return rep.phi_eval > j ? rep.phi_eval * c * a * std::pow(rep.phi_eval - j, a - 1) : 0.0;
  };
  for (const auto& [name, c] :
       std::vector<std::pair<std::string, double>>{{"K", 2.5}, {"K_L", 2.0}, {"K_S", 0.5}}) {
    const auto& part = *by[name];
    ASSERT_TRUE(part.at_eval) << name << ": " << part.scan.choice;
    EXPECT_NEAR(part.at_eval->k, exact(c, 1.2, pj), 1e-6 * exact(c, 1.2, pj)) << name;
    ASSERT_TRUE(part.five_point_at_eval) << name;
    EXPECT_NEAR(*part.five_point_at_eval, part.at_eval->k, 2e-3 * part.at_eval->k) << name;
  }
  // Species moduli add up to the total; contact-type moduli add up with the LS half rule.
  EXPECT_NEAR(by["K_L"]->at_eval->k + by["K_S"]->at_eval->k, by["K"]->at_eval->k, 1e-6);
  EXPECT_NEAR(by["K_LL"]->at_eval->k + 0.5 * by["K_LS"]->at_eval->k, by["K_L"]->at_eval->k, 1e-6);
  // The late part is not jammed at phi_J + 0.01: K = 0 there, no five-point value.
  ASSERT_TRUE(by["K_X"]->at_eval);
  EXPECT_FALSE(by["K_X"]->at_eval->jammed);
  EXPECT_EQ(by["K_X"]->at_eval->k, 0.0);
  EXPECT_FALSE(by["K_X"]->five_point_at_eval);
  EXPECT_NEAR(by["K_X"]->fit->params->phi_j, 0.70, 1e-6);
  // Curves: defined above phi_ref only.
  for (std::size_t i = 0; i < rep.phi.size(); ++i)
    if (rep.phi[i] <= 0.6452) {
      EXPECT_FALSE(by["K"]->k_fit[i]);
      EXPECT_FALSE(by["K"]->k_five_point[i]);
    }
}

TEST(Moduli, NoisyErrorsCoverTheTruth) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1e-4);
  std::vector<double> phi, P;
  for (double t = 0.6455; t <= 0.72; t += 1e-3) {
    phi.push_back(t);
    P.push_back(2.5 * std::pow(t - 0.645, 1.25) + noise(rng));
  }
  const auto rep = compute_moduli(phi, {{"P", P}}, 0.645);
  ASSERT_EQ(rep.parts.size(), 1u);
  const auto& k = rep.parts[0];
  ASSERT_TRUE(k.at_eval && k.at_eval->error) << k.scan.choice;
  const double truth = 0.655 * 2.5 * 1.25 * std::pow(0.01, 0.25);
  EXPECT_LT(std::abs(k.at_eval->k - truth), 3 * *k.at_eval->error);
  EXPECT_LT(*k.at_eval->error, 0.1 * truth);
}

TEST(Moduli, BadInput) {
  const std::vector<double> phi{0.70, 0.71, 0.72, 0.73, 0.74, 0.75};
  const std::vector<double> p{0, 1e-3, 2e-3, NAN, 4e-3, 5e-3};
  EXPECT_THROW(compute_moduli(phi, {{"P", p}}, 0.70), std::invalid_argument);
  EXPECT_THROW(compute_moduli(phi, {{"P", {1.0, 2.0}}}, 0.70), std::invalid_argument);
  const std::vector<double> dup{0.70, 0.71, 0.71, 0.73, 0.74, 0.75};
  EXPECT_THROW(compute_moduli(dup, {{"P", phi}}, 0.70), std::invalid_argument);
  ModulusOptions bad;
  bad.offset = -0.01;
  EXPECT_THROW(compute_moduli(phi, {{"P", phi}}, 0.70, bad), std::invalid_argument);
}
