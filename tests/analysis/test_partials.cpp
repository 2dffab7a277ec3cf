// test_partials: slightly compressed periodic lattices with hand-derived contact numbers,
// overlaps and pressures (SC, BCC, FCC, and a bidisperse FCC with small particles in its
// octahedral and tetrahedral holes), plus the sum rules of Appendix B and damping.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "analysis/contact_network.hpp"
#include "analysis/partials.hpp"
#include "analysis/rattlers.hpp"
#include "analysis/series.hpp"

namespace ja = jamlines::analysis;
using jamlines::Box;
using jamlines::Frame;
using jamlines::RunInfo;
using jamlines::Species;
using jamlines::Vec3;

namespace {

struct Config {
  RunInfo info;
  Frame frame;
  void add(const Vec3& x, double r, Species s) {
    frame.position.push_back(frame.box.wrap(x));
    info.radius.push_back(r);
    info.species.push_back(s);
  }
};

/// n^3 conventional cells of edge a with the given basis (fractions of a), shifted by
/// `origin` (so that lattice sites do not sit on cell boundaries, or do: both must work).
Config lattice(int n, double a, const std::vector<Vec3>& basis, double r, Vec3 origin = {0.0, 0.0, 0.0}) {
  Config c;
  c.frame.box = Box::cubic(n * a);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& b : basis)
          c.add({(i + b[0]) * a + origin[0], (j + b[1]) * a + origin[1], (k + b[2]) * a + origin[2]}, r,
                Species::Large);
  return c;
}

const std::vector<Vec3> kSC = {{0, 0, 0}};
const std::vector<Vec3> kBCC = {{0, 0, 0}, {0.5, 0.5, 0.5}};
const std::vector<Vec3> kFCC = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};

struct LatticeCase {
  const char* name;
  const std::vector<Vec3>* basis;
  double nn;  ///< nearest-neighbour distance in units of a
  int z;      ///< coordination
};

class CompressedLattice : public ::testing::TestWithParam<LatticeCase> {};

TEST_P(CompressedLattice, ContactNumberOverlapAndPressureAreExact) {
  const LatticeCase& lc = GetParam();
  const double r = 0.5, eps = 0.01, kappa = 1.0;
  const double d = 2.0 * r * (1.0 - eps);  // nearest-neighbour distance
  const double a = d / lc.nn;
  for (const Vec3 origin : {Vec3{0, 0, 0}, Vec3{0.123, 0.456, 0.789}}) {
    Config c = lattice(3, a, *lc.basis, r, origin);
    ja::SnapshotAnalyzer an;
    const auto& q = an.analyze(c.info, c.frame);
    const std::size_t n = c.info.size();
    ASSERT_EQ(q.n_particles, n);
    EXPECT_EQ(q.contacts[0], n * static_cast<std::size_t>(lc.z) / 2);
    EXPECT_EQ(q.contacts[1] + q.contacts[2], 0u);
    EXPECT_DOUBLE_EQ(*q.Z, lc.z);
    EXPECT_DOUBLE_EQ(*q.Z_tilde, lc.z);
    EXPECT_DOUBLE_EQ(*q.Z_tilde_LL, lc.z);
    for (const auto deg : an.network().degree()) EXPECT_EQ(deg, static_cast<unsigned>(lc.z));
    // No rattlers: Z >= 6 > k = 4 everywhere.
    EXPECT_EQ(q.ntilde_large, n);
    EXPECT_DOUBLE_EQ(*q.n_L, 1.0);
    EXPECT_DOUBLE_EQ(*q.c_L, 1.0);
    // Every overlap is 2 r - d.
    const double alpha = 2.0 * r - d;
    EXPECT_NEAR(*q.alpha_mean[0], alpha, 1e-14);
    EXPECT_NEAR(*q.alpha_max[0], alpha, 1e-14);
    // P = (1/3V) sum_c kappa alpha d = (N z / 2) kappa alpha d / (3 V), eq. (B1).
    const double V = c.frame.box.volume();
    const double P = static_cast<double>(n) * lc.z / 2.0 * kappa * alpha * d / (3.0 * V);
    EXPECT_NEAR(q.P, P, 1e-13 * P);
    EXPECT_NEAR(*q.pressure_by_type[0], P, 1e-13 * P);
    EXPECT_NEAR(*q.P_L, P, 1e-13 * P);
    EXPECT_FALSE(q.P_S.has_value());
    // Cubic symmetry: sigma = P 1.
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t j = 0; j < 3; ++j) EXPECT_NEAR(q.stress[i][j], i == j ? P : 0.0, 1e-13 * P);
    // E_pot = sum kappa alpha^2 / 2.
    EXPECT_NEAR(q.E_pot, static_cast<double>(n) * lc.z / 2.0 * 0.5 * kappa * alpha * alpha, 1e-15);
    // phi = N (4/3) pi r^3 / V.
    EXPECT_NEAR(q.phi, static_cast<double>(n) * 4.0 / 3.0 * std::numbers::pi * r * r * r / V, 1e-14);
    EXPECT_DOUBLE_EQ(q.phi_tilde, q.phi);
    // The absent small species: every partial that needs it is absent, not NaN.
    EXPECT_FALSE(q.n_S.has_value());
    EXPECT_FALSE(q.c_S.has_value());
    EXPECT_FALSE(q.phi_tilde_S.has_value());
    EXPECT_FALSE(q.Z_tilde_SS.has_value());
    EXPECT_FALSE(q.Z_tilde_SL.has_value());
    EXPECT_FALSE(q.pressure_by_type[1].has_value());
    EXPECT_FALSE(q.pressure_by_type[2].has_value());
    EXPECT_FALSE(q.alpha_mean[1].has_value());
  }
}

INSTANTIATE_TEST_SUITE_P(Lattices, CompressedLattice,
                         ::testing::Values(LatticeCase{"SC", &kSC, 1.0, 6},
                                           LatticeCase{"BCC", &kBCC, std::sqrt(3.0) / 2.0, 8},
                                           LatticeCase{"FCC", &kFCC, 1.0 / std::sqrt(2.0), 12}),
                         [](const auto& tp) { return std::string(tp.param.name); });

TEST(CompressedLattice, StiffnessAndLengthUnitScaleAsDocumented) {
  // Same SC lattice in a length unit twice as large (r_L = 1): overlaps reported in units
  // of 2 r_L, P in kappa_n / (2 r_L): the numbers equal the unit lattice's.
  const double eps = 0.01;
  Config unit = lattice(3, 1.0 - eps, kSC, 0.5);
  Config big = lattice(3, 2.0 * (1.0 - eps), kSC, 1.0);
  ja::SnapshotAnalyzer a1, a2;
  const auto q1 = a1.analyze(unit.info, unit.frame);
  const auto q2 = a2.analyze(big.info, big.frame);
  EXPECT_DOUBLE_EQ(q2.length_unit, 2.0);
  EXPECT_NEAR(*q2.alpha_mean[0], *q1.alpha_mean[0], 1e-14);
  EXPECT_NEAR(q2.P, q1.P, 1e-13 * q1.P);
  EXPECT_NEAR(q2.E_pot, q1.E_pot, 1e-13 * q1.E_pot);
  // kappa_n from the run's parameters wins over the option; P is linear in it.
  big.info.parameters.set("kappa_n", 2.5);
  ja::SnapshotAnalyzer a3({}, ja::with_run_parameters({}, big.info));
  EXPECT_NEAR(a3.analyze(big.info, big.frame).P, 2.5 * q1.P, 1e-13 * q1.P);
}

/// FCC of large particles (r_L = 1/2, a = 1.4) with small particles (r_S = 0.32) in its
/// 4 octahedral holes (a/2 (1,0,0) ...) and 8 tetrahedral holes (a/4 (1,1,1) ...) per cell.
/// Distances: LL a/sqrt2 = 0.98995, L-octa a/2 = 0.7, L-tetra a sqrt3/4 = 0.60622,
/// octa-tetra a sqrt3/4 (SS contact), tetra-tetra a/2 = 0.7 > 2 r_S (none), octa-octa
/// a/sqrt2 (none). Per cell: LL 4*12/2 = 24, LS 4*(6 + 8) = 56, SS 8*4 = 32.
Config holes_fcc(int n) {
  const double a = 1.4, rl = 0.5, rs = 0.32;
  Config c;
  c.frame.box = Box::cubic(n * a);
  const std::vector<Vec3> octa = {{0.5, 0, 0}, {0, 0.5, 0}, {0, 0, 0.5}, {0.5, 0.5, 0.5}};
  std::vector<Vec3> tetra;
  for (double x : {0.25, 0.75})
    for (double y : {0.25, 0.75})
      for (double z : {0.25, 0.75}) tetra.push_back({x, y, z});
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        auto put = [&](const std::vector<Vec3>& basis, double r, Species s) {
          for (const auto& b : basis) c.add({(i + b[0]) * a + 0.01, (j + b[1]) * a + 0.02, (k + b[2]) * a + 0.03}, r, s);
        };
        put(kFCC, rl, Species::Large);
        put(octa, rs, Species::Small);
        put(tetra, rs, Species::Small);
      }
  return c;
}

TEST(BidisperseLattice, CountsOverlapsAndPartialPressuresAreExact) {
  const int n = 2;
  Config c = holes_fcc(n);
  const double a = 1.4, rl = 0.5, rs = 0.32;
  const double d_ll = a / std::sqrt(2.0), d_lo = a / 2.0, d_lt = a * std::sqrt(3.0) / 4.0, d_ot = d_lt;
  const double al_ll = 2 * rl - d_ll, al_lo = rl + rs - d_lo, al_lt = rl + rs - d_lt, al_ot = 2 * rs - d_ot;
  const double cells = n * n * n, V = c.frame.box.volume();
  ja::SnapshotAnalyzer an;
  const auto& q = an.analyze(c.info, c.frame);
  EXPECT_EQ(q.n_large, 4u * 8u);
  EXPECT_EQ(q.n_small, 12u * 8u);
  EXPECT_EQ(q.contacts[0], 24u * 8u);
  EXPECT_EQ(q.contacts[1], 56u * 8u);
  EXPECT_EQ(q.contacts[2], 32u * 8u);
  EXPECT_EQ(q.ntilde_large + q.ntilde_small, c.info.size());  // L 26, octa 14, tetra 8 contacts
  EXPECT_DOUBLE_EQ(*q.Z_tilde_LL, 12.0);
  EXPECT_DOUBLE_EQ(*q.Z_tilde_LS, 14.0);
  EXPECT_DOUBLE_EQ(*q.Z_tilde_SS, 64.0 / 12.0);
  EXPECT_DOUBLE_EQ(*q.Z_tilde_SL, 56.0 / 12.0);
  EXPECT_NEAR(*q.alpha_mean[0], al_ll, 1e-14);
  EXPECT_NEAR(*q.alpha_mean[1], (24 * al_lo + 32 * al_lt) / 56.0, 1e-14);
  EXPECT_NEAR(*q.alpha_max[1], al_lt, 1e-14);
  EXPECT_NEAR(*q.alpha_mean[2], al_ot, 1e-14);
  const double p_ll = cells * 24 * al_ll * d_ll / (3 * V);
  const double p_ls = cells * (24 * al_lo * d_lo + 32 * al_lt * d_lt) / (3 * V);
  const double p_ss = cells * 32 * al_ot * d_ot / (3 * V);
  EXPECT_NEAR(*q.pressure_by_type[0], p_ll, 1e-13 * p_ll);
  EXPECT_NEAR(*q.pressure_by_type[1], p_ls, 1e-13 * p_ls);
  EXPECT_NEAR(*q.pressure_by_type[2], p_ss, 1e-13 * p_ss);
  EXPECT_NEAR(*q.P_L, p_ll + p_ls / 2, 1e-13 * q.P);
  EXPECT_NEAR(*q.P_S, p_ss + p_ls / 2, 1e-13 * q.P);
  EXPECT_NEAR(q.P, p_ll + p_ls + p_ss, 1e-13 * q.P);
  const double vl = 4.0 / 3.0 * std::numbers::pi * rl * rl * rl, vs = 4.0 / 3.0 * std::numbers::pi * rs * rs * rs;
  EXPECT_NEAR(*q.phi_tilde_L, cells * 4 * vl / V, 1e-14);
  EXPECT_NEAR(*q.phi_tilde_S, cells * 12 * vs / V, 1e-14);

  // k = 9: tetra (8 contacts) go, then octa (6 L left) go; the FCC skeleton (12) stays.
  ja::SnapshotAnalyzer an9(ja::RattlerOptions{9});
  const auto& q9 = an9.analyze(c.info, c.frame);
  EXPECT_EQ(q9.ntilde_large, q.n_large);
  EXPECT_EQ(q9.ntilde_small, 0u);
  EXPECT_DOUBLE_EQ(*q9.n_S, 0.0);
  EXPECT_DOUBLE_EQ(*q9.c_S, 1.0);
  EXPECT_DOUBLE_EQ(*q9.Z_tilde_LL, 12.0);
  EXPECT_DOUBLE_EQ(*q9.Z_tilde_LS, 0.0);
  EXPECT_FALSE(q9.Z_tilde_SS.has_value());  // no small non-rattler to average over
  EXPECT_DOUBLE_EQ(*q9.phi_tilde_S, 0.0);
  EXPECT_NEAR(q9.P, q.P, 1e-15);  // rattlers' contacts still carry stress (all contacts count)
}

TEST(SumRules, PartialPressuresAddUpToTotal) {
  Config c = holes_fcc(2);
  // Perturb so that the stress is anisotropic and every contact is different.
  unsigned s = 12345u;
  auto rnd = [&] {
    s = s * 1664525u + 1013904223u;
    return (s >> 8) / 16777216.0 - 0.5;
  };
  for (auto& x : c.frame.position) x = c.frame.box.wrap({x[0] + 0.02 * rnd(), x[1] + 0.02 * rnd(), x[2] + 0.02 * rnd()});
  ja::SnapshotAnalyzer an;
  const auto& q = an.analyze(c.info, c.frame);
  const double sum = *q.pressure_by_type[0] + *q.pressure_by_type[1] + *q.pressure_by_type[2];
  EXPECT_NEAR(sum, q.P, 4e-16 * q.P);
  EXPECT_NEAR(*q.P_L + *q.P_S, q.P, 4e-16 * q.P);
  EXPECT_NEAR((q.stress[0][0] + q.stress[1][1] + q.stress[2][2]) / 3.0, q.P, 1e-14 * q.P);
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_DOUBLE_EQ(q.stress[i][j], q.stress[j][i]);
      EXPECT_NEAR(q.stress_by_type[0][i][j] + q.stress_by_type[1][i][j] + q.stress_by_type[2][i][j], q.stress[i][j],
                  1e-15 * q.P);
    }
}

TEST(Damping, TwoApproachingParticles) {
  // Particles 0 (large, x = 1) and 1 (small, x = 1.6) approach at relative speed 0.3:
  // d(alpha)/dt = -(v_0 - v_1) . n_01 = 0.3, with n_01 = -e_x.
  Config c;
  c.frame.box = Box::cubic(4.0);
  c.add({1.0, 1.0, 1.0}, 0.5, Species::Large);
  c.add({1.6, 1.0, 1.0}, 0.25, Species::Small);
  c.frame.velocity = {{0.1, 0.0, 0.0}, {-0.2, 0.05, 0.0}};
  ja::PartialsOptions po;
  po.damping = true;
  po.gamma_n = 0.5;
  ja::SnapshotAnalyzer an({}, po);
  const auto& q = an.analyze(c.info, c.frame);
  ASSERT_EQ(q.contacts[1], 1u);
  const double d = 0.6, V = 64.0;
  EXPECT_NEAR(q.P, 1.0 * 0.15 * d / (3 * V), 1e-16);
  ASSERT_TRUE(q.P_damp.has_value());
  EXPECT_NEAR(*q.P_damp, 0.5 * 0.3 * d / (3 * V), 1e-16);
  EXPECT_NEAR(*q.damping_pressure_by_type[1], *q.P_damp, 1e-18);
  EXPECT_NEAR(q.damping_stress[0][0], 0.5 * 0.3 * d / V, 1e-16);
  EXPECT_NEAR(q.damping_stress[1][1], 0.0, 1e-18);
  EXPECT_NEAR(*q.alpha_mean[1], 0.15, 1e-15);
  // Velocities relative to the affine flow: the contact sees v_i - v_j + rate l as well;
  // a frame's "strain_rate" observable wins over the option.
  c.frame.observables["strain_rate"] = -0.1;  // compression: alpha grows by 0.1 * d
  EXPECT_NEAR(*an.analyze(c.info, c.frame).P_damp, 0.5 * (0.3 + 0.1 * d) * d / (3 * V), 1e-16);
  c.frame.observables.erase("strain_rate");
  ja::PartialsOptions pr = po;
  pr.strain_rate = 0.2;
  EXPECT_NEAR(*ja::SnapshotAnalyzer({}, pr).analyze(c.info, c.frame).P_damp, 0.5 * (0.3 - 0.2 * d) * d / (3 * V), 1e-16);
  // E_kin from the velocities (density 1) when the frame has no observable, else the observable.
  const double m0 = 4.0 / 3.0 * std::numbers::pi * 0.125, m1 = 4.0 / 3.0 * std::numbers::pi * 0.015625;
  EXPECT_NEAR(*q.E_kin, 0.5 * m0 * 0.01 + 0.5 * m1 * (0.04 + 0.0025), 1e-15);
  c.frame.observables["kinetic_energy"] = 0.25;
  EXPECT_DOUBLE_EQ(*an.analyze(c.info, c.frame).E_kin, 0.25);
  // Damping without velocities or without gamma_n: a clear error.
  c.frame.velocity.clear();
  EXPECT_THROW(an.analyze(c.info, c.frame), std::invalid_argument);
  po.gamma_n.reset();
  EXPECT_THROW(ja::Partials{po}.compute(c.info, c.frame, an.network(), an.rattlers()), std::invalid_argument);
}

TEST(ZeroContacts, EverythingIsARattlerAndNothingIsNaN) {
  Config c;
  c.frame.box = Box::cubic(10.0);
  for (int i = 0; i < 5; ++i) c.add({1.0 + 1.5 * i, 2.0, 3.0}, 0.5, i % 2 ? Species::Small : Species::Large);
  for (std::size_t i = 0; i < c.info.size(); ++i)
    if (c.info.species[i] == Species::Small) c.info.radius[i] = 0.2;
  ja::SnapshotAnalyzer an;
  const auto& q = an.analyze(c.info, c.frame);
  EXPECT_DOUBLE_EQ(*q.Z, 0.0);
  EXPECT_DOUBLE_EQ(q.P, 0.0);
  EXPECT_DOUBLE_EQ(*q.P_L, 0.0);
  EXPECT_DOUBLE_EQ(*q.P_S, 0.0);
  EXPECT_DOUBLE_EQ(q.E_pot, 0.0);
  EXPECT_EQ(q.ntilde_large + q.ntilde_small, 0u);
  EXPECT_DOUBLE_EQ(*q.n_L, 0.0);
  EXPECT_DOUBLE_EQ(*q.n_S, 0.0);
  EXPECT_DOUBLE_EQ(*q.c_L, 0.0);
  EXPECT_DOUBLE_EQ(q.phi_tilde, 0.0);
  EXPECT_FALSE(q.Z_tilde.has_value());
  for (std::size_t t = 0; t < 3; ++t) {
    EXPECT_FALSE(q.alpha_mean[t].has_value());
    EXPECT_FALSE(q.alpha_max[t].has_value());
    EXPECT_DOUBLE_EQ(*q.pressure_by_type[t], 0.0);
  }
  EXPECT_FALSE(q.E_kin.has_value());  // no velocities, no observable
}

TEST(Options, InvalidValuesAreRejectedByName) {
  ja::PartialsOptions p;
  p.kappa_n = -1.0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p.kappa_n = std::nan("");
  EXPECT_THROW(ja::Partials{p}, std::invalid_argument);
  p.kappa_n = 1.0;
  p.gamma_n = -0.1;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  EXPECT_THROW(ja::Rattlers(ja::RattlerOptions{0}), std::invalid_argument);
  try {
    ja::RattlerOptions{0}.validate();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--k"), std::string::npos);
  }
}

}  // namespace
