// pair_forces: the vectorised pair loop against a brute-force sum over all pairs with the
// scalar ContactModel::normal_force, its independence of the list's extra pairs and of
// a near list (bit for bit), and normal_force_select() against normal_force() bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <tuple>
#include <vector>

#include "producer/contact_model.hpp"
#include "producer/near_list.hpp"
#include "producer/pair_forces.hpp"
#include "producer/periodic.hpp"
#include "producer_test_util.hpp"

using namespace jamlines::producer;
using namespace jamlines::producer::testing;
using jamlines::Box;

namespace {

struct Forces {
  std::vector<double> f;  // 3 per particle
  ContactSums sums;
};

ContactModel::Params model_params(double dt) {
  ContactModel::Params m;
  m.kappa_n = 1.0;
  m.gamma_n = 0.0136;
  m.dt = dt;
  return m;
}

/// What the integrator passes: positions wrapped with the radius, velocities.
struct Packed {
  Packed4Array pos, vel;
  double r_max = 0.0;
};
Packed pack(const Particles& p) {
  Packed k;
  for (std::size_t i = 0; i < p.size(); ++i) {
    k.pos.push_back(Packed4{{p.x[i], p.y[i], p.z[i], p.radius[i]}});
    k.vel.push_back(Packed4{{p.vx[i], p.vy[i], p.vz[i], 0.0}});
    k.r_max = std::max(k.r_max, p.radius[i]);
  }
  return k;
}

/// contact_forces() over the Verlet list; with near_shell > 0 over a near list of that
/// shell filtered from it.
Forces library_forces(const Particles& p, const Box& box, const ContactModel::Params& m, double skin, double rate,
                      double margin, double near_shell = 0.0) {
  NeighborList list(skin);
  list.build(p, box);
  Packed k = pack(p);
  PairForceInput in;
  in.position = k.pos.data();
  in.velocity = k.vel.data();
  in.n = p.size();
  in.r_max = k.r_max;
  in.box = box;
  in.strain_rate = rate;
  in.touch_margin = margin;
  Packed4Array out;
  Forces r;
  NearList near(near_shell > 0.0 ? near_shell : 1.0);
  if (near_shell > 0.0) {
    near.prepare(p.size());
    near.build(in, list);
  }
  contact_forces(in, list, m, out, &r.sums, near_shell > 0.0 ? &near : nullptr);
  r.f.assign(3 * p.size(), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int a = 0; a < 3; ++a) r.f[3 * i + static_cast<std::size_t>(a)] = out[i].v[a];
  return r;
}

/// Every pair, scalar, in the simplest form of docs/conventions.md §2.
Forces brute_forces(const Particles& p, const Box& box, const ContactModel::Params& m, double rate, double margin) {
  const MinimumImage mi(box);
  Forces r;
  r.f.assign(3 * p.size(), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      const double d[3] = {mi.x(p.x[i] - p.x[j]), mi.y(p.y[i] - p.y[j]), mi.z(p.z[i] - p.z[j])};
      const double dist = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const double alpha = p.radius[i] + p.radius[j] - dist;
      if (alpha <= -margin) continue;
      const double vn = ((p.vx[i] - p.vx[j]) * d[0] + (p.vy[i] - p.vy[j]) * d[1] + (p.vz[i] - p.vz[j]) * d[2]) / dist;
      const double fn = ContactModel::normal_force(m, alpha, -vn - rate * dist);
      for (int a = 0; a < 3; ++a) {
        r.f[3 * i + static_cast<std::size_t>(a)] += fn * d[a] / dist;
        r.f[3 * j + static_cast<std::size_t>(a)] -= fn * d[a] / dist;
      }
      if (alpha > 0.0) {
        ++r.sums.contacts;
        r.sums.potential_energy += 0.5 * m.kappa_n * alpha * alpha;
        r.sums.virial += m.kappa_n * alpha * dist;
        r.sums.virial_damping += (fn - m.kappa_n * alpha) * dist;
      }
    }
  return r;
}

}  // namespace

class PairForcesVsBruteForce : public ::testing::TestWithParam<std::tuple<double, double>> {};

TEST_P(PairForcesVsBruteForce, SameForcesAndSumsOnDenseRandomConfigurations) {
  // Random starts with many overlaps (phi = 0.55) and random velocities, particles on
  // every face (the minimum-image lanes) and lists longer than one vector.
  const auto [delta, x_s] = GetParam();
  const std::int64_t n = delta < 0.3 ? 1500 : 400;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    auto [p, box] = random_start(n, delta, x_s, delta < 0.3 ? 0.3 : 0.55, seed);
    const auto m = model_params(0.002);
    const double rate = seed % 2 ? 1e-3 : -2e-3, margin = 1e-3;
    const Forces lib = library_forces(p, box, m, 0.3 * delta, rate, margin);
    const Forces ref = brute_forces(p, box, m, rate, margin);
    ASSERT_GT(ref.sums.contacts, p.size() / 4) << "too few contacts to test anything";
    double fmax = 0.0;
    for (double v : ref.f) fmax = std::max(fmax, std::abs(v));
    for (std::size_t k = 0; k < ref.f.size(); ++k)
      ASSERT_NEAR(lib.f[k], ref.f[k], 1e-12 * fmax) << "particle " << k / 3 << " seed " << seed;
    EXPECT_EQ(lib.sums.contacts, ref.sums.contacts);
    EXPECT_NEAR(lib.sums.potential_energy, ref.sums.potential_energy, 1e-12 * ref.sums.potential_energy);
    EXPECT_NEAR(lib.sums.virial, ref.sums.virial, 1e-12 * ref.sums.virial);
    EXPECT_NEAR(lib.sums.virial_damping, ref.sums.virial_damping, 1e-10 * std::abs(ref.sums.virial));
  }
}

TEST_P(PairForcesVsBruteForce, ListExtrasLeaveTheTouchingSumsAlone) {
  // The forces depend only on which pairs touch: a list with a 5x larger skin gives the
  // same bits.
  const auto [delta, x_s] = GetParam();
  const std::int64_t n = delta < 0.3 ? 1500 : 400;
  auto [p, box] = random_start(n, delta, x_s, delta < 0.3 ? 0.3 : 0.55, 7);
  const auto m = model_params(0.002);
  const Forces a = library_forces(p, box, m, 0.1 * delta, 5e-4, 1e-3);
  const Forces b = library_forces(p, box, m, 0.5 * delta, 5e-4, 1e-3);
  ASSERT_GT(a.sums.contacts, 0u);
  ASSERT_EQ(a.f.size(), b.f.size());
  EXPECT_EQ(std::memcmp(a.f.data(), b.f.data(), a.f.size() * sizeof(double)), 0);
  EXPECT_EQ(a.sums.potential_energy, b.sums.potential_energy);
  EXPECT_EQ(a.sums.contacts, b.sums.contacts);
}

TEST_P(PairForcesVsBruteForce, NearListGivesTheSameBits) {
  // The pair loop over a near list (near_list.hpp) evaluates the same pairs in the same
  // order as over the Verlet list it was filtered from: the same forces and sums to the
  // bit, with particles on every face, for a shell that keeps many non-touching pairs and
  // one that keeps few.
  const auto [delta, x_s] = GetParam();
  const std::int64_t n = delta < 0.3 ? 1500 : 400;
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    auto [p, box] = random_start(n, delta, x_s, delta < 0.3 ? 0.3 : 0.55, 20 + seed);
    const auto m = model_params(0.002);
    const double skin = 0.3 * delta, rate = seed % 2 ? 1e-3 : -2e-3, margin = 1e-3;
    for (double shell : {0.2 * skin, 1.5 * margin}) {  // the thinnest: just above the touch margin, as it must be
      const Forces a = library_forces(p, box, m, skin, rate, margin);
      const Forces b = library_forces(p, box, m, skin, rate, margin, shell);
      ASSERT_GT(a.sums.contacts, p.size() / 4) << "too few contacts to test anything";
      ASSERT_EQ(a.f.size(), b.f.size());
      EXPECT_EQ(std::memcmp(a.f.data(), b.f.data(), a.f.size() * sizeof(double)), 0)
          << "shell " << shell << ", seed " << seed;
      EXPECT_EQ(a.sums.contacts, b.sums.contacts);
      EXPECT_EQ(a.sums.potential_energy, b.sums.potential_energy);
      EXPECT_EQ(a.sums.virial, b.sums.virial);
      EXPECT_EQ(a.sums.virial_damping, b.sums.virial_damping);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Deltas, PairForcesVsBruteForce,
                         ::testing::Values(std::make_tuple(0.15, 0.2), std::make_tuple(0.41, 0.3),
                                           std::make_tuple(0.73, 0.3), std::make_tuple(1.0, 0.0),
                                           std::make_tuple(0.41, 1.0)));

TEST(PairForces, CoincidentCentresGetAFixedAntisymmetricForceAlongX) {
  // A random start can put two centres on the same point: the pair then gets the force
  // normal_force(r_i + r_j, -(v_i - v_j)_x) along +x on i (the larger index) and its
  // opposite on j, never NaN. Eleven such pairs, isolated from everything else in a
  // dilute box, fill more than one 8-lane vector of the pair loop and a partial one.
  auto [p, box] = random_start(400, 0.5, 0.3, 0.02, 11);
  const auto m = model_params(0.002);
  const MinimumImage mi(box);
  auto isolated = [&](std::size_t i) {  // no other particle within 3 r_max of i
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (k == i) continue;
      const double d[3] = {mi.x(p.x[i] - p.x[k]), mi.y(p.y[i] - p.y[k]), mi.z(p.z[i] - p.z[k])};
      if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < 9.0 * 0.25) return false;
    }
    return true;
  };
  std::vector<std::pair<std::size_t, std::size_t>> pairs;  // (on top, moved), both isolated before the move
  std::vector<char> used(p.size(), 0);
  for (std::size_t i = 0; i < p.size() && pairs.size() < 11; ++i) {
    if (used[i] || !isolated(i)) continue;
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if (!used[j] && isolated(j)) {
        pairs.emplace_back(i, j);
        used[i] = used[j] = 1;
        break;
      }
  }
  ASSERT_EQ(pairs.size(), 11u) << "too few isolated particles to test";
  const Forces before = library_forces(p, box, m, 0.1, 0.0, 1e-3);
  for (auto [a, b] : pairs) p.x[b] = p.x[a], p.y[b] = p.y[a], p.z[b] = p.z[a];
  for (double shell : {0.0, 0.02}) {  // over the Verlet list, and over a near list
    const Forces lib = library_forces(p, box, m, 0.1, 0.0, 1e-3, shell);
    for (double v : lib.f) ASSERT_TRUE(std::isfinite(v));
    EXPECT_EQ(lib.sums.contacts, before.sums.contacts) << "coincident pairs are left out of the sums";
    for (auto [a, b] : pairs) {
      const std::size_t i = std::max(a, b), j = std::min(a, b);
      const double fn = ContactModel::normal_force(m, p.radius[i] + p.radius[j], -(p.vx[i] - p.vx[j]));
      ASSERT_GT(fn, 0.0);
      EXPECT_EQ(lib.f[3 * i], fn) << "pair " << i << ", " << j << ", shell " << shell;
      EXPECT_EQ(lib.f[3 * i + 1], 0.0);
      EXPECT_EQ(lib.f[3 * i + 2], 0.0);
      EXPECT_EQ(lib.f[3 * j], -fn) << "pair " << i << ", " << j << ", shell " << shell;
      EXPECT_EQ(lib.f[3 * j + 1], 0.0);
      EXPECT_EQ(lib.f[3 * j + 2], 0.0);
    }
  }
}

TEST(ContactModel, SelectFormIsBitIdenticalToTheBranchingForm) {
  // The vectorised loop uses normal_force_select(); every case of normal_force() (whole
  // step in contact, contact beginning or ending within the step, no contact, zero
  // impulse, tensile clipping) must give the same bits.
  for (const bool clip : {false, true}) {
    ContactModel::Params p = model_params(0.01);
    p.clip_tensile = clip;
    const double values[] = {-1e-2, -5e-3, -1e-3, -5e-4, -1e-9, -0.0, 0.0, 1e-9, 5e-4, 1e-3, 5e-3, 1e-2, 0.1};
    for (double alpha : values)
      for (double rate : {-1.0, -0.2, -0.1, -0.05, -1e-7, 0.0, 1e-7, 0.05, 0.1, 0.2, 1.0}) {
        const double a = ContactModel::normal_force(p, alpha, rate), b = ContactModel::normal_force_select(p, alpha, rate);
        EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "alpha " << alpha << " alpha_dot " << rate << " clip " << clip;
      }
    // alpha exactly at the window edge |alpha_dot| dt / 2.
    EXPECT_EQ(ContactModel::normal_force(p, 5e-4, 0.1), ContactModel::normal_force_select(p, 5e-4, 0.1));
    EXPECT_EQ(ContactModel::normal_force(p, 5e-4, -0.1), ContactModel::normal_force_select(p, 5e-4, -0.1));
  }
}
