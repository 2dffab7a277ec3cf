// test_bond_order: Steinhardt's Q6 and the crystal-like fraction on lattices whose values
// are known in closed form (fcc, simple cubic), on the species and type filters, and on a random
// packing, where both must be small.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis/bond_order.hpp"
#include "analysis/contact_network.hpp"

namespace ja = jamlines::analysis;
using jamlines::Box;
using jamlines::Species;
using jamlines::Vec3;

namespace {

struct Packing {
  Box box;
  std::vector<Vec3> position;
  std::vector<double> radius;
  std::vector<Species> species;
};

// An fcc crystal of k^3 cubic cells (4 k^3 spheres) with nearest neighbours at distance 1,
// radius r slightly above 1/2 so that exactly the 12 nearest neighbours touch.
Packing fcc(int k, double r) {
  Packing p;
  const double a = std::sqrt(2.0);  // cubic cell edge for nearest-neighbour distance 1
  p.box = Box({k * a, k * a, k * a});
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int x = 0; x < k; ++x)
    for (int y = 0; y < k; ++y)
      for (int z = 0; z < k; ++z)
        for (const Vec3& b : basis) {
          p.position.push_back({(x + b[0]) * a, (y + b[1]) * a, (z + b[2]) * a});
          p.radius.push_back(r);
          p.species.push_back(Species::Large);
        }
  return p;
}

Packing simple_cubic(int k, double r) {
  Packing p;
  p.box = Box({1.0 * k, 1.0 * k, 1.0 * k});
  for (int x = 0; x < k; ++x)
    for (int y = 0; y < k; ++y)
      for (int z = 0; z < k; ++z) {
        p.position.push_back({x + 0.0, y + 0.0, z + 0.0});
        p.radius.push_back(r);
        p.species.push_back(Species::Large);
      }
  return p;
}

ja::BondOrder order_of(const Packing& p, Species of = Species::Large, ja::PairType type = ja::PairType::LL) {
  ja::ContactNetwork net;
  net.compute(p.box, p.position, p.radius, p.species);
  return ja::bond_order(net, p.species, type, of);
}

}  // namespace

TEST(BondOrder, FccCrystalHasItsClosedFormQ6AndIsAllCrystal) {
  const auto o = order_of(fcc(4, 0.505));
  EXPECT_EQ(o.bonds, 4u * 64u * 12u / 2u);
  ASSERT_TRUE(o.Q_global);
  EXPECT_NEAR(*o.Q_global, 0.57452, 1e-4);  // Steinhardt, Nelson, Ronchetti (1983), Table I
  ASSERT_TRUE(o.crystal_fraction);
  EXPECT_DOUBLE_EQ(*o.crystal_fraction, 1.0);
}

TEST(BondOrder, SimpleCubicHasItsQ6AndTooFewContactsToCountAsCrystal) {
  const auto o = order_of(simple_cubic(5, 0.505));
  EXPECT_EQ(o.bonds, 125u * 3u);
  EXPECT_NEAR(*o.Q_global, 0.35355, 1e-4);  // sqrt(2)/4
  // Six contacts each, all ordered, but fewer than the seven that the criterion asks.
  EXPECT_DOUBLE_EQ(*o.crystal_fraction, 0.0);
}

TEST(BondOrder, RandomPackingIsNeitherOrderedNorCrystal) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Packing p;
  const int n = 2000;
  const double r = 0.5, phi = 0.7;  // heavily overlapping: ~10 contacts each
  const double edge = std::cbrt(n * 4.0 / 3.0 * M_PI * r * r * r / phi);
  p.box = Box({edge, edge, edge});
  for (int i = 0; i < n; ++i) {
    p.position.push_back({u(rng) * edge, u(rng) * edge, u(rng) * edge});
    p.radius.push_back(r);
    p.species.push_back(Species::Large);
  }
  const auto o = order_of(p);
  ASSERT_GT(o.bonds, 5000u);
  EXPECT_LT(*o.Q_global, 0.05);
  EXPECT_LT(*o.crystal_fraction, 0.02);
}

TEST(BondOrder, OnlyTheRequestedTypeAndSpeciesCount) {
  auto p = fcc(3, 0.505);
  // Half the sites small (same radius: the geometry stays fcc), so LL contacts are a subset.
  for (std::size_t i = 0; i < p.species.size(); i += 2) p.species[i] = Species::Small;
  ja::ContactNetwork net;
  net.compute(p.box, p.position, p.radius, p.species);
  const auto ll = ja::bond_order(net, p.species, ja::PairType::LL, Species::Large);
  std::size_t ll_count = 0;
  for (const auto& c : net.contacts()) ll_count += c.type == ja::PairType::LL;
  EXPECT_EQ(ll.bonds, ll_count);
  // No small particles at all: the fraction of an absent species does not exist.
  auto q = fcc(2, 0.505);
  ja::ContactNetwork n2;
  n2.compute(q.box, q.position, q.radius, q.species);
  const auto none = ja::bond_order(n2, q.species, ja::PairType::SS, Species::Small);
  EXPECT_EQ(none.bonds, 0u);
  EXPECT_FALSE(none.Q_global);
  EXPECT_FALSE(none.crystal_fraction);
}

TEST(BondOrder, BadOptionsAreRefusedByName) {
  auto p = fcc(2, 0.505);
  ja::ContactNetwork net;
  net.compute(p.box, p.position, p.radius, p.species);
  ja::BondOrderOptions o;
  o.l = 0;
  EXPECT_THROW(
      {
        try {
          ja::bond_order(net, p.species, ja::PairType::LL, Species::Large, o);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("l must be"), std::string::npos);
          throw;
        }
      },
      std::invalid_argument);
  std::vector<Species> short_list(3, Species::Large);
  EXPECT_THROW(ja::bond_order(net, short_list, ja::PairType::LL, Species::Large), std::invalid_argument);
}

TEST(BondOrder, OtherDegreesHaveTheirLatticeValuesToo) {
  // Q4 of fcc and simple cubic (Steinhardt, Nelson, Ronchetti 1983): another l checks the
  // Legendre recurrences and their normalisation, not only the l = 6 path.
  ja::BondOrderOptions o;
  o.l = 4;
  for (const auto& [p, q4] : {std::pair{fcc(3, 0.505), 0.19094}, std::pair{simple_cubic(4, 0.505), 0.76376}}) {
    ja::ContactNetwork net;
    net.compute(p.box, p.position, p.radius, p.species);
    EXPECT_NEAR(*ja::bond_order(net, p.species, ja::PairType::LL, Species::Large, o).Q_global, q4, 1e-4);
  }
}
