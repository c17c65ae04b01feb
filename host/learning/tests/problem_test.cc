// The learning configs read and checked before anything runs: a controller-learning config's
// structure, flags and initial weights as the rollouts' --set arguments, and the refusals that
// name the pointer and what is allowed (model and controller learning).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "controller_problem.h"
#include "model_problem.h"

namespace clothmpc::learning {
namespace {

namespace fs = std::filesystem;
using ::testing::Contains;
using ::testing::HasSubstr;

const fs::path kConfigs = fs::path(CLOTHMPC_SOURCE_DIR) / "configs";

TEST(LoadCtrlProblem, ReadsTheStructureAndTheFlags) {
  const fs::path config = kConfigs / "paper" / "learn_ctrl" / "W3_RwdE_Qk_Du.json";
  const tuning::CtrlProblem p = tuning::LoadCtrlProblem(config, {}, "");
  EXPECT_EQ(p.structure, learn::WeightStructure::kW3);
  EXPECT_TRUE(p.du);
  EXPECT_FALSE(p.adaptive);
  EXPECT_FALSE(p.reward_time);
  EXPECT_FALSE(p.greedy);
  EXPECT_EQ(p.mean0.size(), 4);  // qx, qy, qz, κ
  EXPECT_EQ(p.out, fs::path("runs") / "learn_ctrl_W3_RwdE_Qk_Du");
  EXPECT_GT(p.ts_s, 0);
  EXPECT_GT(p.horizon, 0);
  const std::vector<std::string> sets = tuning::WeightSets(p, p.mean0);
  EXPECT_THAT(sets, Contains("/controller/penalty=\"du\""));
  EXPECT_THAT(sets, Contains("/controller/adaptive_q=\"off\""));
  EXPECT_THAT(sets, Contains("/controller/kappa=null"));
  EXPECT_EQ(std::count_if(sets.begin(), sets.end(), [](const std::string& s) { return s.rfind("/controller/q=", 0) == 0; }), 1);
}

TEST(LoadCtrlProblem, RefusesInitialWeightsOfAnotherStructure) {
  const fs::path config = kConfigs / "paper" / "learn_ctrl" / "W3_RwdE_Qk_Du.json";
  try {
    tuning::LoadCtrlProblem(config, {"/parameters/mean=[0.5, 0.5]"}, "");
    FAIL() << "two initial weights were accepted for W3";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/parameters/mean"));
    EXPECT_THAT(e.what(), HasSubstr("expected 4 numbers"));
  }
}

TEST(LoadProblem, RefusesAParameterListOfAnotherLength) {
  const fs::path config = kConfigs / "learn" / "linear_com_n4_ts15.json";
  try {
    // θ given in the entry: the model needs no LUT (nor the data pack).
    identification::LoadProblem(config,
                                {"/model/stiffness_n_per_m=[-1, -1, -1]", "/model/damping_n_s_per_m=[-1, -1, -1]",
                                 "/model/delta_l0z_m=0", "/parameters/scale=[1, 1]"},
                                "");
    FAIL() << "a scale of two numbers was accepted for a model of seven parameters";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/parameters/scale"));
    EXPECT_THAT(e.what(), HasSubstr("expected 7 numbers, one per parameter of"));
  }
}

}  // namespace
}  // namespace clothmpc::learning
