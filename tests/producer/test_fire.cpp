// The quasi-static protocol's kernels: ElasticForces against brute force (also for a
// partner that drifted out of the box between list builds), and FIRE on systems with a
// known minimum: two overlapping spheres, a perturbed FCC crystal, a random dense packing
// whose energy must fall, and a cap that is reported.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "producer/elastic_forces.hpp"
#include "producer/fire.hpp"
#include "producer_test_util.hpp"

using namespace jamlines::producer;
using namespace jamlines::producer::testing;
using jamlines::Box;
using jamlines::Vec3;

namespace {

ContactModel::Params unit_contact(const Scene& scene) { return make_contact_params(scene, {}, 50.0); }

/// Brute-force elastic forces and energy over every pair (minimum image).
double brute_force(const Particles& p, const Box& box, std::vector<Vec3>& f) {
  f.assign(p.size(), Vec3{0.0, 0.0, 0.0});
  double e = 0.0;
  for (const auto& [i, j] : touching_pairs(p, box)) {
    const Vec3 d = box.minimum_image({p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]});
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double alpha = p.radius[i] + p.radius[j] - r;
    e += 0.5 * alpha * alpha;
    for (int a = 0; a < 3; ++a) f[i][a] += alpha * d[a] / r, f[j][a] -= alpha * d[a] / r;
  }
  return e;
}

Particles two_spheres(double gap) {
  Particles p = Particles::custom({0.5, 0.5}, {1.0, 1.0}, 2);
  p.set_position(0, {3.0 - 0.5 * (1.0 + gap), 3.0, 3.0});
  p.set_position(1, {3.0 + 0.5 * (1.0 + gap), 3.0, 3.0});
  return p;
}

}  // namespace

TEST(ElasticForces, MatchesBruteForceOnADenseBidisperseState) {
  auto [p, box] = random_start(300, 0.41, 0.3, 0.72, 5, 0.0);
  ElasticForces ef(unit_contact(scene_of(300, 0.41, 0.3)), 0.3);
  const ElasticSums s = ef.evaluate(p, box);
  std::vector<Vec3> f;
  const double e = brute_force(p, box, f);
  EXPECT_NEAR(s.energy, e, 1e-12 * e);
  EXPECT_EQ(s.contacts, touching_pairs(p, box).size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_NEAR(p.fx[i], f[i][0], 1e-12) << i;
    EXPECT_NEAR(p.fy[i], f[i][1], 1e-12) << i;
    EXPECT_NEAR(p.fz[i], f[i][2], 1e-12) << i;
  }
  EXPECT_NEAR(s.rms_contact_force, std::sqrt(2.0 * e / static_cast<double>(s.contacts)), 1e-12);
}

TEST(ElasticForces, SeesAPartnerThatLeftTheBoxSinceTheListBuild) {
  // Particle 1 crosses the face x = L between two evaluations (no list rebuild: it moved
  // less than the skin allows); its image then touches particle 0, which lies far from
  // every face (where the pair loop skips the minimum image).
  const double l = 6.0;
  Particles p = Particles::custom({0.5, 0.5}, {1.0, 1.0}, 2);
  p.set_position(0, {1.001, 3.0, 3.0});
  p.set_position(1, {l - 0.002, 3.0, 3.0});
  const Box box = Box::cubic(l);
  const Scene scene = scene_of(2, 1.0, 0.0);
  ElasticForces ef(unit_contact(scene), 0.3);
  EXPECT_EQ(ef.evaluate(p, box).contacts, 0u);
  p.x[1] = l + 0.010;  // its image at 0.010: 0.991 from particle 0
  const std::int64_t builds = ef.builds();
  const ElasticSums s = ef.evaluate(p, box);
  EXPECT_EQ(ef.builds(), builds);  // the case under test: no rebuild in between
  ASSERT_EQ(s.contacts, 1u);
  EXPECT_NEAR(p.fx[0], 0.009, 1e-12);
  EXPECT_NEAR(p.fx[1], -0.009, 1e-12);
}

TEST(Fire, SeparatesTwoOverlappingSpheresAlongTheirLine) {
  Particles p = two_spheres(-0.2);  // overlap 0.2 diameter
  const Box box = Box::cubic(6.0);
  ElasticForces ef(unit_contact(scene_of(2, 1.0, 0.0)), 0.3);
  const FireResult r = minimise_fire(p, box, ef, FireOptions{});
  ASSERT_TRUE(r.converged);
  EXPECT_TRUE(r.unjammed);
  EXPECT_EQ(r.sums.energy, 0.0);
  EXPECT_GE(std::abs(p.x[1] - p.x[0]), 1.0);
  EXPECT_NEAR(0.5 * (p.x[0] + p.x[1]), 3.0, 1e-12);  // equal and opposite forces, unit masses
  EXPECT_EQ(p.y[0], 3.0);
  EXPECT_EQ(p.z[1], 3.0);
  EXPECT_EQ(p.vx[0], 0.0);  // left at rest
}

TEST(Fire, ACompressedFccCrystalReturnsToItsLattice) {
  // 4 x 4 x 4 FCC cells, nearest neighbours at 0.98 diameters: every particle is held by
  // 12 overlapping neighbours, the perfect lattice is the minimum, and a small random
  // displacement must relax back to it (up to a common translation: unit masses and zero
  // total force keep the centre of mass).
  const int cells = 4;
  const double a = 0.98 * std::sqrt(2.0);
  const Box box = Box::cubic(cells * a);
  std::vector<Vec3> lattice;
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j)
      for (int k = 0; k < cells; ++k)
        for (const auto& b : basis) lattice.push_back({(i + b[0] + 0.25) * a, (j + b[1] + 0.25) * a, (k + b[2] + 0.25) * a});
  const std::size_t n = lattice.size();
  Particles p = Particles::custom(std::vector<double>(n, 0.5), std::vector<double>(n, 1.0), n);
  Random rng(11);
  for (std::size_t i = 0; i < n; ++i)
    p.set_position(i, {lattice[i][0] + 0.01 * (rng.uniform() - 0.5), lattice[i][1] + 0.01 * (rng.uniform() - 0.5),
                       lattice[i][2] + 0.01 * (rng.uniform() - 0.5)});
  Vec3 shift{0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) shift[c] += (p.position(i)[c] - lattice[i][c]) / static_cast<double>(n);
  ElasticForces ef(unit_contact(scene_of(static_cast<std::int64_t>(n), 1.0, 0.0)), 0.3);
  FireOptions o;
  o.force_tolerance = 1e-10;
  const FireResult r = minimise_fire(p, box, ef, o);
  ASSERT_TRUE(r.converged);
  EXPECT_FALSE(r.unjammed);
  EXPECT_EQ(r.sums.contacts, 6 * n);  // 12 neighbours each
  EXPECT_NEAR(r.sums.energy, static_cast<double>(6 * n) * 0.5 * 0.02 * 0.02, 1e-12);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = box.minimum_image({p.x[i] - lattice[i][0] - shift[0], p.y[i] - lattice[i][1] - shift[1],
                                      p.z[i] - lattice[i][2] - shift[2]});
    EXPECT_LT(std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), 1e-8) << "particle " << i;
  }
}

TEST(Fire, LowersTheEnergyOfARandomDensePackingToForceBalance) {
  auto [p, box] = random_start(400, 0.41, 0.3, 0.75, 3, 0.0);
  ElasticForces ef(unit_contact(scene_of(400, 0.41, 0.3)), 0.3);
  const double e0 = ef.evaluate(p, box).energy;
  FireOptions o;
  const FireResult r = minimise_fire(p, box, ef, o);
  ASSERT_TRUE(r.converged) << r.iterations << " iterations, force ratio " << r.force_ratio();
  EXPECT_LT(r.sums.energy, e0);
  EXPECT_LE(r.force_ratio(), o.force_tolerance);
  // The forces it reports are those of the positions it returns.
  std::vector<Vec3> f;
  EXPECT_NEAR(brute_force(p, box, f), r.sums.energy, 1e-12 * r.sums.energy);
  double fmax = 0.0;
  for (const Vec3& fi : f) fmax = std::max(fmax, std::sqrt(fi[0] * fi[0] + fi[1] * fi[1] + fi[2] * fi[2]));
  EXPECT_NEAR(fmax, r.max_force, 1e-10);
  // Restarting from a minimum changes nothing.
  const FireResult again = minimise_fire(p, box, ef, o);
  EXPECT_EQ(again.iterations, 0);
}

TEST(Fire, StopsAtTheIterationCapAndSaysSo) {
  auto [p, box] = random_start(300, 0.41, 0.3, 0.75, 4, 0.0);
  ElasticForces ef(unit_contact(scene_of(300, 0.41, 0.3)), 0.3);
  FireOptions o;
  o.max_iterations = 5;
  const FireResult r = minimise_fire(p, box, ef, o);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 5);
  EXPECT_GT(r.force_ratio(), o.force_tolerance);
}

TEST(Fire, StopsWhenAskedAndSaysSo) {
  auto [p, box] = random_start(300, 0.41, 0.3, 0.75, 4, 0.0);
  ElasticForces ef(unit_contact(scene_of(300, 0.41, 0.3)), 0.3);
  FireOptions o;
  o.force_tolerance = 1e-15;
  const FireResult r = minimise_fire(p, box, ef, o, [] { return true; });
  EXPECT_TRUE(r.interrupted);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 1023);  // the first look at the callback
}

TEST(FireOptions, RejectsOutOfRangeValuesNamingTheFlag) {
  FireOptions o;
  o.force_tolerance = 0.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.max_iterations = 0;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--max-iterations"), std::string::npos);
  }
  o = {};
  o.dt_min = 1.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}
