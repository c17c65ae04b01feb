// The cross-model hidden-effect subset that CI runs (docs/discrepancy.md "Across models"; cases in
// cross_model_cases.h, the full set of every effect, three seeds and both directions is
// bench_diagnose's cross/...). The truth is one SOM at n 10, the base the other SOM at n 5,
// the recordings camera-like (jittered frame times, lost frames, 3 mm noise). Asserted: a clean
// recording names nothing with either base; a hidden effect is named exactly (a lag without
// tcp.csv as a command-to-mesh lag), its magnitude within the same-model tolerance, and the
// held-out gap above the oracle (the base with the true effect inserted) at least halved, and
// the magnitude range the diagnosis states around its fit holds the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cross_model_cases.h"

namespace clothmpc::testing {
namespace {

struct Param {
  std::string direction;
  std::vector<std::string> hidden;
  uint64_t seed = 1;
  bool with_tcp = false;
};

void PrintTo(const Param& p, std::ostream* os) {
  *os << p.direction;
  for (const std::string& h : p.hidden) *os << " " << h;
  *os << " seed " << p.seed;
}

cross::Case CaseOf(const Param& p) {
  for (const cross::Direction& d : cross::Directions()) {
    if (d.name == p.direction) return {d, p.hidden, p.seed, p.with_tcp};
  }
  throw std::runtime_error("no direction " + p.direction);
}

class Cross : public ::testing::TestWithParam<Param> {};

TEST_P(Cross, NamedExactlyOrNothingOnAClean) {
  const cross::Case c = CaseOf(GetParam());
  const cross::Outcome o = cross::Run(c);
  ASSERT_TRUE(o.error.empty()) << o.error;
  std::string named;
  for (const std::string& p : o.named) named += " " + p;
  std::printf("[cross] %s: hidden %s; named%s; verdict %s; rel. error %.3f (truth x%.2f of the fit, range x%.2f to x%.2f); "
              "held-out mesh RMSE %.2f -> %.2f mm (oracle %.2f)\n",
              ::testing::PrintToString(GetParam()).c_str(), o.hidden.dump().c_str(), named.c_str(), o.verdict.c_str(), o.rel_error,
              o.truth_factor, o.range_low, o.range_high, o.before * 1e3, o.after * 1e3, o.oracle * 1e3);
  EXPECT_TRUE(o.exact) << "named:" << named << "; verdict: " << o.verdict;
  if (c.hidden.empty()) return;
  EXPECT_LT(o.after, o.before);
  if (c.hidden.size() == 1) {
    EXPECT_TRUE(cross::WithinTolerance(c, o)) << "relative error " << o.rel_error;
    // The stated range brackets the fit and holds the truth.
    EXPECT_LE(o.range_low, 1.0);
    EXPECT_GE(o.range_high, 1.0);
    EXPECT_TRUE(o.truth_in_range) << "truth at x" << o.truth_factor << " of the fit, the range x" << o.range_low << " to x" << o.range_high;
  }
  EXPECT_GE(o.gap_closed, 0.5) << "before " << o.before * 1e3 << " after " << o.after * 1e3 << " oracle " << o.oracle * 1e3 << " mm";
}

// One SOM at both meshes (FEM n 10 truth, FEM n 5 base): the bending's rigidity B = k_b h² is
// the magnitude the two meshes share, to within 1.2-1.6 times (docs/discrepancy.md, "Magnitudes"),
// where the Bullet truth's bending is fitted at about 4 times B; and the fit closes the gap to the
// oracle, the base with the hidden rigidity on its own mesh (cross::OnMesh: 8.88 mm both, seed 1).
TEST(CrossMesh, OneModelAtTwoMeshesSharesTheBendingRigidity) {
  const cross::Case c{{"fem10_to_fem5", "fem10_truth", "fem5_base", 9, 4}, {"effect/bending"}, 1, false};
  const cross::Outcome o = cross::Run(c);
  ASSERT_TRUE(o.error.empty()) << o.error;
  std::printf("[cross] fem10_to_fem5 bending seed 1: hidden %s; rel. error %.3f (truth x%.2f of the fit, range x%.2f to x%.2f); "
              "held-out mesh RMSE %.2f -> %.2f mm (oracle %.2f)\n",
              o.hidden.dump().c_str(), o.rel_error, o.truth_factor, o.range_low, o.range_high, o.before * 1e3, o.after * 1e3,
              o.oracle * 1e3);
  EXPECT_TRUE(o.exact) << "verdict: " << o.verdict;
  EXPECT_LT(o.after, o.before);
  EXPECT_LT(o.rel_error, 0.7) << "B = k_b h^2 should carry over between the meshes of one model";
  EXPECT_TRUE(o.truth_in_range) << "truth at x" << o.truth_factor << " of the fit, the range x" << o.range_low << " to x" << o.range_high;
  EXPECT_GE(o.gap_closed, 0.5) << "before " << o.before * 1e3 << " after " << o.after * 1e3 << " oracle " << o.oracle * 1e3 << " mm";
}

INSTANTIATE_TEST_SUITE_P(
    Diagnose, Cross,
    ::testing::Values(Param{"bullet10_to_fem5", {}}, Param{"fem10_to_bullet5", {}},
                      Param{"bullet10_to_fem5", {"effect/hem_mass"}}, Param{"fem10_to_bullet5", {"effect/sensor_latency"}},
                      Param{"bullet10_to_fem5", {"effect/hem_mass", "effect/sensor_latency"}},
                      // The third cloth (tests/fixtures/test_plugins/xpbd_cloth.h) against both bases.
                      Param{"xpbd10_to_fem5", {}}, Param{"xpbd10_to_bullet5", {}}, Param{"xpbd10_to_fem5", {"effect/wind"}}),
    [](const ::testing::TestParamInfo<Param>& info) {
      std::string n = info.param.direction;
      for (const std::string& h : info.param.hidden) n += "_" + h.substr(h.find('/') + 1);
      if (info.param.hidden.empty()) n += "_clean";
      return n;
    });

}  // namespace
}  // namespace clothmpc::testing
