// contact_model: t_c, e and the dt rule against docs/conventions.md §2 check values and eq. (A1-A5).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "producer/contact_model.hpp"
#include "producer/scene.hpp"

using namespace jamlines::producer;

namespace {
Scene scene_of(std::int64_t nl, std::int64_t ns, double delta) {
  Scene s;
  s.n_large = nl;
  s.n_small = ns;
  s.delta = delta;
  s.r_small = 0.5 * delta;
  s.m_large = std::numbers::pi / 6.0;
  s.m_small = s.m_large * delta * delta * delta;
  return s;
}
}  // namespace

TEST(ContactModel, CheckValuesOfSpecAtDelta015) {
  // docs/conventions.md §2: gamma_n = 0.0136, delta = 0.15: t_c^SS ~ 0.096, e_SS ~ 0.478, e_LS ~ 0.60, e_LL ~ 0.96.
  const auto p = make_contact_params(scene_of(80, 5920, 0.15), {}, 50.0);
  EXPECT_NEAR(p.t_c[2], 0.096, 0.001);
  EXPECT_NEAR(p.restitution[2], 0.478, 0.002);
  EXPECT_NEAR(p.restitution[1], 0.60, 0.01);
  EXPECT_NEAR(p.restitution[0], 0.96, 0.005);
  EXPECT_EQ(p.fastest, PairType::SS);
  EXPECT_DOUBLE_EQ(p.dt, p.t_c[2] / 50.0);
}

TEST(ContactModel, ReducedMassesOfAppendixA) {
  const double d = 0.41;
  const auto p = make_contact_params(scene_of(10, 10, d), {}, 50.0);
  const double mll = std::numbers::pi / 12.0;  // eq. (A2)
  EXPECT_NEAR(p.reduced_mass[0], mll, 1e-15);
  EXPECT_NEAR(p.reduced_mass[2], mll * d * d * d, 1e-15);                           // eq. (A3)
  EXPECT_NEAR(p.reduced_mass[1], 2.0 * mll * d * d * d / (1.0 + d * d * d), 1e-15);  // eq. (A4)
  // Undamped limit: t_c = pi sqrt(m_ij / kappa).
  ContactMaterial m;
  m.gamma_n = 0.0;
  const auto q = make_contact_params(scene_of(10, 10, d), m, 50.0);
  for (int t = 0; t < 3; ++t) {
    EXPECT_NEAR(q.t_c[static_cast<std::size_t>(t)], std::numbers::pi * std::sqrt(q.reduced_mass[static_cast<std::size_t>(t)]), 1e-14);
    EXPECT_DOUBLE_EQ(q.restitution[static_cast<std::size_t>(t)], 1.0);
  }
}

TEST(ContactModel, TimeStepFromFastestPresentPairType) {
  // SS when N_S >= 2, else LS when both species exist, else LL.
  EXPECT_EQ(make_contact_params(scene_of(100, 2, 0.41), {}, 50.0).fastest, PairType::SS);
  const auto one_small = make_contact_params(scene_of(100, 1, 0.41), {}, 50.0);
  EXPECT_EQ(one_small.fastest, PairType::LS);
  EXPECT_FALSE(one_small.present[2]);
  EXPECT_DOUBLE_EQ(one_small.dt, one_small.t_c[1] / 50.0);
  const auto mono = make_contact_params(scene_of(100, 0, 0.41), {}, 25.0);
  EXPECT_EQ(mono.fastest, PairType::LL);
  EXPECT_DOUBLE_EQ(mono.dt, mono.t_c[0] / 25.0);
  const auto all_small = make_contact_params(scene_of(0, 100, 0.41), {}, 50.0);
  EXPECT_EQ(all_small.fastest, PairType::SS);
  EXPECT_FALSE(all_small.present[0]);
}

TEST(ContactModel, RejectsBadParametersNamingTheFlag) {
  ContactMaterial m;
  m.gamma_n = -1.0;
  EXPECT_THROW(m.validate(), std::invalid_argument);
  m.gamma_n = 0.01;
  m.kappa_n = 0.0;
  try {
    m.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--kappa-n"), std::string::npos);
  }
  // e_SS becomes imaginary below delta ~ 0.056 (docs/conventions.md §2): overdamped SS contacts.
  try {
    (void)make_contact_params(scene_of(10, 10, 0.05), {}, 50.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--gamma-n"), std::string::npos);
  }
  // The same delta is fine when no SS or LS contact can occur.
  EXPECT_NO_THROW((void)make_contact_params(scene_of(10, 0, 0.05), {}, 50.0));
}

TEST(ContactModel, NormalForceAndClipping) {
  ContactModel::Params p;
  p.kappa_n = 2.0;
  p.gamma_n = 0.5;
  EXPECT_DOUBLE_EQ(ContactModel::normal_force(p, 0.01, 0.2), 2.0 * 0.01 + 0.5 * 0.2);
  EXPECT_DOUBLE_EQ(ContactModel::normal_force(p, 0.01, -1.0), 0.02 - 0.5);  // tensile, not clipped
  p.clip_tensile = true;
  EXPECT_DOUBLE_EQ(ContactModel::normal_force(p, 0.01, -1.0), 0.0);
}
