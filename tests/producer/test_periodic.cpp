// Periodic boundaries: contacts across a face and at the box corner give the hand-derived
// forces, and a particle crossing the boundary many times stays in the box and collides.
#include <gtest/gtest.h>

#include <cmath>

#include "producer_test_util.hpp"

using namespace jamlines::producer;
using namespace jamlines::producer::testing;
using jamlines::Box;

namespace {
DynamicsParams elastic(double dt) {
  DynamicsParams dp;
  dp.contact.kappa_n = 1.0;
  dp.contact.gamma_n = 0.0;
  dp.contact.dt = dt;
  dp.gamma_b = 0.0;
  dp.skin = 0.1;
  return dp;
}
}  // namespace

TEST(Periodic, ContactAcrossAFace) {
  // Centres at x = 0.1 and x = L - 0.3 touch through the face x = 0: distance 0.4, overlap 0.6.
  Particles p = Particles::custom({0.5, 0.5}, {1.0, 1.0}, 2);
  const double L = 5.0;
  p.set_position(0, {0.1, 2.0, 2.0});
  p.set_position(1, {L - 0.3, 2.0, 2.0});
  Dynamics d(std::move(p), Box::cubic(L), elastic(0.01));
  const auto& q = d.particles();
  // Force on 0 points from 1 to 0 through the face: +x, magnitude kappa alpha = 0.6.
  EXPECT_NEAR(q.fx[0], 0.6, 1e-14);
  EXPECT_NEAR(q.fx[1], -0.6, 1e-14);
  EXPECT_EQ(q.fy[0], 0.0);
  EXPECT_EQ(q.fz[1], 0.0);
}

TEST(Periodic, ContactsAtTheBoxCorner) {
  // Eight particles near the eight corners of the box, each 0.4 from its corner along
  // every axis: all are images of one cube of edge 0.8 around the corner. Edge neighbours
  // (distance 0.8) overlap by 0.2; face diagonals (0.8 sqrt 2 = 1.13) do not touch.
  const double L = 4.0, e = 0.4;
  Particles p = Particles::custom(std::vector<double>(8, 0.5), std::vector<double>(8, 1.0), 8);
  for (std::size_t i = 0; i < 8; ++i)
    p.set_position(i, {(i & 1) ? L - e : e, (i & 2) ? L - e : e, (i & 4) ? L - e : e});
  Dynamics d(std::move(p), Box::cubic(L), elastic(0.01));
  const auto& q = d.particles();
  for (std::size_t i = 0; i < 8; ++i) {
    // Three contacts of force 0.2, each pushing away from the corner (into the box) along
    // one axis: +0.2 for a particle near 0 on that axis, -0.2 near L.
    const double sx = (i & 1) ? -1.0 : 1.0, sy = (i & 2) ? -1.0 : 1.0, sz = (i & 4) ? -1.0 : 1.0;
    EXPECT_NEAR(q.fx[i], sx * 0.2, 1e-14) << i;
    EXPECT_NEAR(q.fy[i], sy * 0.2, 1e-14) << i;
    EXPECT_NEAR(q.fz[i], sz * 0.2, 1e-14) << i;
  }
  EXPECT_EQ(touching_pairs(q, d.box()).size(), 12u);
}

TEST(Periodic, ParticleCrossingTheBoundaryManyTimes) {
  // A fast particle on a diagonal path through an elastic obstacle at the box centre
  // crosses every face many times; it must stay in [0, L), hit the obstacle whenever the
  // paths meet, and conserve momentum and (to O(dt^2)) energy.
  const double L = 3.0;
  Particles p = Particles::custom({0.5, 0.2}, {1.0, 0.1}, 1);
  p.set_position(0, {1.5, 1.5, 1.5});
  p.set_position(1, {0.3, 0.2, 0.1});
  p.set_velocity(1, {1.0, 0.7, 0.31});
  Dynamics d(std::move(p), Box::cubic(L), elastic(0.002));
  const double e0 = kinetic_energy(d.particles()) + potential_energy(d.particles(), d.box());
  const double px0 = 0.1 * 1.0;
  int crossings = 0, contacts_seen = 0;
  bool touching = false;
  double prev = d.particles().x[1];
  for (int k = 0; k < 100000; ++k) {
    d.step();
    const auto& q = d.particles();
    for (std::size_t i = 0; i < 2; ++i)
      for (double c : {q.x[i], q.y[i], q.z[i]}) ASSERT_TRUE(c >= 0.0 && c < L) << "step " << k;
    if (std::abs(q.x[1] - prev) > 0.5 * L) ++crossings;
    prev = q.x[1];
    const bool t = !touching_pairs(q, d.box()).empty();
    contacts_seen += (t && !touching) ? 1 : 0;
    touching = t;
  }
  EXPECT_GT(crossings, 20);
  EXPECT_GT(contacts_seen, 3);
  const auto& q = d.particles();
  EXPECT_NEAR(q.mass[0] * q.vx[0] + q.mass[1] * q.vx[1], px0, 1e-13);
  const double e1 = kinetic_energy(q) + potential_energy(q, d.box());
  EXPECT_NEAR(e1 / e0, 1.0, 1e-4);
}
