// The thread domains' split (domain_balance.hpp): any split, changed at any list build,
// gives the same trajectory to the bit; the balancer's shares follow the threads' speeds.
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "producer/domain_balance.hpp"
#include "producer_test_util.hpp"

using namespace jamlines;
using namespace jamlines::producer;
using namespace jamlines::producer::testing;

namespace {

enum class Split { Equal, Balanced, Random };

/// N = 800 at phi = 0.6 on `threads` threads, compressed a little every step (list
/// rebuilds, near-list builds, a repartition at step 2000), with the given split; the
/// state at the end and the sums of the last observed step.
struct RunResult {
  Particles p;
  ContactSums sums;
  int splits = 0;  // list builds with a new random split
};
RunResult run(int threads, Split split, int steps, int restore_at = -1) {
  auto [p, box] = random_start(800, 0.41, 0.3, 0.6, 5, 0.3);
  const Box box0 = box;
  DynamicsParams dp;
  dp.contact = make_contact_params(scene_of(800, 0.41, 0.3), {}, 50.0);
  dp.skin = 0.1;
  dp.near_shell = 0.02;
  dp.threads = threads;
  dp.balance_domains = split == Split::Balanced;
  auto d = std::make_unique<Dynamics>(std::move(p), box, dp);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> share(0.15, 1.0);
  auto random_split = [&] {
    std::vector<double> w(static_cast<std::size_t>(threads));
    for (double& x : w) x = share(rng);
    return w;
  };
  RunResult r;
  double scale = 1.0;
  for (int k = 0; k < steps; ++k) {
    if (k == restore_at) {
      // As a resumed run does (run.cpp): a new Dynamics of the saved state, restored with
      // its order and step count, its list built with another split than its constructor's.
      const Particles state = d->particles();
      const std::vector<std::uint32_t> order = d->order();
      const double rate = d->rate();
      const std::int64_t done = d->steps();
      d = std::make_unique<Dynamics>(state, box0, dp);
      if (split == Split::Random) d->set_next_shares(random_split());
      d->restore(state, scale, rate, order, done);
    }
    if (split == Split::Random) d->set_next_shares(random_split());  // for whatever build comes next
    const double next = scale * (1.0 - 2e-6);
    const StepReport rep = d->step(next, 0.5 * (scale + next), -2e-6 / dp.contact.dt, k + 1 == steps);
    r.splits += split == Split::Random && rep.rebuilt ? 1 : 0;
    scale = next;
  }
  r.p = d->particles();
  r.sums = d->last_sums();
  return r;
}

}  // namespace

TEST(DomainSplit, AnySplitAtAnyBuildGivesTheSameTrajectory) {
  // The forces are added in the half list's order for every split of the same particle
  // order (neighbor_list.hpp). A new random split at every list build moves particles
  // between the domains back and forth; the force buffers must start from zero on the
  // particles a domain gains (Dynamics::build_list): without that, a restored run, whose
  // constructor evaluated forces on other ranges than its first steps use, picks up stale
  // forces when a particle moves into such a range.
  for (int threads : {2, 3}) {
    SCOPED_TRACE(::testing::Message() << threads << " threads");
    const int steps = 2300;  // past the repartition at 2000
    const RunResult a = run(threads, Split::Equal, steps);
    const RunResult b = run(threads, Split::Random, steps);
    const RunResult c = run(threads, Split::Balanced, steps);
    const RunResult e = run(threads, Split::Random, steps, 700);     // restored mid-run
    const RunResult f = run(threads, Split::Equal, steps, 700);
    EXPECT_GE(b.splits, 5) << "too few list builds to move the split";
    for (const RunResult* q : {&b, &c, &e, &f}) {
      EXPECT_TRUE(same_bits(a.p.x, q->p.x) && same_bits(a.p.y, q->p.y) && same_bits(a.p.z, q->p.z));
      EXPECT_TRUE(same_bits(a.p.vx, q->p.vx) && same_bits(a.p.vy, q->p.vy) && same_bits(a.p.vz, q->p.vz));
      EXPECT_TRUE(same_bits(a.p.fx, q->p.fx) && same_bits(a.p.fy, q->p.fy) && same_bits(a.p.fz, q->p.fz));
      EXPECT_EQ(a.sums.contacts, q->sums.contacts);
      EXPECT_EQ(a.sums.potential_energy, q->sums.potential_energy);
      EXPECT_EQ(a.sums.virial, q->sums.virial);
      EXPECT_EQ(a.sums.virial_damping, q->sums.virial_damping);
    }
    EXPECT_GT(a.sums.contacts, 100u) << "the scene has contacts to compare";
  }
}

namespace {
/// Feeds `steps` steps in which thread t is busy secs[t] per step; returns the new shares.
std::vector<double> feed(DomainBalancer& b, const std::vector<double>& shares, const std::vector<double>& secs,
                         int steps) {
  for (int k = 0; k < steps; ++k) {
    for (std::size_t t = 0; t < secs.size(); ++t) b.record(t, secs[t]);
    b.count_step();
  }
  return b.next_shares(shares);
}
}  // namespace

TEST(DomainBalancer, SharesMoveHalfWayToTheThreadsSpeeds) {
  DomainBalancer b(2);
  // Thread 1 takes 1.5x as long for the same share: speeds 1 : 2/3, balanced 0.6 : 0.4.
  std::vector<double> s = feed(b, {0.5, 0.5}, {1e-4, 1.5e-4}, 40);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(s[0], 0.55, 1e-12);
  EXPECT_NEAR(s[1], 0.45, 1e-12);
  EXPECT_EQ(b.changes(), 1);
  // At the balanced split the times agree: the shares stay (dead band).
  const std::vector<double> balanced = {0.6, 0.4};
  s = feed(b, balanced, {1e-4, 1e-4}, 40);
  EXPECT_EQ(s, balanced);
  EXPECT_EQ(b.changes(), 1);
  // Three domains: shares proportional to the speeds, half way; the sum stays 1.
  DomainBalancer c(3);
  s = feed(c, {0.4, 0.3, 0.3}, {2e-4, 1e-4, 1e-4}, 40);  // speeds 2 : 3 : 3 (x 1e3)
  ASSERT_EQ(s.size(), 3u);
  EXPECT_NEAR(s[0], 0.5 * (0.4 + 0.25), 1e-12);
  EXPECT_NEAR(s[1], 0.5 * (0.3 + 0.375), 1e-12);
  EXPECT_NEAR(s[0] + s[1] + s[2], 1.0, 1e-15);
}

TEST(DomainBalancer, KeepsTheSharesWithoutEnoughTimingAndWithinTheirBounds) {
  DomainBalancer b(2);
  // Too few timed steps since the last build: no change, and the timings are cleared.
  EXPECT_EQ(feed(b, {0.5, 0.5}, {1e-4, 3e-4}, DomainBalancer::kMinSteps - 1), (std::vector<double>{0.5, 0.5}));
  // A thread that recorded nothing (e.g. fewer OpenMP threads than domains): no change.
  EXPECT_EQ(feed(b, {0.5, 0.5}, {1e-4, 0.0}, 40), (std::vector<double>{0.5, 0.5}));
  EXPECT_EQ(b.changes(), 0);
  // A thread 100x slower: the share is held within [kMinShare, kMaxShare] of an equal one,
  // however often it is asked.
  std::vector<double> s = {0.5, 0.5};
  for (int k = 0; k < 20; ++k) s = feed(b, s, {1e-4 * s[0] / 0.5, 1e-2 * s[1] / 0.5}, 40);
  EXPECT_LE(s[0], DomainBalancer::kMaxShare * 0.5 + 1e-12);
  EXPECT_GE(s[1], DomainBalancer::kMinShare * 0.5 - 1e-12);
  EXPECT_NEAR(s[0] + s[1], 1.0, 1e-15);
  EXPECT_GT(s[0], 0.7);
}
