// pair_forces: the vectorised pair loop against a brute-force sum over all pairs with
// ContactModel::normal_force, its independence of the list's extra pairs and of a near list
// (bit for bit), normal_force() against the law written with branches, and the AVX-512 lane
// instantiation of normal_force() and pair_force() against the double one, bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <tuple>
#include <vector>

#include "producer/avx512_lanes.hpp"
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

namespace {

/// The law of docs/conventions.md §2 with branches, written independently of
/// ContactModel::normal_force: the whole-step case, else the spring and the window's impulse.
double branching_normal_force(const ContactModel::Params& p, double alpha, double alpha_dot) {
  const double h = 0.5 * p.dt * alpha_dot;
  double f;
  if (alpha > (h < 0.0 ? -h : h)) {
    f = p.kappa_n * alpha + p.gamma_n * alpha_dot;
  } else {
    const double up = alpha + h > 0.0 ? alpha + h : 0.0;
    const double down = alpha - h > 0.0 ? alpha - h : 0.0;
    const double impulse = up - down;
    f = (alpha > 0.0 ? p.kappa_n * alpha : 0.0) + (impulse != 0.0 ? p.gamma_n * impulse / p.dt : 0.0);
  }
  return (p.clip_tensile && f < 0.0) ? 0.0 : f;
}

/// Every case of the law: whole step in contact, contact beginning or ending within the
/// step, no contact, zero impulse, alpha exactly at the window edge |alpha_dot| dt / 2.
std::vector<std::pair<double, double>> law_cases() {
  std::vector<std::pair<double, double>> c;
  const double values[] = {-1e-2, -5e-3, -1e-3, -5e-4, -1e-9, -0.0, 0.0, 1e-9, 5e-4, 1e-3, 5e-3, 1e-2, 0.1};
  for (double alpha : values)
    for (double rate : {-1.0, -0.2, -0.1, -0.05, -1e-7, -0.0, 0.0, 1e-7, 0.05, 0.1, 0.2, 1.0})
      c.emplace_back(alpha, rate);
  c.emplace_back(5e-4, 0.1);
  c.emplace_back(5e-4, -0.1);
  return c;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

TEST(ContactModel, NormalForceIsTheBranchingLaw) {
  for (const bool clip : {false, true}) {
    ContactModel::Params p = model_params(0.01);
    p.clip_tensile = clip;
    for (auto [alpha, rate] : law_cases())
      EXPECT_TRUE(
          same_bits(ContactModel::normal_force(p, alpha, rate), branching_normal_force(p, alpha, rate)))
          << "alpha " << alpha << " alpha_dot " << rate << " clip " << clip;
  }
}

#if defined(__AVX512F__) && defined(__AVX512VL__)
JAMLINES_AVX512_BEGIN
namespace {
/// Calls f with the indices of inputs 8 at a time (the last group padded with the last
/// input); returns, per input, its lane of each vector f returned.
template <class F>
std::vector<std::vector<double>> in_lanes(std::size_t count, F f) {
  std::vector<std::vector<double>> out;
  for (std::size_t k = 0; k < count; k += 8) {
    std::size_t idx[8];
    for (std::size_t l = 0; l < 8; ++l) idx[l] = std::min(k + l, count - 1);
    const std::vector<lanes::Lanes8> r = f(idx);
    for (std::size_t l = 0; l < 8 && k + l < count; ++l) {
      std::vector<double> lane;
      for (const lanes::Lanes8& v : r) {
        alignas(64) double a[8];
        _mm512_store_pd(a, v.v);
        lane.push_back(a[l]);
      }
      out.push_back(lane);
    }
  }
  return out;
}
lanes::Lanes8 gather(const std::vector<double>& v, const std::size_t* idx) {
  alignas(64) double a[8];
  for (int l = 0; l < 8; ++l) a[l] = v[idx[l]];
  return lanes::Lanes8(_mm512_load_pd(a));
}
}  // namespace
JAMLINES_AVX512_END
#endif

TEST(ContactModel, LanesInstantiationIsBitIdenticalToTheDoubleOne) {
#if defined(__AVX512F__) && defined(__AVX512VL__)
  // The near list's kernel runs the law with lanes::Lanes8, the batched loop with double.
  using lanes::Lanes8;
  const auto cases = law_cases();
  std::vector<double> al, ad;
  for (auto [a, d] : cases) al.push_back(a), ad.push_back(d);
  for (const bool clip : {false, true}) {
    ContactModel::Params p = model_params(0.01);
    p.clip_tensile = clip;
    const auto got = in_lanes(cases.size(), [&](const std::size_t* idx) {
      return std::vector<Lanes8>{ContactModel::normal_force(p, gather(al, idx), gather(ad, idx))};
    });
    for (std::size_t c = 0; c < cases.size(); ++c)
      EXPECT_TRUE(same_bits(got[c][0], ContactModel::normal_force(p, al[c], ad[c])))
          << "alpha " << al[c] << " alpha_dot " << ad[c] << " clip " << clip;
  }
  // pair_force over random separations near contact, velocities of both signs, strain
  // rates of both signs and coincident centres (r2 = 0).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> col[8];  // dx dy dz rsum r2 dvx dvy dvz
  for (int k = 0; k < 203; ++k) {
    const bool coincident = k % 7 == 3;
    const double dx = coincident ? 0.0 : u(rng), dy = coincident ? 0.0 : u(rng),
                 dz = coincident ? 0.0 : u(rng);
    const double r2 = (dx * dx + dy * dy) + dz * dz;
    const double rsum = std::sqrt(r2) + 2e-3 * u(rng);
    const double v[] = {dx, dy, dz, rsum, r2, u(rng), u(rng), u(rng)};
    for (int a = 0; a < 8; ++a) col[a].push_back(v[a]);
  }
  ContactModel::Params p = model_params(0.01);
  for (const bool clip : {false, true}) {
    p.clip_tensile = clip;
    const std::size_t count = col[0].size();
    for (const double rate : {0.0, 3e-3, -3e-3}) {
      const auto got = in_lanes(count, [&](const std::size_t* idx) {
        const auto L = [&](int a) { return gather(col[a], idx); };
        const auto f =
            ContactModel::pair_force(p, L(0), L(1), L(2), L(3), L(4), L(5), L(6), L(7), Lanes8(rate));
        return std::vector<Lanes8>{f.fx, f.fy, f.fz, f.alpha, f.fn, f.r};
      });
      for (std::size_t c = 0; c < count; ++c) {
        const auto f = ContactModel::pair_force(p, col[0][c], col[1][c], col[2][c], col[3][c], col[4][c],
                                                col[5][c], col[6][c], col[7][c], rate);
        const double want[] = {f.fx, f.fy, f.fz, f.alpha, f.fn, f.r};
        for (int a = 0; a < 6; ++a)
          EXPECT_TRUE(same_bits(got[c][static_cast<std::size_t>(a)], want[a]))
              << "case " << c << " output " << a;
      }
    }
  }
#else
  GTEST_SKIP() << "built without AVX-512F/VL: the near list's kernel runs the batched loop";
#endif
}
