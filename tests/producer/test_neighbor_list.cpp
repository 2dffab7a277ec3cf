// neighbor_list: finds every touching pair (brute force reference) over random
// configurations and size ratios, also while the box is compressed step by step; and the
// near list filtered from it (near_list.hpp) stays complete and changes no bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <tuple>

#include "producer/near_list.hpp"
#include "producer_test_util.hpp"

using namespace jamlines::producer;
using namespace jamlines::producer::testing;
using jamlines::Box;

class ListVsBruteForce : public ::testing::TestWithParam<std::tuple<double, double>> {};

namespace {
/// Particle count for a scene: enough large particles at delta = 0.15 for a box edge
/// above twice the large-large cutoff.
std::int64_t count_for(double delta) { return delta < 0.3 ? 1500 : 400; }

/// The densest phi (<= want) at which the box still fits the minimum image with `skin`.
double fitting_phi(const Scene& s, double want, double skin) {
  const double solid = 4.0 / 3.0 * std::numbers::pi *
                       (static_cast<double>(s.n_large) * std::pow(s.r_large, 3) +
                        static_cast<double>(s.n_small) * std::pow(s.r_small, 3));
  const double cut = 2.0 * (s.n_large > 0 ? s.r_large : s.r_small) + skin;
  return std::min(want, solid / std::pow(2.05 * cut, 3));
}

/// The compression tests' dynamics (skin 0.2 of the smallest diameter) and how far they
/// compress from 0.3 (towards 0.6, as far as the minimum image allows).
struct Compression {
  DynamicsParams dp;
  double phi_end = 0.0;
};
Compression compression_of(const Scene& scene) {
  Compression c;
  c.dp.contact = make_contact_params(scene, {}, 50.0);
  c.dp.skin = 0.2 * (scene.n_small > 0 ? 2.0 * scene.r_small : 1.0);
  c.phi_end = fitting_phi(scene, 0.6, c.dp.skin);
  return c;
}
}  // namespace

TEST_P(ListVsBruteForce, HoldsEveryTouchingPairOfRandomConfigurations) {
  const auto [delta, x_s] = GetParam();
  const std::int64_t n = count_for(delta);
  const Scene scene = scene_of(n, delta, x_s);
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const double phi = fitting_phi(scene, 0.3 + 0.05 * static_cast<double>(seed % 8), 0.1 * delta);  // up to 0.65
    auto [p, box] = random_start(n, delta, x_s, phi, seed);
    // Large-small pairs from the side the cost model picks, and (alternating) forced.
    const auto side = static_cast<NeighborList::LargeSmallSide>(seed % 3);
    NeighborList list(0.1 * delta, side);
    list.build(p, box);
    if (side != NeighborList::LargeSmallSide::Auto && p.n_large > 0 && p.n_large < p.size()) {
      EXPECT_EQ(list.searched_from_large(), side == NeighborList::LargeSmallSide::FromLarge) << "seed " << seed;
    }
    const auto ref = touching_pairs(p, box, 0.1 * delta);  // everything within the skin
    std::size_t found = 0;
    for (const auto& [i, j] : ref) found += listed(list, i, j) ? 1 : 0;
    EXPECT_EQ(found, ref.size()) << "seed " << seed;
    // Nothing beyond the skin, each pair once, every list sorted.
    EXPECT_EQ(list.pairs(), ref.size()) << "seed " << seed;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto* nb = list.neighbors(i);
      EXPECT_TRUE(std::is_sorted(nb, nb + list.count(i)));
      for (std::uint32_t k = 0; k < list.count(i); ++k) EXPECT_LT(nb[k], i);
    }
  }
}

TEST_P(ListVsBruteForce, StaysCompleteUnderCompressionAndMotion) {
  // A warm gas compressed from phi = 0.3 to 0.6: at every step, every pair that touches
  // (or is within the force loop's margin) must be in the list the integrator uses.
  const auto [delta, x_s] = GetParam();
  const std::int64_t n = count_for(delta);
  const auto [dp, phi_end] = compression_of(scene_of(n, delta, x_s));
  ASSERT_GT(phi_end, 0.4);
  auto [p, box] = random_start(n, delta, x_s, 0.3, 5, 0.5);
  Dynamics d(std::move(p), box, dp);
  const int steps = 600;
  const double s_end = std::cbrt(0.3 / phi_end);
  for (int k = 1; k <= steps; ++k) {
    const double u = static_cast<double>(k) / steps, um = (k - 0.5) / steps;
    d.step(1.0 + (s_end - 1.0) * u, 1.0 + (s_end - 1.0) * um, (s_end - 1.0) / (steps * d.dt()));
    if (k % 20 != 0 && k > 20) continue;  // every step at first, then every 20th
    for (const auto& [i, j] : touching_pairs(d.particles(), d.box()))
      ASSERT_TRUE(listed(d.list(), i, j)) << "step " << k << " pair " << i << " " << j;
  }
  EXPECT_GT(d.list().builds(), 1);
}

TEST_P(ListVsBruteForce, NearListStaysCompleteAndLeavesTheTrajectoryBitIdentical) {
  // The same compression with a near list (near_list.hpp) and without, from a hot
  // start (velocities 0.5, shell 1/6 of the skin, jamlines-produce's defaults when the skin
  // was 0.3: the near list would not last even widened, so most steps run over the Verlet
  // list), a warm one (0.1: the nominal shell would not last, builds widen it,
  // integrator.hpp) and a cool one (0.02, strong background damping against the overlaps
  // of the random start, slow compression, shell 1/2 of the skin: most steps run over the
  // near list). Checked: every touching pair is in the near list a step used; in the warm
  // run some of those lists had a widened shell; in the cool run most checked steps used
  // one, each build lasting several steps; positions and velocities are those of the run
  // without a near list, bit for bit.
  const auto [delta, x_s] = GetParam();
  const std::int64_t n = count_for(delta);
  const auto [dp, phi_end] = compression_of(scene_of(n, delta, x_s));
  for (double v0 : {0.5, 0.1, 0.02}) {
    auto [p0, box] = random_start(n, delta, x_s, 0.3, 5, v0);
    const double phi1 = v0 < 0.1 ? 0.3 + 0.1 * (phi_end - 0.3) : phi_end;  // the cool run: slowly
    DynamicsParams plain = dp, with_near = dp;

    if (v0 < 0.1) plain.gamma_b = with_near.gamma_b = 0.2;  // and it stays cool
    with_near.near_shell = v0 < 0.1 ? dp.skin / 2.0 : dp.skin / 6.0;
    Dynamics a(p0, box, plain), b(p0, box, with_near);
    const int steps = 600;
    const double s_end = std::cbrt(0.3 / phi1);
    int near_checks = 0, widened_checks = 0;
    for (int k = 1; k <= steps; ++k) {
      const double u = static_cast<double>(k) / steps, um = (k - 0.5) / steps;
      a.step(1.0 + (s_end - 1.0) * u, 1.0 + (s_end - 1.0) * um, (s_end - 1.0) / (steps * a.dt()));
      b.step(1.0 + (s_end - 1.0) * u, 1.0 + (s_end - 1.0) * um, (s_end - 1.0) / (steps * b.dt()));
      if (k % 10 != 0 && k > 20) continue;
      const NearList* near = b.near_list();
      if (near != nullptr) {
        ++near_checks;
        if (near->built_shell() > near->shell()) ++widened_checks;
        std::vector<std::uint64_t> held;
        for (std::size_t q = 0; q < near->pairs(); ++q)
          held.push_back(static_cast<std::uint64_t>(near->owner()[q]) * static_cast<std::uint64_t>(n) +
                         near->partner()[q]);
        std::sort(held.begin(), held.end());
        for (const auto& [i, j] : touching_pairs(b.particles(), b.box()))
          ASSERT_TRUE(std::binary_search(held.begin(), held.end(), static_cast<std::uint64_t>(i) * n + j))
              << "step " << k << " pair " << i << " " << j;
      }
      const Particles& pa = a.particles();
      const Particles& pb = b.particles();
      using Column = std::vector<double> Particles::*;
      for (Column v : {&Particles::x, &Particles::y, &Particles::z, &Particles::vx, &Particles::vy, &Particles::vz})
        ASSERT_TRUE(pa.*v == pb.*v) << "v0 " << v0 << ", step " << k;
    }
    if (v0 == 0.1) {
      EXPECT_GT(widened_checks, 0) << "the warm run should check near lists of a widened shell";
    }
    if (v0 < 0.1) {
      EXPECT_GT(b.near_builds(), 0);
      EXPECT_LT(b.near_builds(), steps / 4) << "each build should last several steps";
      EXPECT_GT(near_checks, 40);
    }
  }
}

TEST_P(ListVsBruteForce, BothLargeSmallSearchSidesGiveTheSameRows) {
  // The large-small pairs found from the large side (written into the small particles'
  // rows, then sorted) and from the small side: the same rows, entry by entry, in
  // ascending order (neighbor_list.hpp), so that the side changes the speed only.
  const auto [delta, x_s] = GetParam();
  const std::int64_t n = count_for(delta);
  const double skin = 0.1 * delta;
  auto [p, box] = random_start(n, delta, x_s, fitting_phi(scene_of(n, delta, x_s), 0.6, skin), 7);
  NeighborList from_large(skin, NeighborList::LargeSmallSide::FromLarge);
  NeighborList from_small(skin, NeighborList::LargeSmallSide::FromSmall);
  from_large.build(p, box);
  from_small.build(p, box);
  ASSERT_EQ(from_large.pairs(), from_small.pairs());
  EXPECT_GT(from_large.pairs(), 0u);
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_EQ(from_large.count(i), from_small.count(i)) << "row " << i;
    const std::uint32_t* a = from_large.neighbors(i);
    const std::uint32_t* b = from_small.neighbors(i);
    ASSERT_TRUE(std::is_sorted(a, a + from_large.count(i))) << "row " << i;
    for (std::uint32_t k = 0; k < from_large.count(i); ++k) ASSERT_EQ(a[k], b[k]) << "row " << i << " entry " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(SizeRatios, ListVsBruteForce,
                         ::testing::Values(std::make_tuple(0.15, 0.2), std::make_tuple(0.15, 0.6),
                                           std::make_tuple(0.41, 0.3), std::make_tuple(0.73, 0.5),
                                           std::make_tuple(1.0, 0.5), std::make_tuple(0.41, 0.0),
                                           std::make_tuple(0.41, 1.0)));

TEST(NeighborList, RebuildTestCountsTheBoxDeformation) {
  // Two particles at rest relative to the affine flow: pure compression alone must
  // trigger a rebuild once it eats half the skin.
  Particles p = Particles::custom({0.5, 0.5}, {1.0, 1.0}, 2);
  p.set_position(0, {1.0, 2.5, 2.5});
  p.set_position(1, {2.5, 2.5, 2.5});
  const Box box = Box::cubic(5.0);
  NeighborList list(0.1);
  list.build(p, box);
  EXPECT_NEAR(list.allowed_displacement(box), 0.05, 1e-9);
  // Scaled by s: room s (1 + skin) - 1 shrinks to zero at s = 1 / 1.1.
  EXPECT_NEAR(list.allowed_displacement(box.scaled(0.95)), 0.5 * (0.95 * 1.1 - 1.0), 1e-9);
  EXPECT_LT(list.allowed_displacement(box.scaled(0.9)), 0.0);
  // Expansion never makes room smaller than the skin.
  EXPECT_GE(list.allowed_displacement(box.scaled(1.2)), 0.05 - 1e-9);
}

TEST(NeighborList, RejectsABoxTooSmallForTheMinimumImage) {
  Particles p = Particles::custom({0.5, 0.5}, {1.0, 1.0}, 2);
  p.set_position(1, {1.0, 0.0, 0.0});
  NeighborList list(0.1);
  EXPECT_THROW(list.build(p, Box::cubic(2.1)), std::invalid_argument);
  EXPECT_NO_THROW(list.build(p, Box::cubic(2.3)));
}

TEST(NeighborList, ListsThatFillTheirRowExactlyOrOverflowKeepEveryPair) {
  // The last particle gets exactly k partners within the cutoff (the initial row holds
  // 16), among many candidates just beyond it in the same cells: a full row must not be
  // overwritten by the rejected candidates that follow, and a longer list must grow.
  for (const int k : {15, 16, 17, 40}) {
    const double skin = 0.1, cut = 1.0 + skin;
    const int far = 60;
    const std::size_t n = static_cast<std::size_t>(k + far + 1);
    Particles p = Particles::custom(std::vector<double>(n, 0.5), std::vector<double>(n, 1.0), n);
    const jamlines::Vec3 c{5.0, 5.0, 5.0};
    // Partners on a sphere (golden-angle spiral) at 0.98 cut; the far ones at 1.05-1.6 cut.
    auto on_sphere = [&](int m, int of, double r) {
      const double zz = 1.0 - 2.0 * (m + 0.5) / of, rho = std::sqrt(1.0 - zz * zz), a = 2.399963 * m;
      return jamlines::Vec3{c[0] + r * rho * std::cos(a), c[1] + r * rho * std::sin(a), c[2] + r * zz};
    };
    // Partners at even indices, so that accepted and rejected
    // candidates mix in every cell.
    for (int m = 0; m < k; ++m) p.set_position(static_cast<std::size_t>(2 * m), on_sphere(m, k, 0.98 * cut));
    std::vector<bool> used(n - 1, false);
    for (int m = 0; m < k; ++m) used[static_cast<std::size_t>(2 * m)] = true;
    int f = 0;
    for (std::size_t q = 0; q + 1 < n; ++q)
      if (!used[q]) p.set_position(q, on_sphere(f, far, (1.05 + 0.55 * f / far) * cut)), ++f;
    p.set_position(n - 1, c);
    const Box box = Box::cubic(10.0);
    NeighborList list(skin);
    list.build(p, box);
    EXPECT_EQ(list.count(n - 1), static_cast<std::uint32_t>(k)) << "k = " << k;
    const auto ref = touching_pairs(p, box, skin);
    for (const auto& [i, j] : ref) EXPECT_TRUE(listed(list, i, j)) << "k = " << k << ": pair " << i << ", " << j;
    EXPECT_EQ(list.pairs(), ref.size()) << "k = " << k;
  }
}

TEST(NeighborList, TinySizeRatioReachesEveryLargeSmallPair) {
  // delta = 0.008 with many small particles: the small grid's cells (capped at ~4 per
  // particle) are ~0.05, so the large-small cutoff ~0.5 spans more cells than a search
  // stencil holds (8 each way); the grid must be coarsened rather than pairs lost.
  const std::size_t nl = 12, ns = 150000, n = nl + ns;
  std::vector<double> radius(n, 0.004), mass(n, 1.0);
  for (std::size_t i = 0; i < nl; ++i) radius[i] = 0.5;
  Particles p = Particles::custom(radius, mass, nl);
  const Box box = Box::cubic(4.0);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 4.0);
  for (std::size_t i = 0; i < n; ++i) p.set_position(i, {u(rng), u(rng), u(rng)});
  const double skin = 0.0008;
  NeighborList list(skin);
  list.build(p, box);
  std::size_t pairs = 0, found = 0;
  for (std::size_t j = nl; j < n; ++j)
    for (std::size_t i = 0; i < nl; ++i) {
      const jamlines::Vec3 d = box.minimum_image({p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]});
      if (std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) < 0.504 + skin) {
        ++pairs;
        found += listed(list, j, i) ? 1 : 0;
      }
    }
  EXPECT_GT(pairs, 10000u);
  EXPECT_EQ(found, pairs);
}
