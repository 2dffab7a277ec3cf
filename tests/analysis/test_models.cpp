// models: Furnas (Sec. III, docs/conventions.md §6) and Appendix A's contact duration and restitution
// (docs/conventions.md §2 check values, Fig. 13).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "analysis/models.hpp"

using namespace jamlines::analysis;

TEST(Furnas, MeetingPointForRcp064) {
  // X_S* = (1 - 0.64) / (2 - 0.64) = 0.36 / 1.36 = 0.2647..., where phi = 0.64 / (1 - X_S*).
  const double xs = furnas_x_star(0.64);
  EXPECT_NEAR(xs, 0.2647, 5e-5);
  EXPECT_NEAR(xs, 0.36 / 1.36, 1e-15);
  EXPECT_NEAR(furnas_large_skeleton(0.64, xs), furnas_small_matrix(0.64, xs), 1e-14);
  EXPECT_NEAR(furnas_phi(0.64, xs), 0.64 / (1 - 0.36 / 1.36), 1e-14);
  EXPECT_NEAR(furnas_phi(0.64, xs), 0.8704, 1e-4);  // "phi ~ 0.87" of the paper
  // Monodisperse ends and the rattler-free variant (phi_RCP = 0.61, docs/conventions.md §6).
  EXPECT_DOUBLE_EQ(furnas_phi(0.64, 0.0), 0.64);
  EXPECT_DOUBLE_EQ(furnas_phi(0.64, 1.0), 0.64);
  EXPECT_NEAR(furnas_x_star(0.61), 0.39 / 1.39, 1e-15);
}

TEST(Furnas, TableIsTheMinimumOfBothLimits) {
  const auto rows = furnas_table(0.64, 11);
  ASSERT_EQ(rows.size(), 11u);
  EXPECT_EQ(rows.front().x_s, 0.0);
  EXPECT_EQ(rows.back().x_s, 1.0);
  EXPECT_TRUE(std::isinf(rows.back().large_skeleton));
  for (const auto& r : rows) {
    EXPECT_DOUBLE_EQ(r.phi, std::min(r.large_skeleton, r.small_matrix));
    EXPECT_LE(r.phi, furnas_phi(0.64, furnas_x_star(0.64)) + 1e-15);
  }
  EXPECT_THROW(furnas_table(1.2, 11), std::invalid_argument);
  EXPECT_THROW(furnas_table(0.64, 1), std::invalid_argument);
}

TEST(Restitution, CheckValuesOfSpec2) {
  // gamma_n = 0.0136, delta = 0.15: t_c^SS ~ 0.096, e_SS ~ 0.478, e_LS ~ 0.60, e_LL ~ 0.96.
  const ContactMaterial m{1.0, 0.0136};
  EXPECT_NEAR(*contact_duration(PairType::SS, 0.15, m), 0.096, 5e-4);
  EXPECT_NEAR(*restitution(PairType::SS, 0.15, m), 0.478, 5e-4);
  EXPECT_NEAR(*restitution(PairType::LS, 0.15, m), 0.60, 5e-3);
  EXPECT_NEAR(*restitution(PairType::LL, 0.15, m), 0.96, 5e-3);
  // Reduced masses of eqs. (A2)-(A4).
  EXPECT_NEAR(reduced_mass(PairType::LL, 0.15), std::numbers::pi / 12, 1e-15);
  EXPECT_NEAR(reduced_mass(PairType::SS, 0.15), std::numbers::pi / 12 * std::pow(0.15, 3), 1e-15);
  EXPECT_NEAR(reduced_mass(PairType::LS, 0.15),
              std::numbers::pi / 6 * std::pow(0.15, 3) / (1 + std::pow(0.15, 3)), 1e-15);
  // delta -> 1: all pair types alike; without damping e = 1 and t_c = pi sqrt(m_ij / kappa).
  EXPECT_NEAR(*restitution(PairType::SS, 1.0, m), *restitution(PairType::LL, 1.0, m), 1e-15);
  EXPECT_NEAR(*restitution(PairType::LS, 0.3, ContactMaterial{1.0, 0.0}), 1.0, 1e-15);
  EXPECT_NEAR(*contact_duration(PairType::LL, 0.3, ContactMaterial{1.0, 0.0}),
              std::numbers::pi * std::sqrt(std::numbers::pi / 12), 1e-14);
}

TEST(Restitution, OverdampedBelowAboutDelta0056) {
  const ContactMaterial m{1.0, 0.0136};
  const auto ss = overdamped_below(PairType::SS, m);
  ASSERT_TRUE(ss);
  EXPECT_NEAR(*ss, 0.0561, 2e-4);  // Fig. 13 stops at ~0.056
  EXPECT_TRUE(restitution(PairType::SS, *ss * 1.001, m));
  EXPECT_FALSE(restitution(PairType::SS, *ss * 0.999, m));
  const auto ls = overdamped_below(PairType::LS, m);
  ASSERT_TRUE(ls);
  EXPECT_LT(*ls, *ss);  // mixed pairs are heavier, so overdamp at a smaller delta
  EXPECT_TRUE(restitution(PairType::LS, *ls * 1.001, m));
  EXPECT_FALSE(restitution(PairType::LS, *ls * 0.999, m));
  EXPECT_FALSE(overdamped_below(PairType::LL, m));
}

TEST(Restitution, TableOfFig13) {
  const auto rows = restitution_table(0.05, 1.0, 20, ContactMaterial{1.0, 0.0136});
  ASSERT_EQ(rows.size(), 20u);
  EXPECT_DOUBLE_EQ(rows.front().delta, 0.05);
  EXPECT_DOUBLE_EQ(rows.back().delta, 1.0);
  EXPECT_FALSE(rows.front().e[static_cast<int>(PairType::SS)]);  // overdamped at 0.05
  for (std::size_t i = 1; i < rows.size(); ++i) {
    // e_SS grows with delta; e_LL does not depend on it.
    if (rows[i - 1].e[2]) {
      EXPECT_GT(*rows[i].e[2], *rows[i - 1].e[2]);
    }
    EXPECT_DOUBLE_EQ(*rows[i].e[0], *rows[0].e[0]);
  }
  EXPECT_THROW(restitution_table(0.0, 1.0, 5), std::invalid_argument);
  EXPECT_THROW(restitution_table(0.5, 0.4, 5), std::invalid_argument);
  EXPECT_THROW(restitution_table(0.1, 1.0, 5, ContactMaterial{0.0, 0.01}), std::invalid_argument);
}
