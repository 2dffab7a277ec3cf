// transitions: derivative peaks on synthetic n(phi), the second-transition criterion on the
// shapes of Fig. 4(a)-(d), on one synthetic case per test of the criterion and on the series
// kept from runs at the paper's protocol (data/paper/series), and the jammed-side values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <random>
#include <stdexcept>
#include <vector>

#include "analysis/series_tsv.hpp"
#include "analysis/transitions.hpp"

using namespace jamlines::analysis;

namespace {

double logistic(double phi, double phi0, double width) {
  return 1.0 / (1.0 + std::exp(-(phi - phi0) / width));
}

// Unloading frames from phi_max down to phi_0, every ~dphi (docs/conventions.md §3), optionally jittered
// so the grid is non-uniform, in time order (phi decreasing), as series.tsv holds them.
std::vector<double> unloading_grid(double phi0, double phimax, double dphi, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  std::vector<double> phi;
  for (double p = phimax; p >= phi0 - 1e-12; p -= dphi)
    phi.push_back(p + (phi.empty() ? 0.0 : u(rng) * dphi));
  return phi;
}

// Shapes of Fig. 4 (n_L, n_S against phi).
struct Shape {
  const char* name;
  double phi0, phimax;    // protocol range (docs/conventions.md §1)
  double jump_l, jump_s;  // where n_L and n_S jump
  double height_s;        // n_S jump height
  double smooth_s;        // smooth n_S rise between the two jumps (Fig. 4(a))
  bool second;            // a second transition expected
};

TransitionInput make_input(const Shape& s, double noise, unsigned seed) {
  TransitionInput in;
  in.phi = unloading_grid(s.phi0, s.phimax, 1e-3, 0.2, seed);
  std::mt19937 rng(seed * 7919u + 1u);
  std::normal_distribution<double> g(0.0, noise);
  for (double p : in.phi) {
    // n_L: jump to ~0.95 and a slow further rise (fewer rattlers under compression).
    const double nl = 0.95 * logistic(p, s.jump_l, 0.0015) + 0.03 * std::max(0.0, p - s.jump_l) / 0.1;
    // n_S: a few small ones join at the first jump; in Fig. 4(a) a smooth rise, then a jump.
    double ns = 0.03 * logistic(p, s.jump_l, 0.0015);
    if (s.smooth_s > 0)
      ns += s.smooth_s * std::clamp((p - s.jump_l - 0.01) / (s.jump_s - s.jump_l - 0.02), 0.0, 1.0);
    ns += s.height_s * logistic(p, s.jump_s, 0.002) + 0.02 * std::max(0.0, p - s.jump_s) / 0.1;
    in.n_l.push_back(std::clamp(nl + g(rng), 0.0, 1.0));
    in.n_s.push_back(std::clamp(ns + g(rng), 0.0, 1.0));
  }
  return in;
}

const Shape kFig4a{"a_delta015_xs01", 0.70, 0.95, 0.71, 0.87, 0.55, 0.25, true};
const Shape kFig4b{"b_delta015_xs04", 0.70, 0.95, 0.77, 0.77, 0.85, 0.0, false};
const Shape kFig4c{"c_delta041_xs01", 0.60, 0.82, 0.68, 0.68, 0.80, 0.0, false};
const Shape kFig4d{"d_delta041_xs04", 0.60, 0.82, 0.70, 0.70, 0.90, 0.0, false};

}  // namespace

// ------------------------------------------------------------------------------------
struct Fig4Case {
  Shape shape;
  unsigned seed;
};
class Fig4 : public ::testing::TestWithParam<Fig4Case> {};

TEST_P(Fig4, SecondTransitionCriterion) {
  const auto& s = GetParam().shape;
  const double noise = 0.005;
  const auto in = make_input(s, noise, GetParam().seed);
  const auto r = find_transitions(in);
  // The first transition is the n_L jump, to the grid spacing.
  EXPECT_EQ(r.first.species, "L");
  EXPECT_NEAR(r.first.phi_j, s.jump_l, 1.5e-3) << r.second_verdict;
  // The noise estimate is of the order of the noise put in (less where n is clamped at 0).
  EXPECT_GT(r.noise_n_l, 0.4 * noise);
  EXPECT_LT(r.noise_n_l, 1.3 * noise);
  EXPECT_GT(r.noise_n_s, 0.4 * noise);
  EXPECT_LT(r.noise_n_s, 1.3 * noise);
  if (s.second) {
    ASSERT_TRUE(r.second) << r.second_verdict;
    EXPECT_EQ(r.second->species, "S");
    EXPECT_NEAR(r.second->phi_j, s.jump_s, 2e-3) << r.second_verdict;
    EXPECT_GE(r.second->peak.significance, 5.0);
  } else {
    EXPECT_FALSE(r.second) << r.second_verdict;
    // Both species jam together: the n_S peak sits on the n_L peak.
    ASSERT_TRUE(r.main_s);
    EXPECT_NEAR(r.main_s->phi, r.first.phi_j, 2e-3);
  }
  EXPECT_FALSE(r.second_verdict.empty());
}

std::vector<Fig4Case> fig4_cases() {
  std::vector<Fig4Case> v;
  for (const auto& s : {kFig4a, kFig4b, kFig4c, kFig4d})
    for (unsigned seed = 1; seed <= 5; ++seed) v.push_back({s, seed});
  return v;
}
INSTANTIATE_TEST_SUITE_P(Shapes, Fig4, ::testing::ValuesIn(fig4_cases()), [](const auto& tp) {
  return std::string(tp.param.shape.name) + "_seed" + std::to_string(tp.param.seed);
});

TEST(Transitions, WithoutNoiseFig4aHasASecondAndFig4bNot) {
  auto ra = find_transitions(make_input(kFig4a, 0.0, 3));
  ASSERT_TRUE(ra.second) << ra.second_verdict;
  EXPECT_NEAR(ra.second->phi_j, 0.87, 1e-3);
  auto rb = find_transitions(make_input(kFig4b, 0.0, 3));
  EXPECT_FALSE(rb.second) << rb.second_verdict;
}

// ------------------------------------------------------------------------------------
// Peak positions of logistic n(phi) to the grid spacing, on a non-uniform grid; the width
// of the derivative peak (sech^2) is FWHM = 2 ln(3 + 2 sqrt 2) w = 3.5255 w.
class LogisticPeak : public ::testing::TestWithParam<double> {};

TEST_P(LogisticPeak, PositionToGridSpacingAndWidth) {
  const double phi0 = GetParam(), w = 0.004, h = 1e-3;
  TransitionInput in;
  in.phi = unloading_grid(0.60, 0.90, h, 0.3, 17u);
  for (double p : in.phi) in.n_l.push_back(0.9 * logistic(p, phi0, w));
  const auto r = find_transitions(in);
  ASSERT_TRUE(r.main_l);
  EXPECT_LT(std::abs(r.main_l->phi - phi0), h);
  EXPECT_LT(std::abs(r.main_l->phi_grid - phi0),
            1.3 * h);  // the grid point itself: within one (jittered) spacing
  EXPECT_NEAR(r.main_l->height, 0.9 / (4 * w), 0.02 * 0.9 / (4 * w));
  ASSERT_TRUE(r.main_l->fwhm);
  EXPECT_NEAR(*r.main_l->fwhm, 3.5255 * w, 0.05 * 3.5255 * w);
  EXPECT_FALSE(r.main_s);
  EXPECT_FALSE(r.second);
}
INSTANTIATE_TEST_SUITE_P(Positions, LogisticPeak, ::testing::Values(0.6412, 0.6455, 0.7013, 0.7777, 0.8699));

TEST(Transitions, NoiseEstimateIgnoresJumps) {
  // Two jumps of 0.5 and Gaussian noise of 0.004 on a jittered grid: the robust estimate
  // sees the noise, not the jumps.
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const auto x0 = unloading_grid(0.6, 0.9, 1e-3, 0.3, seed);
    std::vector<double> x(x0.rbegin(), x0.rend()), y;
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0.0, 0.004);
    for (double p : x) y.push_back(0.5 * logistic(p, 0.65, 0.001) + 0.5 * logistic(p, 0.8, 0.002) + g(rng));
    // MAD of ~300 correlated residuals scatters by ~10 %.
    EXPECT_NEAR(estimate_noise(x, y, 0.0), 0.004, 0.25 * 0.004) << seed;
  }
  const std::vector<double> x{0, 1, 2, 3, 4}, flat(5, 0.3);
  EXPECT_EQ(estimate_noise(x, flat, 1e-6), 1e-6);  // the floor
}

TEST(Transitions, QuantisedFractionsKeepTheirNoise) {
  // n = N~/N with N = 177 large particles: most residuals are exactly 0, but the noise is
  // not (a median-based estimate would return 0 and make every blip "significant").
  for (unsigned seed = 1; seed <= 5; ++seed) {
    TransitionInput in;
    in.phi = unloading_grid(0.70, 0.95, 1e-3, 0.0, seed);
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0.0, 0.003);
    for (double p : in.phi) {
      const double nl = 0.95 * logistic(p, 0.72, 5e-4) + 0.03 * std::max(0.0, p - 0.72) / 0.1 + g(rng);
      in.n_l.push_back(std::clamp(std::round(nl * 177) / 177, 0.0, 1.0));
      in.n_s.push_back(in.n_l.back());  // both species together, as in Fig. 4(b)-(d)
    }
    TransitionOptions opt;
    opt.noise_floor_s = 1.0 / (5823 * std::sqrt(12.0));  // a floor far below the real noise
    const auto r = find_transitions(in, opt);
    EXPECT_GT(r.noise_n_s, 0.002) << seed;
    EXPECT_FALSE(r.second) << seed << ": " << r.second_verdict;
  }
}

TEST(Transitions, RearrangementsJustAboveJammingAreNoSecondTransition) {
  // n_S of a real run just above its (joint) jump: jamlines-produce --n 800 --delta 0.41
  // --xs 0.3 --time-scale 0.2 --seed 3, unloading frames phi = 0.700 .. 0.725. The staircase
  // of rearrangements (0.81 -> 0.86 at 0.713) is far above the noise of the flat part of the
  // branch, but not above the noise around it: no second transition (Fig. 4(c)-(d)).
  const std::vector<double> ns_real = {0.3353, 0.4920, 0.5660, 0.6270, 0.6749, 0.7663, 0.7750, 0.7968, 0.7852,
                                       0.7808, 0.7939, 0.8041, 0.8099, 0.8418, 0.8607, 0.8650, 0.8563, 0.8520,
                                       0.8505, 0.8897, 0.8868, 0.9057, 0.9173, 0.9144, 0.9115, 0.9245};
  TransitionInput in;
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0.0, 0.0015);
  for (int k = 0; k <= 220; ++k) {
    const double phi = 0.600 + 1e-3 * k;
    in.phi.push_back(phi);
    const int j = k - 100;  // index into ns_real (phi = 0.700 at k = 100)
    in.n_l.push_back(j < 0 ? 0.0 : j == 0 ? 0.964 : j < 3 ? 0.991 : 1.0);
    in.n_s.push_back(j < 0 ? 0.0 : j < 26 ? ns_real[j] : std::min(1.0, 0.9245 + 0.0005 * (j - 25) + g(rng)));
  }
  TransitionOptions opt;
  opt.noise_floor_l = 1.0 / (111 * std::sqrt(12.0));
  opt.noise_floor_s = 1.0 / (689 * std::sqrt(12.0));
  const auto r = find_transitions(in, opt);
  EXPECT_NEAR(r.first.phi_j, 0.6995, 1e-3);
  EXPECT_FALSE(r.second) << r.second_verdict;
  // With most small particles rattlers at the first transition (a fifth of that staircase) and
  // a real later jump of the rest (0.75 at 0.79, Fig. 4(a)-like), that one is found.
  TransitionInput jump = in;
  for (std::size_t i = 0; i < jump.phi.size(); ++i)
    jump.n_s[i] = 0.2 * jump.n_s[i] + 0.75 * logistic(jump.phi[i], 0.79, 7e-4);
  const auto rj = find_transitions(jump, opt);
  ASSERT_TRUE(rj.second) << rj.second_verdict;
  EXPECT_NEAR(rj.second->phi_j, 0.79, 1e-3);
}

TEST(Transitions, BroadRealSecondJumpIsFound) {
  // The unloading branch of a real run at delta = 0.15, X_S = 0.1 (Fig. 4(a)): N_L = 29,
  // N_S = 971, phi = 0.700 + 1e-3 k (k = 0 .. 249), n_L = N~_L / 29 (28 at k = 2 .. 5, else 29),
  // n_S = N~_S / 971 with N~_S below (series.tsv of jamlines-produce at delta 0.15, xs 0.1,
  // seed 1). n_S jumps from ~0.3 to ~1 over phi ~ 0.88 .. 0.925, a broad jump made of many
  // rearrangements: its own steps are not the noise it must stand out from.
  const std::vector<int> nts = {
      0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   0,   3,
      0,   0,   0,   0,   0,   3,   3,   3,   4,   4,   4,   4,   4,   4,   4,   4,   8,   8,   8,   8,
      8,   8,   8,   8,   8,   8,   8,   8,   8,   8,   8,   8,   8,   8,   8,   0,   0,   0,   0,   0,
      0,   8,   10,  10,  10,  8,   8,   13,  13,  12,  12,  12,  12,  12,  12,  12,  12,  13,  15,  15,
      15,  15,  16,  16,  18,  14,  14,  15,  15,  15,  14,  19,  19,  19,  20,  21,  21,  24,  27,  27,
      37,  40,  40,  41,  41,  37,  38,  39,  47,  45,  55,  61,  60,  63,  57,  57,  58,  68,  63,  50,
      46,  68,  69,  60,  84,  91,  82,  87,  83,  80,  87,  91,  95,  111, 92,  89,  91,  104, 98,  101,
      104, 107, 108, 118, 111, 109, 110, 122, 121, 131, 134, 133, 125, 130, 114, 110, 129, 100, 126, 153,
      156, 152, 161, 140, 154, 147, 141, 147, 141, 156, 179, 154, 153, 143, 147, 147, 135, 204, 201, 235,
      216, 202, 229, 255, 257, 270, 271, 269, 304, 327, 310, 325, 338, 333, 370, 334, 381, 383, 438, 493,
      529, 529, 572, 533, 569, 607, 609, 603, 655, 634, 667, 660, 697, 672, 685, 722, 780, 794, 812, 811,
      817, 835, 882, 897, 903, 910, 917, 922, 927, 934, 929, 933, 936, 936, 940, 944, 945, 946, 946, 951,
      953, 956, 956, 959, 960, 961, 961, 962, 962, 964};
  ASSERT_EQ(nts.size(), 250u);
  TransitionInput in;
  for (std::size_t k = nts.size(); k-- > 0;) {  // time order: phi decreasing
    in.phi.push_back(0.700 + 1e-3 * static_cast<double>(k));
    in.n_l.push_back((k >= 2 && k <= 5 ? 28.0 : 29.0) / 29.0);
    in.n_s.push_back(nts[k] / 971.0);
  }
  TransitionOptions opt;
  opt.noise_floor_l = 1.0 / (29 * std::sqrt(12.0));
  opt.noise_floor_s = 1.0 / (971 * std::sqrt(12.0));
  const auto r = find_transitions(in, opt);
  EXPECT_NEAR(r.first.phi_j, 0.700, 1e-3);
  ASSERT_TRUE(r.second) << r.second_verdict;
  EXPECT_EQ(r.second->species, "S");
  EXPECT_GT(r.second->phi_j, 0.89);
  EXPECT_LT(r.second->phi_j, 0.91);
  EXPECT_GE(r.second->peak.significance, 5.0);
}

// A branch of pure noise (no transition at all besides the n_L jump) never yields a
// second transition.
TEST(Transitions, PureNoiseGivesNoSecondTransition) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    TransitionInput in;
    in.phi = unloading_grid(0.70, 0.95, 1e-3, 0.2, seed);
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0.0, 0.005);
    for (double p : in.phi) {
      in.n_l.push_back(0.9 * logistic(p, 0.72, 0.0015) + g(rng));
      in.n_s.push_back(0.5 + 0.1 * (p - 0.7) + g(rng));
    }
    const auto r = find_transitions(in);
    EXPECT_FALSE(r.second) << "seed " << seed << ": " << r.second_verdict;
  }
}

// ------------------------------------------------------------------------------------
// The second-transition criterion, one test at a time: each case passes every test of the
// criterion but one, which fails; relaxing that one threshold finds the second transition.
namespace {

// n_L jumps to ~1 at phi = 0.70; n_S(phi) as given; Gaussian noise (on n_S only above
// noise_from); phi 0.60 .. 0.95 every 1e-3.
template <class Ns>
TransitionInput criterion_case(Ns ns, double noise, unsigned seed, double noise_from = 0.0) {
  TransitionInput in;
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, noise);
  for (int k = 350; k >= 0; --k) {
    const double phi = 0.60 + 1e-3 * k;
    in.phi.push_back(phi);
    in.n_l.push_back(std::clamp(0.97 * logistic(phi, 0.70, 8e-4) + 0.02 * (phi > 0.70) + g(rng), 0.0, 1.0));
    const double e = g(rng);
    in.n_s.push_back(std::clamp(ns(phi) + (phi > noise_from ? e : 0.0), 0.0, 1.0));
  }
  return in;
}

const SecondTransitionCandidate& candidate(const TransitionResult& r) {
  static const SecondTransitionCandidate none;
  return r.second_check.candidate ? *r.second_check.candidate : none;
}

}  // namespace

TEST(SecondCriterion, TooSmallARiseIsNotSignificant) {
  // A small, sharp n_S jump (0.015, noise 0.005 above phi = 0.8) long after the first: the small
  // particles stay rattlers until it, it is all of their later rise and the steepest point of
  // n_S around it, but its rise does not stand out from the noise.
  auto ns = [](double phi) { return 0.015 * logistic(phi, 0.85, 2e-4); };
  const auto r = find_transitions(criterion_case(ns, 0.005, 2, 0.8));
  const auto near = std::find_if(r.second_check.candidates.begin(), r.second_check.candidates.end(),
                                 [](const auto& k) { return std::abs(k.peak.phi - 0.85) < 3e-3; });
  ASSERT_NE(near, r.second_check.candidates.end()) << r.second_verdict;
  const auto& c = *near;
  EXPECT_LT(c.rise_significance, 5.0);
  EXPECT_FALSE(c.significant);
  EXPECT_TRUE(c.resolved && c.small_rattlers_at_first && c.joins_late && c.carries_rise) << r.second_verdict;
  EXPECT_FALSE(r.second) << r.second_verdict;
  // The same jump with 10 x less noise is one.
  const auto quiet = find_transitions(criterion_case(ns, 0.0005, 2, 0.8));
  ASSERT_TRUE(quiet.second) << quiet.second_verdict;
  EXPECT_NEAR(quiet.second->phi_j, 0.85, 3e-3);
}

TEST(SecondCriterion, APeakWithinTheFirstJumpIsNotResolved) {
  // A sharp n_S jump 0.010 after a broad n_L jump (half-widths 0.0106 and 0.0009): inside the
  // first jump, though the small particles had not joined before it.
  auto ns = [](double phi) { return 0.95 * logistic(phi, 0.710, 5e-4); };
  auto in = criterion_case(ns, 0.002, 3);
  for (std::size_t i = 0; i < in.phi.size(); ++i) in.n_l[i] = 0.99 * logistic(in.phi[i], 0.70, 6e-3);
  const auto r = find_transitions(in);
  const auto near = std::find_if(r.second_check.candidates.begin(), r.second_check.candidates.end(),
                                 [](const auto& k) { return std::abs(k.peak.phi - 0.710) < 2e-3; });
  ASSERT_NE(near, r.second_check.candidates.end()) << r.second_verdict;
  const auto& c = *near;
  EXPECT_FALSE(c.resolved) << c.separation_ratio;
  EXPECT_NEAR(c.separation_ratio, 0.010 / (1.7627 * 6.5e-3), 0.15);
  EXPECT_TRUE(c.significant && c.small_rattlers_at_first && c.joins_late && c.carries_rise) << r.second_verdict;
  EXPECT_FALSE(r.second) << r.second_verdict;
  TransitionOptions any_gap;
  any_gap.second.separation = 0.0;
  EXPECT_TRUE(find_transitions(in, any_gap).second);
}

TEST(SecondCriterion, SmallParticlesJammedAtTheFirstTransitionMakeNoSecond) {
  // Both species jam together at 0.70 (n_S 0.7 there, Fig. 4(c)-(d)); a later jump of the rest
  // of n_S (0.25 at 0.80) is the jammed packing rearranging, not small particles jamming onto
  // a structure the large ones carry.
  auto ns = [](double phi) { return 0.70 * logistic(phi, 0.70, 8e-4) + 0.25 * logistic(phi, 0.80, 1e-3); };
  const auto r = find_transitions(criterion_case(ns, 0.003, 4));
  const auto& c = candidate(r);
  ASSERT_TRUE(r.second_check.candidate) << r.second_verdict;
  EXPECT_NEAR(c.peak.phi, 0.80, 2e-3);
  EXPECT_NEAR(c.small_ratio_at_first, 0.70 / 0.99, 0.03);
  EXPECT_FALSE(c.small_rattlers_at_first);
  EXPECT_TRUE(c.significant && c.resolved && c.joins_late && c.carries_rise) << r.second_verdict;
  EXPECT_FALSE(r.second) << r.second_verdict;
  TransitionOptions lax;
  lax.second.max_small_ratio_at_first = 0.8;
  EXPECT_TRUE(find_transitions(criterion_case(ns, 0.003, 4), lax).second);
}

TEST(SecondCriterion, SmallParticlesJoiningFromTheFirstTransitionOnMakeNoSecond) {
  // Rattlers join from the first transition on (n_S 0.15 there, then 0.25 more by 0.73, as at
  // delta = 0.41, X_S = 0.1) before a broad rise of 0.6 at 0.80 that carries most of the rest:
  // just above the first transition n_S rises at 0.4 of the rate across that rise.
  auto ns = [](double phi) {
    return 0.15 * logistic(phi, 0.70, 8e-4) + 0.25 * std::clamp((phi - 0.70) / 0.03, 0.0, 1.0) +
           0.6 * logistic(phi, 0.80, 6e-3);
  };
  const auto r = find_transitions(criterion_case(ns, 0.002, 5));
  const auto near = std::find_if(r.second_check.candidates.begin(), r.second_check.candidates.end(),
                                 [](const auto& k) { return std::abs(k.peak.phi - 0.80) < 3e-3; });
  ASSERT_NE(near, r.second_check.candidates.end()) << r.second_verdict;
  const auto& c = *near;
  // 0.25 / 0.03 just above the first; 0.6 x (L(5/3) - L(-5/3)) / 0.02 across the rise.
  EXPECT_NEAR(c.rate_ratio, (0.25 / 0.03) / (0.6 * 0.682 / 0.02), 0.08);
  EXPECT_FALSE(c.joins_late);
  EXPECT_TRUE(c.significant && c.resolved && c.small_rattlers_at_first && c.carries_rise) << r.second_verdict;
  EXPECT_FALSE(r.second) << r.second_verdict;
  TransitionOptions lax;
  lax.second.max_rate_ratio = 0.8;
  EXPECT_TRUE(find_transitions(criterion_case(ns, 0.002, 5), lax).second);
}

TEST(SecondCriterion, AnEarlyStepOfAGradualFillingInCarriesTooLittle) {
  // n_S stays 0 until 0.72, then rises gradually to 0.9 by 0.92, with a step of 0.1 at 0.74:
  // the small particles join late, but the step and its surroundings carry little of the rise.
  auto ns = [](double phi) {
    return 0.9 * std::clamp((phi - 0.72) / 0.20, 0.0, 1.0) + 0.1 * logistic(phi, 0.74, 5e-4);
  };
  const auto r = find_transitions(criterion_case(ns, 0.002, 7));
  const auto near = std::find_if(r.second_check.candidates.begin(), r.second_check.candidates.end(),
                                 [](const auto& k) { return std::abs(k.peak.phi - 0.74) < 2e-3; });
  ASSERT_NE(near, r.second_check.candidates.end()) << r.second_verdict;
  const auto& c = *near;
  // From 0.72 (half-way) to 0.77: 0.9 x 0.05 / 0.2 + 0.1 = 0.325 of ~1.0.
  EXPECT_NEAR(c.rise_share, 0.325, 0.04);
  EXPECT_FALSE(c.carries_rise);
  EXPECT_TRUE(c.significant && c.resolved && c.small_rattlers_at_first && c.joins_late) << r.second_verdict;
  EXPECT_FALSE(r.second) << r.second_verdict;
  TransitionOptions lax;
  lax.second.min_rise_share = 0.25;
  EXPECT_TRUE(find_transitions(criterion_case(ns, 0.002, 7), lax).second);
}

TEST(SecondCriterion, AllTestsPassForAJumpOfRattlersIntoTheNetwork) {
  // Fig. 4(a): n_S ~0.05 at the first transition, a smooth rise to 0.3, then a jump to 0.95.
  auto ns = [](double phi) {
    return 0.05 * logistic(phi, 0.70, 8e-4) + 0.25 * std::clamp((phi - 0.72) / 0.14, 0.0, 1.0) +
           0.65 * logistic(phi, 0.88, 2e-3);
  };
  const auto r = find_transitions(criterion_case(ns, 0.004, 6));
  ASSERT_TRUE(r.second) << r.second_verdict;
  const auto& c = candidate(r);
  EXPECT_TRUE(c.accepted());
  EXPECT_NEAR(r.second->phi_j, 0.88, 2e-3);
  EXPECT_NEAR(c.n_s_at_first, 0.05, 0.02);
  // Just above the first transition n_S is flat; across the jump it rises at ~0.65 / 0.02.
  EXPECT_LT(c.rate_ratio, 0.1);
  EXPECT_GT(c.rise_share, 0.7);  // 0.65 of the later 0.9 within +-0.03, and a little smooth rise
  EXPECT_TRUE(r.second_check.found);
}

TEST(SecondCriterion, BadOptionsAreRejected) {
  TransitionOptions o;
  o.second.min_rise_share = 1.5;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.second.max_small_ratio_at_first = 0.0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.second.max_rate_ratio = -0.01;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

// ------------------------------------------------------------------------------------
// The series kept from runs at the paper's protocol (N = 2000, 3 seeds a point): each has the
// number of transitions the paper's diagram has there (data/paper/transition_expected.tsv).
namespace {

namespace fs = std::filesystem;

const fs::path kPaper = fs::path(JAMLINES_DATA_DIR) / "paper";

std::vector<std::string> kept_series() {
  std::vector<std::string> v;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(kPaper / "series", ec))
    if (e.path().extension() == ".tsv") v.push_back(e.path().stem().string());
  std::sort(v.begin(), v.end());
  return v;
}

// (delta, X_S) of a point named delta<d>_xs<x>_seed<s>.
std::pair<double, double> point_of(const std::string& name) {
  const auto d = name.find("delta"), x = name.find("_xs"), s = name.find("_seed");
  if (d != 0 || x == std::string::npos || s == std::string::npos) return {NAN, NAN};
  return {std::stod(name.substr(5, x - 5)), std::stod(name.substr(x + 3, s - x - 3))};
}

std::map<std::pair<long, long>, int> expected_transitions() {
  const auto t = read_series_tsv((kPaper / "transition_expected.tsv").string());
  std::map<std::pair<long, long>, int> m;
  for (std::size_t r = 0; r < t.size(); ++r)
    m[{std::lround(1e4 * t.at(r, "delta")), std::lround(1e4 * t.at(r, "xs"))}] =
        static_cast<int>(t.at(r, "transitions"));
  return m;
}

std::optional<int> expected_for(const std::string& name) {
  const auto [delta, xs] = point_of(name);
  const auto m = expected_transitions();
  const auto it = m.find({std::lround(1e4 * delta), std::lround(1e4 * xs)});
  if (!std::isfinite(delta) || it == m.end()) return std::nullopt;
  return it->second;
}

// The unloading branch of a series.tsv as `jamlines transitions` reads it: n_L, n_S, and the
// quantisation floors 1/(N sqrt 12) of each fraction.
std::pair<TransitionInput, TransitionOptions> unloading_input(const std::string& path) {
  const auto t = read_series_tsv(path);
  TransitionInput in;
  TransitionOptions opt;
  for (std::size_t r = 0; r < t.size(); ++r) {
    if (t.phase[r] != "unloading") continue;
    in.phi.push_back(t.at(r, "phi"));
    in.n_l.push_back(t.at(r, "n_L"));
    in.n_s.push_back(t.at(r, "n_S"));
    opt.noise_floor_l = 1.0 / (t.at(r, "N_L") * std::sqrt(12.0));
    opt.noise_floor_s = 1.0 / (t.at(r, "N_S") * std::sqrt(12.0));
  }
  return {in, opt};
}

}  // namespace

// Every series in the directory (read when the test runs, so newly kept series count without
// a rebuild).
TEST(KeptSeries, EachHasTheTransitionsOfThePapersDiagram) {
  const auto names = kept_series();
  ASSERT_FALSE(names.empty()) << (kPaper / "series") << " holds no series";
  std::map<int, int> by_count;
  for (const auto& name : names) {
    SCOPED_TRACE(name);
    const auto expected = expected_for(name);
    ASSERT_TRUE(expected) << name << ": no entry in transition_expected.tsv";
    ++by_count[*expected];
    const auto [in, opt] = unloading_input((kPaper / "series" / (name + ".tsv")).string());
    const auto r = find_transitions(in, opt);
    EXPECT_EQ(r.second ? 2 : 1, *expected) << r.second_verdict;
    if (*expected == 2 && r.second) {
      // The second transition lies well above the first, towards the Furnas limit 0.87 (Fig. 5).
      EXPECT_GT(r.second->phi_j - r.first.phi_j, 0.05);
      EXPECT_LT(r.second_check.candidate->small_ratio_at_first, 0.5);
    }
  }
  // The check needs both kinds of point: one transition and two.
  EXPECT_GT(by_count[1], 0) << "no kept series with one transition";
  EXPECT_GT(by_count[2], 0) << "no kept series with two transitions";
}

// ------------------------------------------------------------------------------------
TEST(JammedSide, LinearExtrapolationBackToPhiJ) {
  // Frames 0.7010 .. 0.7050 lie in (phi_J, phi_J + 0.005]; y is linear: exact intercept.
  std::vector<double> phi, y;
  for (int k = -5; k <= 10; ++k) {
    phi.push_back(0.700 + 1e-3 * k + 1e-9);
    y.push_back(k < 0 ? 0.0 : 0.61 + 2.0 * (phi.back() - 0.700));
  }
  const auto v = jammed_side_value(phi, y, 0.700, 0.005);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->frames, 5u);
  EXPECT_TRUE(v->extrapolated);
  EXPECT_NEAR(v->value, 0.61, 1e-12);
  // NaN (NA) entries are skipped; a single frame is taken as it is; none gives nullopt.
  y[7] = NAN;
  EXPECT_EQ(jammed_side_value(phi, y, 0.700, 0.005)->frames, 4u);
  const auto one = jammed_side_value(phi, y, 0.7095, 0.0012);
  ASSERT_TRUE(one);
  EXPECT_EQ(one->frames, 1u);
  EXPECT_FALSE(one->extrapolated);
  EXPECT_FALSE(jammed_side_value(phi, y, 0.80, 0.005));
}

TEST(JammedSide, ANonNegativeQuantityIsNotExtrapolatedBelowZero) {
  // A mean overlap that falls steeply toward phi_J: the line through the frames crosses
  // zero above phi_J, but the quantity cannot be negative there.
  const std::vector<double> phi{0.7010, 0.7020, 0.7030, 0.7040};
  const std::vector<double> alpha{1e-6, 4e-5, 8e-5, 1.2e-4};
  const auto v = jammed_side_value(phi, alpha, 0.700, 0.005);
  ASSERT_TRUE(v);
  EXPECT_TRUE(v->extrapolated);
  EXPECT_EQ(v->value, 0.0);
  // A quantity with a negative frame keeps its line's intercept.
  const std::vector<double> signed_y{-1e-6, 4e-5, 8e-5, 1.2e-4};
  EXPECT_LT(jammed_side_value(phi, signed_y, 0.700, 0.005)->value, 0.0);
}

TEST(Transitions, QuantitiesEnergiesAndTimeAtTheTransition) {
  TransitionInput in;
  in.phi = unloading_grid(0.60, 0.75, 1e-3, 0.0, 1u);
  const double phij = 0.6503;
  std::vector<double> zt, na;
  for (std::size_t i = 0; i < in.phi.size(); ++i) {
    const double p = in.phi[i];
    in.n_l.push_back(0.97 * logistic(p, phij, 0.001));
    in.time.push_back(1000.0 + 10.0 * static_cast<double>(i));  // decompression: time grows as phi falls
    in.e_pot.push_back(p > phij ? 1e-3 * (p - phij) * (p - phij) : 0.0);
    in.e_kin.push_back(1e-9);
    zt.push_back(p > phij ? 6.0 + 30.0 * (p - phij) : 0.0);
    na.push_back(NAN);
  }
  in.quantities = {{"Z_tilde", zt}, {"Z_tilde_SS", na}};
  const auto r = find_transitions(in);
  EXPECT_NEAR(r.first.phi_j, phij, 1e-3);
  ASSERT_EQ(r.first.at.size(), 2u);
  EXPECT_EQ(r.first.at[0].first, "Z_tilde");
  ASSERT_TRUE(r.first.at[0].second);
  // Extrapolated from the jammed side back to the detected phi_J, not the mid-jump frame.
  EXPECT_NEAR(r.first.at[0].second->value, 6.0 + 30.0 * (r.first.phi_j - phij), 1e-9);
  EXPECT_FALSE(r.first.at[1].second);  // all NA
  ASSERT_TRUE(r.first.energy_ratio);
  ASSERT_TRUE(r.first.energy_ratio_phi);
  EXPECT_GT(*r.first.energy_ratio_phi, r.first.phi_j);
  EXPECT_LT(*r.first.energy_ratio_phi, r.first.phi_j + 1.01e-3);
  const double d = *r.first.energy_ratio_phi - phij;
  EXPECT_NEAR(*r.first.energy_ratio, 1e-9 / (1e-3 * d * d), 1e-6 * *r.first.energy_ratio);
  ASSERT_TRUE(r.first.time);
  // phi = 0.75 - 1e-3 i at time 1000 + 10 i.
  EXPECT_NEAR(*r.first.time, 1000.0 + 10.0 * (0.75 - r.first.phi_j) / 1e-3, 1e-6);
  EXPECT_EQ(r.second_verdict, "no second transition: one species only");
}

TEST(Transitions, BadInput) {
  TransitionInput in;
  in.phi = {0.70, 0.69, 0.68, 0.67};
  in.n_l = {0.9, 0.9, 0.1, 0.0};
  EXPECT_THROW(find_transitions(in), std::invalid_argument);  // 4 frames
  in.phi.push_back(0.66);
  in.n_l.push_back(0.0);
  EXPECT_NO_THROW(find_transitions(in));
  in.n_l[2] = NAN;
  EXPECT_THROW(find_transitions(in), std::invalid_argument);
  in.n_l = {NAN, NAN, NAN, NAN, NAN};
  EXPECT_THROW(find_transitions(in), std::invalid_argument);  // no species
  in.n_s = {0.9, 0.9, 0.1, 0.0, 0.0};
  const auto r = find_transitions(in);  // small particles only (X_S = 1)
  EXPECT_EQ(r.first.species, "S");
  in.n_s.pop_back();
  EXPECT_THROW(find_transitions(in), std::invalid_argument);  // length mismatch
  // Repeated frames (the same phi written twice) are merged, not a division by zero.
  TransitionInput dup;
  dup.phi = {0.70, 0.70, 0.69, 0.68, 0.67, 0.66, 0.66};
  dup.n_l = {0.9, 0.9, 0.9, 0.5, 0.1, 0.0, 0.0};
  const auto rd = find_transitions(dup);
  EXPECT_EQ(rd.duplicates_dropped, 2u);
  TransitionOptions bad;
  bad.significance = 0;
  EXPECT_THROW(find_transitions(dup, bad), std::invalid_argument);
}
