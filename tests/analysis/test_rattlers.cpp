// test_rattlers: the k-core equals naive repeated removal (random graphs, a chain that
// unravels one particle per pass) and a vacancy-and-cage lattice with known rattlers.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "analysis/rattlers.hpp"
#include "analysis/series.hpp"

namespace ja = jamlines::analysis;
using Edge = std::pair<std::uint32_t, std::uint32_t>;
using jamlines::Box;
using jamlines::Species;
using jamlines::Vec3;

namespace {

/// Naive rattler removal as the paper describes it (Sec. IV): remove every vertex with
/// fewer than k remaining neighbours, recount, repeat until nothing changes. Returns the
/// survivors and the number of passes that removed something.
std::vector<std::uint8_t> naive_core(std::size_t n, const std::vector<Edge>& edges, int k, int* passes = nullptr) {
  std::vector<std::uint8_t> alive(n, 1);
  int p = 0;
  while (true) {
    std::vector<int> deg(n, 0);
    for (const auto& [a, b] : edges)
      if (alive[a] && alive[b]) {
        ++deg[a];
        ++deg[b];
      }
    bool changed = false;
    for (std::size_t i = 0; i < n; ++i)
      if (alive[i] && deg[i] < k) {
        alive[i] = 0;
        changed = true;
      }
    if (!changed) break;
    ++p;
  }
  if (passes) *passes = p;
  return alive;
}

/// Core number by definition: the largest k whose naive k-core holds the vertex.
std::vector<int> naive_core_numbers(std::size_t n, const std::vector<Edge>& edges) {
  std::vector<int> core(n, 0);
  for (int k = 1;; ++k) {
    const auto alive = naive_core(n, edges, k);
    bool any = false;
    for (std::size_t i = 0; i < n; ++i)
      if (alive[i]) {
        core[i] = k;
        any = true;
      }
    if (!any) break;
  }
  return core;
}

std::vector<Edge> random_graph(std::size_t n, double p, std::mt19937_64& rng) {
  std::bernoulli_distribution coin(p);
  std::vector<Edge> e;
  for (std::uint32_t a = 0; a < n; ++a)
    for (std::uint32_t b = a + 1; b < n; ++b)
      if (coin(rng)) e.emplace_back(a, b);
  return e;
}

TEST(KCore, EqualsNaiveRemovalOnRandomGraphs) {
  std::mt19937_64 rng(20240607);
  for (int trial = 0; trial < 60; ++trial) {
    const std::size_t n = 5 + static_cast<std::size_t>(trial) * 3;
    const double p = std::uniform_real_distribution<double>(0.5, 8.0)(rng) / static_cast<double>(n);
    auto edges = random_graph(n, p, rng);
    std::shuffle(edges.begin(), edges.end(), rng);  // the graph builder must not need sorted input
    const auto expect_cores = naive_core_numbers(n, edges);
    for (int k : {1, 2, 3, 4, 5}) {
      ja::Rattlers r(ja::RattlerOptions{k});
      r.compute(n, std::span<const Edge>(edges));
      EXPECT_EQ(r.core_number(), expect_cores) << "trial " << trial;
      const auto alive = naive_core(n, edges, k);
      EXPECT_EQ(r.non_rattler(), alive) << "trial " << trial << " k " << k;
      std::size_t count = 0;
      for (auto a : alive) count += a;
      EXPECT_EQ(r.non_rattler_count(), count);
    }
  }
}

TEST(KCore, LongChainUnravelsOnePerPass) {
  // A K5 (every vertex degree 4: a 4-core) and a chain v_1..v_m: v_i touches v_{i-1},
  // v_{i+1} and two core vertices (degree 4), the last one v_m touches v_{m-1} and three core
  // vertices, the first v_1 only v_2 and two core vertices (degree 3). Removing v_1 leaves
  // v_2 with 3, and so on: m passes, and at the end only the K5 is left.
  const std::uint32_t m = 40, core_n = 5;
  std::vector<Edge> edges;
  for (std::uint32_t a = 0; a < core_n; ++a)
    for (std::uint32_t b = a + 1; b < core_n; ++b) edges.emplace_back(a, b);
  auto v = [&](std::uint32_t i) { return core_n + i; };  // i in [0, m)
  for (std::uint32_t i = 0; i < m; ++i) {
    if (i + 1 < m) edges.emplace_back(v(i), v(i + 1));
    edges.emplace_back(v(i), i % core_n);
    edges.emplace_back(v(i), (i + 1) % core_n);
    if (i + 1 == m) edges.emplace_back(v(i), (i + 2) % core_n);
  }
  const std::size_t n = core_n + m;
  int passes = 0;
  const auto alive = naive_core(n, edges, 4, &passes);
  EXPECT_EQ(passes, static_cast<int>(m));  // the construction does what it says
  ja::Rattlers r;  // k = 4
  r.compute(n, std::span<const Edge>(edges));
  EXPECT_EQ(r.non_rattler(), alive);
  EXPECT_EQ(r.non_rattler_count(), core_n);
  for (std::uint32_t i = 0; i < m; ++i) EXPECT_EQ(r.core_number()[v(i)], 3);
  for (std::uint32_t i = 0; i < core_n; ++i) EXPECT_EQ(r.core_number()[i], 4);
  EXPECT_EQ(r.core_number(), naive_core_numbers(n, edges));
}

TEST(KCore, EmptyAndEdgelessGraphs) {
  ja::Rattlers r;
  r.compute(0, std::span<const Edge>());
  EXPECT_EQ(r.non_rattler_count(), 0u);
  r.compute(7, std::span<const Edge>());
  EXPECT_EQ(r.non_rattler_count(), 0u);
  EXPECT_EQ(r.core_number(), std::vector<int>(7, 0));
  const std::vector<Edge> bad = {{0, 9}};
  EXPECT_THROW(r.compute(3, std::span<const Edge>(bad)), std::invalid_argument);
  EXPECT_THROW(ja::Rattlers().core_number(), std::logic_error);
}

/// Simple cubic lattice (a = 0.99, r_L = 0.5, every LL overlap 0.01) with a vacancy at
/// site (0,0,0); a small particle (r_S = 0.35) in the vacancy, off-centre towards +x+y+z by
/// s = 0.2 so that it touches exactly the three sites (a,0,0), (0,a,0), (0,0,a) (distance
/// 0.8391 < 0.85); and a small particle caged at the centre of cell (2,2,2), 0.8574 from its
/// eight corners, touching none.
struct Cage {
  jamlines::RunInfo info;
  jamlines::Frame frame;
  std::size_t touching_small = 0, caged_small = 0;
};

Cage vacancy_and_cage(int n = 4) {
  const double a = 0.99;
  Cage c;
  c.frame.box = Box::cubic(n * a);
  auto add = [&](Vec3 x, double r, Species s) {
    c.frame.position.push_back(c.frame.box.wrap(x));
    c.info.radius.push_back(r);
    c.info.species.push_back(s);
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        if (i || j || k) add({i * a + 0.3, j * a + 0.3, k * a + 0.3}, 0.5, Species::Large);
  c.touching_small = c.info.size();
  add({0.3 + 0.2, 0.3 + 0.2, 0.3 + 0.2}, 0.35, Species::Small);
  c.caged_small = c.info.size();
  add({2.5 * a + 0.3, 2.5 * a + 0.3, 2.5 * a + 0.3}, 0.35, Species::Small);
  return c;
}

TEST(Cage, SmallParticlesAreRattlersTheLatticeIsNot) {
  Cage c = vacancy_and_cage();
  ja::SnapshotAnalyzer an;
  const auto& q = an.analyze(c.info, c.frame);
  const auto& deg = an.network().degree();
  EXPECT_EQ(deg[c.touching_small], 3u);
  EXPECT_EQ(deg[c.caged_small], 0u);
  EXPECT_TRUE(an.rattlers().is_rattler(c.touching_small));
  EXPECT_TRUE(an.rattlers().is_rattler(c.caged_small));
  const std::size_t nl = 63;
  EXPECT_EQ(q.n_large, nl);
  EXPECT_EQ(q.ntilde_large, nl);  // vacancy neighbours keep 5 LL contacts >= 4
  EXPECT_EQ(q.ntilde_small, 0u);
  EXPECT_DOUBLE_EQ(*q.n_S, 0.0);
  EXPECT_DOUBLE_EQ(*q.c_S, 0.5);
  EXPECT_EQ(q.contacts[0], 3u * 64u - 6u);
  EXPECT_EQ(q.contacts[1], 3u);
  EXPECT_EQ(q.core_contacts[1], 0u);
  EXPECT_DOUBLE_EQ(*q.Z_tilde_LL, 2.0 * (3 * 64 - 6) / 63.0);
  EXPECT_DOUBLE_EQ(*q.Z_tilde_LS, 0.0);
  EXPECT_DOUBLE_EQ(*q.Z, 2.0 * (3 * 64 - 6 + 3) / 65.0);
  // k = 6 unravels everything: the vacancy's neighbours have 5 LL contacts, and each
  // removal leaves a neighbour with 5 in the 6-regular lattice.
  ja::SnapshotAnalyzer an6(ja::RattlerOptions{6});
  EXPECT_EQ(an6.analyze(c.info, c.frame).ntilde_large, 0u);
}

}  // namespace
