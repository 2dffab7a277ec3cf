// modulus_paper: the moduli on series of the paper's protocol (N = 2000, --time-scale 1),
// kept under data/paper/series/: at delta = 0.15, X_S = 0.1 K at the second transition the
// paper's way (Sec. V, Appendix C), sound against the data's own slope; at delta >= 0.41
// one transition, every part jammed. Skipped only while data/paper/series/ does not exist.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "analysis/modulus.hpp"
#include "analysis/series_tsv.hpp"
#include "analysis/transitions.hpp"

using namespace jamlines::analysis;

namespace {

namespace fs = std::filesystem;

// The kept series; JAMLINES_PAPER_SERIES points elsewhere (a campaign's copies) if set.
const fs::path kDir = std::getenv("JAMLINES_PAPER_SERIES") ? fs::path(std::getenv("JAMLINES_PAPER_SERIES"))
                                                           : fs::path(JAMLINES_DATA_DIR) / "paper" / "series";

struct UnloadingBranch {
  std::vector<double> phi;
  PressureParts parts;
  TransitionResult transitions;
};

std::vector<double> present(std::vector<double> v) {
  for (double x : v)
    if (!std::isnan(x)) return v;
  return {};
}

UnloadingBranch load(const std::string& name) {
  const auto t = read_series_tsv((kDir / (name + ".tsv")).string());
  UnloadingBranch b;
  TransitionInput in;
  std::vector<double> cols[6];
  const char* names[6] = {"P", "P_L", "P_S", "P_LL", "P_SS", "P_LS"};
  for (std::size_t r = 0; r < t.size(); ++r) {
    if (t.phase[r] != "unloading") continue;
    b.phi.push_back(t.at(r, "phi"));
    in.n_l.push_back(t.at(r, "n_L"));
    in.n_s.push_back(t.at(r, "n_S"));
    for (int c = 0; c < 6; ++c) cols[c].push_back(t.at(r, names[c]));
  }
  b.parts = {present(cols[0]), present(cols[1]), present(cols[2]),
             present(cols[3]), present(cols[4]), present(cols[5])};
  in.phi = b.phi;
  b.transitions = find_transitions(in);
  return b;
}

// The kept series are absent from this checkout (then the tests skip); once the directory
// is there, a missing series fails its test.
bool kept_series_absent() {
  return !fs::is_directory(kDir);
}

const ModulusPart& part(const ModulusReport& r, const std::string& name) {
  const auto* p = r.part(name);
  if (!p) throw std::runtime_error("no part " + name);
  return *p;
}

void expect_sums(const ModulusReport& r) {
  const double k = part(r, "K").k;
  EXPECT_NEAR(part(r, "K_L").k + part(r, "K_S").k, k, 1e-12 * k);
  EXPECT_NEAR(part(r, "K_LL").k + part(r, "K_SS").k + part(r, "K_LS").k, k, 1e-9 * k);
}

class SecondTransition : public ::testing::TestWithParam<int> {};

TEST_P(SecondTransition, KAsThePaperReadsIt) {
  const std::string name = "delta0.15_xs0.1_seed" + std::to_string(GetParam());
  if (kept_series_absent()) GTEST_SKIP() << kDir << " not in this checkout yet";
  ASSERT_TRUE(fs::exists(kDir / (name + ".tsv"))) << (kDir / (name + ".tsv")) << " is missing";
  const auto b = load(name);
  // The second transition's phi_J: from the criterion, or (where the criterion does not
  // separate it, as for seed 3 at the time of writing) the global maximum of dn_S/dphi.
  const auto& tr = b.transitions;
  ASSERT_TRUE(tr.second || tr.main_s) << tr.second_verdict;
  const double j1 = tr.first.phi_j, j2 = tr.second ? tr.second->phi_j : tr.main_s->phi;
  ASSERT_GT(j2, j1 + 0.05) << tr.second_verdict;

  const auto first = compute_moduli(b.phi, b.parts, {j1, std::nullopt, "first"});
  ASSERT_EQ(part(first, "K").status, PartStatus::ok) << part(first, "K").reason;
  // Small particles are rattlers at the first transition: K_S = 0 there (Fig. 14 open symbols).
  EXPECT_EQ(part(first, "K_S").status, PartStatus::not_jammed) << part(first, "K_S").reason;
  expect_sums(first);

  const auto second = compute_moduli(b.phi, b.parts, {j2, j1, "second"});
  const auto &k = part(second, "K"), &kl = part(second, "K_L"), &ks = part(second, "K_S");
  ASSERT_EQ(kl.status, PartStatus::ok) << kl.reason;
  ASSERT_EQ(ks.status, PartStatus::ok) << ks.reason;
  ASSERT_EQ(k.status, PartStatus::ok) << k.reason;
  expect_sums(second);
  // Each fit belongs to its transition: phi_J within [phi_J - 0.02, phi_J + one frame], a <= 3.
  EXPECT_EQ(kl.belongs_to, "first");
  EXPECT_EQ(ks.belongs_to, "second");
  EXPECT_GE(kl.fit->params->phi_j, j1 - 0.02);
  EXPECT_LE(kl.fit->params->phi_j, j1 + second.resolution);
  EXPECT_GE(ks.fit->params->phi_j, j2 - 0.02 - 1e-12);
  EXPECT_LE(ks.fit->params->phi_j, j2 + second.resolution);
  EXPECT_LE(kl.fit->params->a, 3.0);
  EXPECT_LE(ks.fit->params->a, 3.0);
  EXPECT_TRUE(ks.fit->a_prior_used);
  // Read inside the fits' points.
  for (const auto* p : {&kl, &ks}) {
    EXPECT_LE(p->fit->phi_min, second.phi_eval) << p->name;
    EXPECT_GE(p->fit->phi_max, second.phi_eval) << p->name;
  }
  // Sound: within 20 % of the data's own slope phi dP/dphi (five-point) and above the first
  // transition's K (the paper: by about 50 %; free fits of P there gave a = 9.3 and K = 2.7).
  ASSERT_TRUE(k.five_point_at_eval);
  EXPECT_NEAR(k.k, *k.five_point_at_eval, 0.2 * *k.five_point_at_eval) << name;
  EXPECT_GT(k.k, 1.5 * part(first, "K").k) << name;
  EXPECT_LT(k.k, 2.0) << name;
  EXPECT_GT(k.error.sys, 0.0);
  ASSERT_TRUE(k.error.total());
}
INSTANTIATE_TEST_SUITE_P(Delta015Xs01, SecondTransition, ::testing::Values(1, 2, 3));

// delta >= 0.41: one transition where both species jam together (Sec. V: K nearly constant
// in X_S along the line); every part gives K.
struct Scene {
  const char* delta;
  const char* xs;
  int seed;
};
void PrintTo(const Scene& s, std::ostream* os) {
  *os << "delta " << s.delta << ", X_S " << s.xs << ", seed " << s.seed;
}
class OneTransition : public ::testing::TestWithParam<Scene> {};

TEST_P(OneTransition, EveryPartJammedAndSound) {
  const auto& sc = GetParam();
  const std::string name = std::string("delta") + sc.delta + "_xs" + sc.xs + "_seed" + std::to_string(sc.seed);
  if (kept_series_absent()) GTEST_SKIP() << kDir << " not in this checkout yet";
  ASSERT_TRUE(fs::exists(kDir / (name + ".tsv"))) << (kDir / (name + ".tsv")) << " is missing";
  const auto b = load(name);
  const double j1 = b.transitions.first.phi_j;
  const auto r = compute_moduli(b.phi, b.parts, {j1, std::nullopt, "first"});
  for (const char* n : {"K", "K_L", "K_S", "K_LL", "K_SS", "K_LS"}) {
    const auto& p = part(r, n);
    EXPECT_EQ(p.status, PartStatus::ok) << name << " " << n << ": " << p.reason;
  }
  if (part(r, "K").status != PartStatus::ok) return;
  expect_sums(r);
  for (const char* n : {"K_L", "K_S"}) {
    const auto& p = part(r, n);
    EXPECT_GE(p.fit->params->phi_j, j1 - 0.02) << name << " " << n;
    EXPECT_LE(p.fit->params->phi_j, j1 + r.resolution) << name << " " << n;
    EXPECT_LE(p.fit->phi_max, j1 + 0.03 + 1e-12) << name << " " << n;
  }
  const auto& k = part(r, "K");
  ASSERT_TRUE(k.five_point_at_eval);
  EXPECT_NEAR(k.k, *k.five_point_at_eval, 0.2 * *k.five_point_at_eval) << name;
  ASSERT_TRUE(k.error.total());
  EXPECT_GT(k.error.sys, 0.0) << name;
}
INSTANTIATE_TEST_SUITE_P(
    DeltaLarge, OneTransition,
    ::testing::Values(Scene{"0.41", "0.1", 1}, Scene{"0.41", "0.1", 2}, Scene{"0.41", "0.1", 3}, Scene{"0.41", "0.3", 1},
                      Scene{"0.41", "0.3", 2}, Scene{"0.41", "0.3", 3}, Scene{"0.41", "0.5", 1}, Scene{"0.41", "0.5", 2},
                      Scene{"0.41", "0.5", 3}, Scene{"0.73", "0.1", 1}, Scene{"0.73", "0.1", 2}, Scene{"0.73", "0.1", 3},
                      Scene{"0.73", "0.3", 1}, Scene{"0.73", "0.3", 2}, Scene{"0.73", "0.3", 3}, Scene{"0.73", "0.5", 1},
                      Scene{"0.73", "0.5", 2}, Scene{"0.73", "0.5", 3}),
    [](const auto& tp) {
      std::string n = std::string("delta") + tp.param.delta + "_xs" + tp.param.xs + "_seed" + std::to_string(tp.param.seed);
      for (char& c : n)
        if (c == '.') c = 'p';
      return n;
    });

}  // namespace
