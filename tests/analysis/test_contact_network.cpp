// test_contact_network: the cell-list search equals the O(N^2) search on random bidisperse
// packings (delta 0.15 ... 1, thin and flat boxes), every quantity is invariant under a
// periodic translation and under relabelling, and bad input gets a clear error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "analysis/contact_network.hpp"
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
};

/// N particles at uniform random positions, a fraction of them small (r_S = delta / 2),
/// in a box of the given aspect ratio sized for volume fraction phi (overlaps allowed).
Config random_config(std::size_t n, double delta, double x_small_number, double phi, std::uint64_t seed,
                     Vec3 aspect = {1, 1, 1}) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Config c;
  double vol = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool small = u(rng) < x_small_number;
    const double r = small ? 0.5 * delta : 0.5;
    c.info.radius.push_back(r);
    c.info.species.push_back(small ? Species::Small : Species::Large);
    vol += 4.0 / 3.0 * M_PI * r * r * r;
  }
  const double scale = std::cbrt(vol / phi / (aspect[0] * aspect[1] * aspect[2]));
  c.frame.box = Box({scale * aspect[0], scale * aspect[1], scale * aspect[2]});
  for (std::size_t i = 0; i < n; ++i)
    c.frame.position.push_back(
        {u(rng) * c.frame.box.edge(0), u(rng) * c.frame.box.edge(1), u(rng) * c.frame.box.edge(2)});
  return c;
}

struct Pair {
  std::uint32_t i, j;
  double overlap;
  bool operator==(const Pair&) const = default;
};

std::vector<Pair> brute_force(const Config& c) {
  std::vector<Pair> out;
  const std::size_t n = c.info.size();
  for (std::uint32_t i = 0; i < n; ++i)
    for (std::uint32_t j = i + 1; j < n; ++j) {
      Vec3 d{};
      for (std::size_t a = 0; a < 3; ++a) d[a] = c.frame.position[i][a] - c.frame.position[j][a];
      d = c.frame.box.minimum_image(d);
      const double dist = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const double alpha = c.info.radius[i] + c.info.radius[j] - dist;
      if (alpha > 0) out.push_back({i, j, alpha});
    }
  return out;
}

struct SearchCase {
  const char* name;
  std::size_t n;
  double delta, x_small, phi;
  Vec3 aspect;
};

class CellListSearch : public ::testing::TestWithParam<SearchCase> {};

TEST_P(CellListSearch, EqualsBruteForce) {
  const SearchCase& sc = GetParam();
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const Config c = random_config(sc.n, sc.delta, sc.x_small, sc.phi, seed, sc.aspect);
    ja::ContactNetwork net;
    net.compute(c.info, c.frame);
    const auto expect = brute_force(c);
    ASSERT_EQ(net.size(), expect.size()) << "seed " << seed;
    for (std::size_t k = 0; k < expect.size(); ++k) {
      const auto& got = net.contacts()[k];
      ASSERT_EQ(got.i, expect[k].i);
      ASSERT_EQ(got.j, expect[k].j);
      EXPECT_NEAR(got.overlap, expect[k].overlap, 1e-14);
      EXPECT_EQ(got.type, ja::pair_type(c.info.species[got.i], c.info.species[got.j]));
      // n_ij points from j to i: x_j + |x_ij| n_ij is x_i modulo the box.
      for (std::size_t a = 0; a < 3; ++a) {
        double back = c.frame.position[got.j][a] + got.distance * got.normal[a] - c.frame.position[got.i][a];
        back -= c.frame.box.edge(static_cast<int>(a)) * std::round(back / c.frame.box.edge(static_cast<int>(a)));
        EXPECT_NEAR(back, 0.0, 1e-12);
      }
      EXPECT_NEAR(got.overlap, c.info.radius[got.i] + c.info.radius[got.j] - got.distance, 1e-15);
    }
    // Buffers are reused: a second compute on the same object gives the same result.
    const auto first = net.contacts();
    net.compute(c.info, c.frame);
    ASSERT_EQ(net.size(), first.size());
    for (std::size_t k = 0; k < first.size(); ++k) EXPECT_EQ(net.contacts()[k].overlap, first[k].overlap);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Packings, CellListSearch,
    ::testing::Values(SearchCase{"delta015", 1500, 0.15, 0.9, 0.75, {1, 1, 1}},
                      SearchCase{"delta015_few_large", 3000, 0.15, 0.99, 0.7, {1, 1, 1}},
                      SearchCase{"delta041", 800, 0.41, 0.6, 0.7, {1, 1, 1}},
                      SearchCase{"delta073", 800, 0.73, 0.5, 0.7, {1, 1, 1}},
                      SearchCase{"mono", 500, 1.0, 0.0, 0.7, {1, 1, 1}},
                      SearchCase{"only_small", 500, 0.3, 1.0, 0.7, {1, 1, 1}},
                      SearchCase{"flat_box", 900, 0.41, 0.5, 0.7, {4, 4, 1}},
                      SearchCase{"thin_rod", 600, 0.5, 0.5, 0.7, {1, 1, 8}},
                      SearchCase{"tiny", 12, 0.6, 0.5, 0.3, {1, 1, 1}}),
    [](const auto& tp) { return std::string(tp.param.name); });

TEST(CellListSearch, SpeciesLabelledAgainstTheirSizes) {
  // "Small" particles that are the larger ones (a type map can do that): the mixed search
  // then runs from the Small grid; the contacts must not change.
  Config c = random_config(1200, 0.2, 0.9, 0.75, 21);
  for (auto& s : c.info.species) s = s == Species::Large ? Species::Small : Species::Large;
  ja::ContactNetwork net;
  net.compute(c.info, c.frame);
  const auto expect = brute_force(c);
  ASSERT_EQ(net.size(), expect.size());
  for (std::size_t k = 0; k < expect.size(); ++k) {
    EXPECT_EQ(net.contacts()[k].i, expect[k].i);
    EXPECT_EQ(net.contacts()[k].j, expect[k].j);
    EXPECT_NEAR(net.contacts()[k].overlap, expect[k].overlap, 1e-14);
  }
}

/// Every number of a SnapshotQuantities, for comparisons.
std::vector<double> flatten(const ja::SnapshotQuantities& q) {
  std::vector<double> v;
  auto o = [&](const std::optional<double>& x) { v.push_back(x ? *x : -12345.0); };
  for (double x : {static_cast<double>(q.n_large), static_cast<double>(q.n_small),
                   static_cast<double>(q.ntilde_large), static_cast<double>(q.ntilde_small), q.phi, q.phi_tilde, q.P,
                   q.E_pot})
    v.push_back(x);
  for (auto x : {q.n_L, q.n_S, q.c_L, q.c_S, q.phi_tilde_L, q.phi_tilde_S, q.Z, q.Z_tilde, q.Z_tilde_LL, q.Z_tilde_LS,
                 q.Z_tilde_SS, q.Z_tilde_SL, q.P_L, q.P_S})
    o(x);
  for (std::size_t t = 0; t < 3; ++t) {
    v.push_back(static_cast<double>(q.contacts[t]));
    v.push_back(static_cast<double>(q.core_contacts[t]));
    o(q.alpha_mean[t]);
    o(q.alpha_max[t]);
    o(q.pressure_by_type[t]);
    for (const auto& row : q.stress_by_type[t])
      for (double x : row) v.push_back(x);
  }
  return v;
}

void expect_close(const std::vector<double>& a, const std::vector<double>& b, double rel) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k)
    EXPECT_NEAR(a[k], b[k], rel * std::max(1e-3, std::abs(a[k]))) << "entry " << k;
}

TEST(Invariance, PeriodicTranslationAndRelabelling) {
  // A jammed-like random packing (overlaps ~ 5 %) at delta = 0.41.
  Config c = random_config(600, 0.41, 0.7, 0.9, 77);
  ja::SnapshotAnalyzer an;
  const auto base = flatten(an.analyze(c.info, c.frame));
  ASSERT_GT(an.rattlers().non_rattler_count(), 0u);

  Config moved = c;
  const Vec3 shift{0.37 * c.frame.box.edge(0), -1.91, 5.3};
  for (auto& x : moved.frame.position) x = moved.frame.box.wrap({x[0] + shift[0], x[1] + shift[1], x[2] + shift[2]});
  expect_close(flatten(an.analyze(moved.info, moved.frame)), base, 1e-11);

  Config perm = c;
  std::vector<std::size_t> p(c.info.size());
  std::iota(p.begin(), p.end(), 0);
  std::shuffle(p.begin(), p.end(), std::mt19937_64(5));
  for (std::size_t k = 0; k < p.size(); ++k) {
    perm.frame.position[k] = c.frame.position[p[k]];
    perm.info.radius[k] = c.info.radius[p[k]];
    perm.info.species[k] = c.info.species[p[k]];
  }
  expect_close(flatten(an.analyze(perm.info, perm.frame)), base, 1e-11);
  // Non-rattler status follows the particle.
  std::vector<std::uint8_t> keep_perm = an.rattlers().non_rattler();
  an.analyze(c.info, c.frame);
  for (std::size_t k = 0; k < p.size(); ++k) EXPECT_EQ(keep_perm[k], an.rattlers().non_rattler()[p[k]]);
}

TEST(BadInput, IdenticalPositionsNameBothParticles) {
  Config c = random_config(50, 0.5, 0.5, 0.3, 3);
  c.frame.position[31] = c.frame.position[7];
  ja::ContactNetwork net;
  try {
    net.compute(c.info, c.frame);
    FAIL() << "no error";
  } catch (const ja::CoincidentParticlesError& e) {
    EXPECT_EQ(e.first(), 7u);
    EXPECT_EQ(e.second(), 31u);
    const std::string m = e.what();
    EXPECT_NE(m.find("particles 7 and 31"), std::string::npos) << m;
    EXPECT_NE(m.find("identical positions"), std::string::npos) << m;
  }
  EXPECT_FALSE(net.computed());
  EXPECT_THROW(net.contacts(), std::logic_error);
  // The same point through the boundary (exactly representable: 0.5 + 4 - 4 == 0.5).
  c.frame.box = Box::cubic(4.0);
  c.info.radius = {0.5, 0.5, 0.5};
  c.info.species = {Species::Large, Species::Large, Species::Large};
  c.frame.position = {{0.5, 1.0, 2.0}, {2.0, 2.0, 2.0}, {4.5, 1.0, -2.0}};
  EXPECT_THROW(net.compute(c.info, c.frame), ja::CoincidentParticlesError);
}

TEST(BadInput, NonFinitePositionsRadiiAndSmallBoxes) {
  Config c = random_config(20, 0.5, 0.5, 0.3, 4);
  ja::ContactNetwork net;
  Config bad = c;
  bad.frame.position[5][1] = std::nan("");
  EXPECT_THROW(net.compute(bad.info, bad.frame), std::invalid_argument);
  bad = c;
  bad.info.radius[2] = 0.0;
  EXPECT_THROW(net.compute(bad.info, bad.frame), std::invalid_argument);
  bad = c;
  bad.info.radius.pop_back();
  EXPECT_THROW(net.compute(bad.info, bad.frame), std::invalid_argument);
  bad = c;
  bad.frame.box = Box({1.5, 10, 10});  // shorter than 4 r_L: a contact's image is ambiguous
  EXPECT_THROW(net.compute(bad.info, bad.frame), std::invalid_argument);
  // Empty and single-particle frames are fine.
  Config one;
  one.frame.box = Box::cubic(3.0);
  net.compute(one.info, one.frame);
  EXPECT_EQ(net.size(), 0u);
  one.info.radius = {0.5};
  one.info.species = {Species::Large};
  one.frame.position = {{1, 1, 1}};
  net.compute(one.info, one.frame);
  EXPECT_EQ(net.size(), 0u);
  EXPECT_EQ(net.degree(), std::vector<std::uint32_t>{0});
}

TEST(BadInput, OneSpeciesOnlyReportsTheOtherAsAbsent) {
  Config c = random_config(300, 0.3, 1.0, 0.8, 9);  // small particles only
  ja::SnapshotAnalyzer an;
  const auto& q = an.analyze(c.info, c.frame);
  EXPECT_EQ(q.n_large, 0u);
  EXPECT_FALSE(q.n_L.has_value());
  EXPECT_FALSE(q.c_L.has_value());
  EXPECT_FALSE(q.phi_tilde_L.has_value());
  EXPECT_FALSE(q.Z_tilde_LL.has_value());
  EXPECT_FALSE(q.Z_tilde_LS.has_value());
  EXPECT_FALSE(q.P_L.has_value());
  EXPECT_FALSE(q.pressure_by_type[0].has_value());
  EXPECT_FALSE(q.pressure_by_type[1].has_value());
  ASSERT_TRUE(q.P_S.has_value());
  EXPECT_DOUBLE_EQ(*q.P_S, q.P);
  EXPECT_GT(q.P, 0.0);
  // Without a large species the length unit is the small diameter.
  EXPECT_DOUBLE_EQ(q.length_unit, 0.3);
}

}  // namespace
