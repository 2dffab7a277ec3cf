// Two-particle head-on collisions LL, LS, SS at several delta reproduce the contact
// duration t_c and restitution e of docs/conventions.md §2 (eqs. A1, A5) with gamma_b = 0.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <tuple>

#include "producer/contact_model.hpp"
#include "producer/integrator.hpp"

using namespace jamlines::producer;
using jamlines::Box;

namespace {

struct Collision {
  double t_c = 0.0, e = 0.0;
  std::size_t steps = 0;
};

/// Particles 0 and 1 approach along x; returns the measured contact duration (overlap
/// zero crossings, linearly interpolated between steps) and |v_rel out| / |v_rel in|.
Collision collide(const Scene& scene, PairType type, double dt_factor, double v0) {
  const ContactModel::Params cp = make_contact_params(scene, {}, dt_factor);
  const bool a_large = type != PairType::SS, b_large = type == PairType::LL;
  const double ra = a_large ? scene.r_large : scene.r_small, rb = b_large ? scene.r_large : scene.r_small;
  const double ma = a_large ? scene.m_large : scene.m_small, mb = b_large ? scene.m_large : scene.m_small;
  Particles p = Particles::custom({ra, rb}, {ma, mb}, static_cast<std::size_t>(a_large) + static_cast<std::size_t>(b_large));
  const double gap = 0.2 * (ra + rb);
  p.set_position(0, {5.0 - 0.5 * (ra + rb + gap), 5.0, 5.0});
  p.set_position(1, {5.0 + 0.5 * (ra + rb + gap), 5.0, 5.0});
  // Equal and opposite momenta: the centre of mass stays at rest.
  p.set_velocity(0, {v0 * mb / (ma + mb), 0.0, 0.0});
  p.set_velocity(1, {-v0 * ma / (ma + mb), 0.0, 0.0});
  DynamicsParams dp;
  dp.contact = cp;
  dp.gamma_b = 0.0;
  dp.skin = 0.1 * (ra + rb);
  Dynamics d(std::move(p), Box::cubic(10.0), dp);
  auto overlap = [&] {
    const auto& q = d.particles();
    return ra + rb - std::abs(q.x[1] - q.x[0]);
  };
  Collision c;
  double t_in = -1.0, t_out = -1.0, prev = overlap();
  const double dt = cp.dt;
  for (std::size_t k = 1; k < 100000 && t_out < 0.0; ++k) {
    d.step();
    const double a = overlap();
    if (prev <= 0.0 && a > 0.0) t_in = (static_cast<double>(k) - a / (a - prev)) * dt;
    if (prev > 0.0 && a <= 0.0 && t_in >= 0.0) t_out = (static_cast<double>(k) - a / (a - prev)) * dt;
    prev = a;
    c.steps = k;
  }
  // A pair that separated within the last step still gets the rest of that step's
  // dashpot impulse (contact_model.hpp): measure a few steps later.
  for (int k = 0; k < 10; ++k) d.step();
  c.t_c = t_out - t_in;
  c.e = (d.particles().vx[1] - d.particles().vx[0]) / v0;
  return c;
}

Scene scene_for(double delta) {
  Scene s;
  s.n_large = 2;
  s.n_small = 2;
  s.delta = delta;
  s.r_small = 0.5 * delta;
  s.m_large = std::numbers::pi / 6.0;
  s.m_small = s.m_large * delta * delta * delta;
  return s;
}

}  // namespace

class HeadOn : public ::testing::TestWithParam<std::tuple<PairType, double>> {};

TEST_P(HeadOn, ReproducesContactDurationAndRestitution) {
  const auto [type, delta] = GetParam();
  const Scene scene = scene_for(delta);
  const ContactModel::Params cp = make_contact_params(scene, {}, 50.0);
  const auto t = static_cast<std::size_t>(type);
  // The run's dt is set by the fastest type present (SS here): slower types are resolved
  // better, so each type is also checked at its own t_c / 50 below.
  for (double v0 : {0.01, 0.023, 0.05, 0.1}) {
    const Collision c = collide(scene, type, 50.0, v0);
    EXPECT_NEAR(c.t_c / cp.t_c[t], 1.0, 0.005) << to_string(type) << " v0 " << v0;
    EXPECT_NEAR(c.e / cp.restitution[t], 1.0, 0.005) << to_string(type) << " v0 " << v0;
  }
  Scene own = scene;
  if (type == PairType::LL) own.n_small = 0;
  if (type == PairType::LS) own.n_small = 1, own.n_large = 1;
  if (type == PairType::SS) own.n_large = 0;
  const ContactModel::Params op = make_contact_params(own, {}, 50.0);
  ASSERT_EQ(op.fastest, type);
  const Collision c = collide(own, type, 50.0, 0.05);
  EXPECT_NEAR(c.t_c / op.t_c[t], 1.0, 0.005);
  EXPECT_NEAR(c.e / op.restitution[t], 1.0, 0.005);
}

INSTANTIATE_TEST_SUITE_P(PairTypesAndSizeRatios, HeadOn,
                         ::testing::Combine(::testing::Values(PairType::LL, PairType::LS, PairType::SS),
                                            ::testing::Values(0.15, 0.41, 0.73)),
                         [](const auto& param_info) {
                           return std::string(to_string(std::get<0>(param_info.param))) + "_delta" +
                                  std::to_string(static_cast<int>(std::round(100 * std::get<1>(param_info.param))));
                         });

TEST(HeadOn, SecondOrderInDt) {
  // The velocity prediction and the impulse-consistent switch-on of the dashpot keep e
  // second order: halving dt quarters the error (a first-order scheme would only halve
  // it, and scatter with the phase of the contact relative to the step grid).
  const Scene scene = scene_for(0.15);
  auto worst = [&](double f) {
    const double e_exact = make_contact_params(scene, {}, f).restitution[2];
    double err = 0.0;
    for (double v0 : {0.01, 0.017, 0.029, 0.05})
      err = std::max(err, std::abs(collide(scene, PairType::SS, f, v0).e - e_exact));
    return err;
  };
  const double err1 = worst(20.0), err2 = worst(40.0);
  EXPECT_GT(err1 / err2, 3.5) << err1 << " " << err2;
  EXPECT_LT(err1 / err2, 4.5) << err1 << " " << err2;
}
