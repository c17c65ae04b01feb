// observer/bsom, Algorithm 1 case by case (paper Sec. IV-C; docs/method.md §2.4), through the
// host's loader and its nested-component services (loader::HostServices), with the real
// model/linear_com as the backup model (the parameters of configs/sim_lin.json).
//
// Tolerances: states are O(1) (positions ~0.5 m, velocities ~0.1 m/s). Where the B-SOM's result
// is compared with the model plug-in stepping itself, the two compute the same sums in a
// different order: 1e-12 after up to 14 steps (round-off ~1e-15 per step; a one-step error in
// the bring-forward changes the state by > 1e-3). Where only the blend is involved, 1e-14.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/common/error.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/loader/host_services.h"
#include "clothmpc/loader/registry.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"

namespace clothmpc {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

constexpr double kTs = 0.02;
constexpr double kModelTol = 1e-12;
constexpr double kBlendTol = 1e-14;
const mesh::Grid kGrid{4, 4};

const loader::Registry& Plugins() {
  static const loader::Registry* registry = [] {
    auto* r = new loader::Registry;
    for (const char* path : {CLOTHMPC_BSOM_PLUGIN_PATH, CLOTHMPC_EMA_PLUGIN_PATH,
                             CLOTHMPC_NONE_PLUGIN_PATH, CLOTHMPC_LINEAR_COM_PLUGIN_PATH,
                             CLOTHMPC_FEM_SOM_PLUGIN_PATH}) {
      r->Add(loader::LoadPluginFile(path));
    }
    return r;
  }();
  return *registry;
}

json Context() {
  return {{"ts_s", kTs},       {"seed", 0},           {"data_dir", ""}, {"config_dir", ""},
          {"project_dir", ""}, {"role", "observer"}, {"cloth_width_m", 0.3}};
}

// The linear B-SOM of configs/sim_lin.json (learned θ for n = 4, Ts = 20 ms).
json LinearModel() {
  return {{"plugin", "model/linear_com"},
          {"n_rows", 4},
          {"stiffness_n_per_m", {-41.7998405537012, -39.1879707090799, -91.4967890838762}},
          {"damping_n_s_per_m", {-1.72864429464933, -1.33085664353071, -2.2554123678956}},
          {"delta_l0z_m", 0.0709542759848484}};
}

json Bsom(const json& overrides = json::object(), const json& model = LinearModel()) {
  json e = {{"plugin", "observer/bsom"}, {"model", model}};
  for (auto it = overrides.begin(); it != overrides.end(); ++it) e[it.key()] = it.value();
  return e;
}

double MaxAbs(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  EXPECT_EQ(a.size(), b.size());
  return (a - b).cwiseAbs().maxCoeff();
}

// The start of a closed-loop run, with a yaw so that the local frame is not the world frame.
Eigen::VectorXd InitialState(const mesh::Grid& g = kGrid) {
  return mesh::InitialStateFromLowerCorners(g, Eigen::Vector3d(0.0, -0.4, 0.1),
                                            Eigen::Vector3d(0.24, -0.22, 0.1));
}

mesh::CornerPair UpperCorners(const Eigen::VectorXd& x, const mesh::Grid& g = kGrid) {
  return {mesh::NodePosition(x, g.num_nodes(), g.upper_left()),
          mesh::NodePosition(x, g.num_nodes(), g.upper_right())};
}

clothmpc_grasp Grasp(const Eigen::Vector3d& left, const Eigen::Vector3d& right) {
  clothmpc_grasp g{};
  g.struct_size = sizeof(g);
  for (int a = 0; a < 3; ++a) {
    g.left_W[a] = left[a];
    g.right_W[a] = right[a];
  }
  return g;
}

// The applied commands g_k of the main run: a few mm per step, the corner line turning.
clothmpc_grasp MainGrasp(int k) {
  const mesh::CornerPair c = UpperCorners(InitialState());
  const double t = k + 1;
  return Grasp(c.left_W + t * Eigen::Vector3d(0.004, 0.002, 0.001),
               c.right_W + t * Eigen::Vector3d(0.004, 0.0025, 0.001) +
                   Eigen::Vector3d(0, 0, 0.0005 * std::sin(t)));
}

// Other commands h_k, to make a measured state that is off the main run.
clothmpc_grasp OtherGrasp(int k) {
  const mesh::CornerPair c = UpperCorners(InitialState());
  const double t = k + 1;
  return Grasp(c.left_W + t * Eigen::Vector3d(-0.003, 0.001, 0.002),
               c.right_W + t * Eigen::Vector3d(-0.002, 0.001, 0.002));
}

// A measured mesh that owns its buffers, made from a 6N state.
struct Sample {
  std::vector<double> positions, velocities;
  clothmpc_measurement m{};

  Sample(const Eigen::VectorXd& x, const mesh::Grid& g, double capture_s,
         bool with_velocity = true)
      : positions(x.data(), x.data() + 3 * g.num_nodes()),
        velocities(x.data() + 3 * g.num_nodes(), x.data() + 6 * g.num_nodes()) {
    m.struct_size = sizeof(m);
    m.capture_time_s = capture_s;
    m.delivery_time_s = capture_s;
    m.n_rows = g.n_rows;
    m.n_cols = g.n_cols;
    m.frame = CLOTHMPC_FRAME_WORLD;
    m.has_velocity = with_velocity ? 1 : 0;
    m.positions = positions.data();
    m.velocities = velocities.data();
    m.capacity_nodes = static_cast<uint32_t>(g.num_nodes());
  }
};

class BsomTest : public ::testing::Test {
 protected:
  BsomTest() : host_(&Plugins(), Context()) {}

  std::unique_ptr<loader::ObserverComponent> Make(const json& entry) {
    return loader::Create<loader::ObserverComponent>(Plugins(), CLOTHMPC_KIND_OBSERVER, entry,
                                                     Context(), host_.api());
  }

  // A B-SOM reset to the initial state and predicted through g_0 .. g_{steps-1}.
  std::unique_ptr<loader::ObserverComponent> MakeRun(const json& entry, int steps) {
    auto o = Make(entry);
    o->Reset(InitialState(), 4, 4, 0.0);
    for (int k = 0; k < steps; ++k) o->Predict(MainGrasp(k), (k + 1) * kTs);
    return o;
  }

  // The backup model itself (same entry, same rest shape: reset to the initial state).
  std::unique_ptr<loader::ModelComponent> Model(const json& entry = LinearModel()) {
    auto m = loader::Create<loader::ModelComponent>(Plugins(), CLOTHMPC_KIND_MODEL, entry,
                                                    Context());
    m->Reset(InitialState(m->n_rows() == 4 ? kGrid : mesh::Grid{m->n_rows(), m->n_cols()}));
    return m;
  }

  // The model's state S_k after the main commands g_0 .. g_{k-1}.
  Eigen::VectorXd MainState(int k) {
    auto m = Model();
    for (int i = 0; i < k; ++i) m->Step(MainGrasp(i), kTs);
    return m->State();
  }

  // A state off the main run (the other commands h_0 .. h_{j-1}), then the main commands
  // g_from .. g_{to-1}: what bringing that state forward from step `from` to `to` must give.
  Eigen::VectorXd OffRun(int j, int from, int to) {
    auto m = Model();
    for (int i = 0; i < j; ++i) m->Step(OtherGrasp(i), kTs);
    for (int i = from; i < to; ++i) m->Step(MainGrasp(i), kTs);
    return m->State();
  }

  loader::HostServices host_;
};

TEST_F(BsomTest, IsAnEstimatorAtTheModelSizeAndEveryKeyIsDocumented) {
  auto o = Make(Bsom());
  EXPECT_EQ(o->info().role, CLOTHMPC_OBSERVER_ESTIMATOR);
  EXPECT_EQ(o->info().n_rows, 4);
  EXPECT_EQ(o->info().n_cols, 4);
  const json& props = Plugins().Get(CLOTHMPC_KIND_OBSERVER, "observer/bsom").schema["properties"];
  for (auto it = props.begin(); it != props.end(); ++it) {
    EXPECT_TRUE(it.value().contains("description")) << it.key();
    // The filter chain is optional: absent means no filter.
    if (it.key() != "filter") {
      EXPECT_TRUE(it.value().contains("default")) << it.key();
    }
  }
  EXPECT_EQ(props["vision_weight"]["default"], 0.2);
  EXPECT_EQ(props["max_delay_steps"]["default"], 12);
  EXPECT_EQ(props["max_distance_m"]["default"], 0.03);
  EXPECT_EQ(props["delay_rounding"]["default"], "floor");
  EXPECT_EQ(props["history_steps"]["default"], 12);
}

TEST_F(BsomTest, ResetSetsTheStateAndPredictStepsTheBackupModelWithTheAppliedGrasp) {
  auto o = Make(Bsom());
  o->Reset(InitialState(), 4, 4, 0.0);
  EXPECT_EQ(o->Estimate(96), InitialState()) << "the consistency probe at reset is undone";
  auto model = Model();
  for (int k = 0; k < 14; ++k) {
    o->Predict(MainGrasp(k), (k + 1) * kTs);
    model->Step(MainGrasp(k), kTs);
    ASSERT_LT(MaxAbs(o->Estimate(96), model->State()), kModelTol) << "step " << k;
  }
}

TEST_F(BsomTest, ALateSampleIsDiscardedAndTheStateIsUntouched) {
  auto o = MakeRun(Bsom(), 14);  // t = 0.28 s
  const Eigen::VectorXd before = o->Estimate(96);
  // S_1 captured at 0.02 s: Δt = 13 Ts > Δt_max = 12 Ts.
  Sample late(MainState(1), kGrid, 1 * kTs);
  EXPECT_EQ(o->Correct(late.m, 14 * kTs, nullptr), CLOTHMPC_FEEDBACK_LATE);
  EXPECT_EQ(o->Estimate(96), before) << "a discarded sample must not touch the state";
  // S_2 captured at 0.04 s: exactly 12 Ts is not late; brought forward with g_2..g_13 it is
  // the current state again.
  Sample edge(MainState(2), kGrid, 2 * kTs);
  EXPECT_EQ(o->Correct(edge.m, 14 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  EXPECT_LT(MaxAbs(o->Estimate(96), before), kModelTol);
  // A lower limit.
  auto strict = MakeRun(Bsom({{"max_delay_steps", 3}}), 14);
  Sample four(MainState(10), kGrid, 10 * kTs);
  EXPECT_EQ(strict->Correct(four.m, 14 * kTs, nullptr), CLOTHMPC_FEEDBACK_LATE);
}

TEST_F(BsomTest, AFarSampleIsDiscardedOnTheMeanAbsolutePositionDifference) {
  auto o = MakeRun(Bsom(), 5);
  const Eigen::VectorXd x = o->Estimate(96);
  // Every position 3.1 cm off: the mean is 3.1 cm > Δd_max = 3 cm.
  Eigen::VectorXd far = x;
  far.head(48).array() += 0.031;
  Sample s_far(far, kGrid, 5 * kTs);
  EXPECT_EQ(o->Correct(s_far.m, 5 * kTs, nullptr), CLOTHMPC_FEEDBACK_FAR);
  EXPECT_EQ(o->Estimate(96), x);
  // One node 0.5 m off along x: the mean over the 48 entries is 1.04 cm, accepted (the code's
  // gate is a mean, not a norm; docs/method.md §7 item 8).
  Eigen::VectorXd outlier = x;
  outlier[3] += 0.5;
  Sample s_outlier(outlier, kGrid, 5 * kTs);
  EXPECT_EQ(o->Correct(s_outlier.m, 5 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  // Velocities do not enter the gate.
  auto p = MakeRun(Bsom(), 5);
  Eigen::VectorXd fast = x;
  fast.tail(48).array() += 10.0;
  Sample s_fast(fast, kGrid, 5 * kTs);
  EXPECT_EQ(p->Correct(s_fast.m, 5 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  // A tighter limit.
  auto q = MakeRun(Bsom({{"max_distance_m", 0.005}}), 5);
  Eigen::VectorXd near = x;
  near.head(48).array() += 0.006;
  Sample s_near(near, kGrid, 5 * kTs);
  EXPECT_EQ(q->Correct(s_near.m, 5 * kTs, nullptr), CLOTHMPC_FEEDBACK_FAR);
}

TEST_F(BsomTest, AnAcceptedSampleBlendsTheWholeStateWithTheVisionWeight) {
  for (const double w : {0.2, 0.5, 1.0}) {
    SCOPED_TRACE(w);
    auto o = MakeRun(Bsom({{"vision_weight", w}}), 6);
    const Eigen::VectorXd x = o->Estimate(96);
    Eigen::VectorXd measured = x;
    for (int i = 0; i < 48; ++i) {
      measured[i] += 0.01 * std::sin(i);         // positions, grasped corners included
      measured[48 + i] += 0.05 * std::cos(i);    // velocities
    }
    Sample s(measured, kGrid, 6 * kTs);
    ASSERT_EQ(o->Correct(s.m, 6 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
    // eq. (4_xsom_update) with s = 0 (no delay): x_SOM <- (1 - W_V) x_SOM + W_V x_V.
    const Eigen::VectorXd expected = (1 - w) * x + w * measured;
    EXPECT_LT(MaxAbs(o->Estimate(96), expected), kBlendTol);
  }
  // Without measured velocities the sample's velocities are zero.
  auto o = MakeRun(Bsom({{"vision_weight", 0.5}}), 6);
  const Eigen::VectorXd x = o->Estimate(96);
  Sample s(x, kGrid, 6 * kTs, /*with_velocity=*/false);
  ASSERT_EQ(o->Correct(s.m, 6 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  Eigen::VectorXd expected = x;
  expected.tail(48) *= 0.5;
  EXPECT_LT(MaxAbs(o->Estimate(96), expected), kBlendTol);
}

TEST_F(BsomTest, WithZeroVisionWeightTheEstimateIsTheOpenLoopBackupModelExactly) {
  auto closed = Make(Bsom({{"vision_weight", 0.0}}));
  auto open = Make(Bsom({{"vision_weight", 0.0}}));
  closed->Reset(InitialState(), 4, 4, 0.0);
  open->Reset(InitialState(), 4, 4, 0.0);
  for (int k = 0; k < 10; ++k) {
    closed->Predict(MainGrasp(k), (k + 1) * kTs);
    open->Predict(MainGrasp(k), (k + 1) * kTs);
    if (k % 2 == 1) {
      Eigen::VectorXd measured = closed->Estimate(96);
      measured.head(48).array() += 0.01;
      Sample s(measured, kGrid, (k - 1) * kTs);
      ASSERT_EQ(closed->Correct(s.m, (k + 1) * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
    }
    ASSERT_EQ(closed->Estimate(96), open->Estimate(96)) << "step " << k;
  }
}

TEST_F(BsomTest, BringingASampleForwardWithSStoredInputsEqualsSteppingTheModelSTimes) {
  // 9 steps, a sample captured at step 2: Δt = 0.18 - 0.04 s, which is 6.999999999999999 Ts in
  // floating point; it must count 7 steps (the stored g_2 .. g_8), as 7 Ts does on the robot.
  ASSERT_EQ(std::floor((9 * kTs - 2 * kTs) / kTs), 6.0) << "the round-off case this test pins";
  auto o = MakeRun(Bsom({{"vision_weight", 1.0}, {"max_distance_m", 1.0}}), 9);
  const Eigen::VectorXd measured = OffRun(2, 0, 0);
  Sample s(measured, kGrid, 2 * kTs);
  ASSERT_EQ(o->Correct(s.m, 9 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  const Eigen::VectorXd expected = OffRun(2, 2, 9);
  EXPECT_LT(MaxAbs(o->Estimate(96), expected), kModelTol);
  EXPECT_GT(MaxAbs(OffRun(2, 2, 8), expected), 1e-3) << "one step fewer is clearly different";
  EXPECT_GT(MaxAbs(measured, expected), 1e-3);
  // Blended with W_V = 0.3, the brought-forward sample is what enters eq. (4_xsom_update).
  auto p = MakeRun(Bsom({{"vision_weight", 0.3}, {"max_distance_m", 1.0}}), 9);
  const Eigen::VectorXd x = p->Estimate(96);
  ASSERT_EQ(p->Correct(s.m, 9 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  EXPECT_LT(MaxAbs(p->Estimate(96), 0.7 * x + 0.3 * expected), kModelTol);
}

TEST_F(BsomTest, FloorCountsAFractionalDelayDownAndCeilUp) {
  // Δt = 4.5 Ts at t = 12 Ts: floor (the code) brings the sample forward with g_8 .. g_11,
  // ceil (the paper) with g_7 .. g_11.
  const json common = {{"vision_weight", 1.0}, {"max_distance_m", 1.0}};
  json floor_entry = common, ceil_entry = common;
  ceil_entry["delay_rounding"] = "ceil";
  auto by_floor = MakeRun(Bsom(floor_entry), 12);
  auto by_ceil = MakeRun(Bsom(ceil_entry), 12);
  Sample s(OffRun(3, 0, 0), kGrid, 12 * kTs - 4.5 * kTs);
  ASSERT_EQ(by_floor->Correct(s.m, 12 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  ASSERT_EQ(by_ceil->Correct(s.m, 12 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  EXPECT_LT(MaxAbs(by_floor->Estimate(96), OffRun(3, 8, 12)), kModelTol);
  EXPECT_LT(MaxAbs(by_ceil->Estimate(96), OffRun(3, 7, 12)), kModelTol);
  // At the delay limit: 12.5 Ts is 12 steps by floor (accepted) and 13 by ceil (late).
  auto f = MakeRun(Bsom(), 14);
  auto c = MakeRun(Bsom({{"delay_rounding", "ceil"}}), 14);
  Sample edge(MainState(2), kGrid, 14 * kTs - 12.5 * kTs);
  EXPECT_EQ(f->Correct(edge.m, 14 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  EXPECT_EQ(c->Correct(edge.m, 14 * kTs, nullptr), CLOTHMPC_FEEDBACK_LATE);
}

TEST_F(BsomTest, BeforeSInputsAreStoredTheSampleIsBroughtForwardWithThoseThereAre) {
  // After 3 steps a sample stamped 2 Ts before the start (s = 5) has only g_0 .. g_2 to go
  // through (the authors skip unfilled slots of their ring buffer).
  auto o = MakeRun(Bsom({{"vision_weight", 1.0}}), 3);
  Sample s(InitialState(), kGrid, -2 * kTs);
  ASSERT_EQ(o->Correct(s.m, 3 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  EXPECT_LT(MaxAbs(o->Estimate(96), MainState(3)), kModelTol);
  // The ring buffer keeps the newest history_steps inputs: with 4, after 6 steps it holds
  // g_2 .. g_5, which a 4-step delay goes through.
  auto p = MakeRun(Bsom({{"vision_weight", 1.0}, {"max_distance_m", 1.0},
                         {"max_delay_steps", 4}, {"history_steps", 4}}),
                   6);
  Sample t(OffRun(1, 0, 0), kGrid, 6 * kTs - 4 * kTs);
  ASSERT_EQ(p->Correct(t.m, 6 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  EXPECT_LT(MaxAbs(p->Estimate(96), OffRun(1, 2, 6)), kModelTol);
}

TEST_F(BsomTest, ResetClearsTheStoredInputsAndASampleFromTheFutureIsNotStepped) {
  auto o = MakeRun(Bsom({{"vision_weight", 1.0}, {"max_distance_m", 1.0}}), 5);
  o->Reset(InitialState(), 4, 4, 0.0);
  const Eigen::VectorXd measured = OffRun(2, 0, 0);
  Sample s(measured, kGrid, -3 * kTs);  // s = 3, but no input is stored since the reset
  ASSERT_EQ(o->Correct(s.m, 0.0, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  EXPECT_EQ(o->Estimate(96), measured);
  Sample future(InitialState(), kGrid, 0.05);  // Δt < 0 is clamped to s = 0
  ASSERT_EQ(o->Correct(future.m, 0.0, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  EXPECT_EQ(o->Estimate(96), InitialState());
}

TEST_F(BsomTest, ALargerMeshIsReducedOrResampledToTheModelSize) {
  for (const mesh::Grid g : {mesh::Grid{7, 7}, mesh::Grid{10, 10}, mesh::Grid{5, 6}}) {
    SCOPED_TRACE(std::to_string(g.n_rows) + "x" + std::to_string(g.n_cols));
    auto o = MakeRun(Bsom({{"vision_weight", 1.0}}), 0);
    Eigen::VectorXd big = InitialState(g);
    for (Eigen::Index i = 0; i < big.size(); ++i) big[i] += 0.002 * std::sin(0.7 * i);
    Sample s(big, g, 0.0);
    ASSERT_EQ(o->Correct(s.m, 0.0, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
    EXPECT_EQ(o->Estimate(96), mesh::ToGrid(big, g, kGrid));
  }
}

TEST_F(BsomTest, AnUnusableSampleIsInvalidAndTheStateIsUntouched) {
  auto o = MakeRun(Bsom(), 4);
  const Eigen::VectorXd x = o->Estimate(96);
  Sample nan(x, kGrid, 4 * kTs);
  nan.positions[7] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(o->Correct(nan.m, 4 * kTs, nullptr), CLOTHMPC_FEEDBACK_INVALID);
  Sample nan_velocity(x, kGrid, 4 * kTs);
  nan_velocity.velocities[7] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(o->Correct(nan_velocity.m, 4 * kTs, nullptr), CLOTHMPC_FEEDBACK_INVALID);
  Sample camera(x, kGrid, 4 * kTs);
  camera.m.frame = CLOTHMPC_FRAME_CAMERA;
  EXPECT_EQ(o->Correct(camera.m, 4 * kTs, nullptr), CLOTHMPC_FEEDBACK_INVALID)
      << "the B-SOM works in world frame; the camera extrinsics are upstream";
  Sample tiny(x, kGrid, 4 * kTs);
  tiny.m.n_rows = 1;
  EXPECT_EQ(o->Correct(tiny.m, 4 * kTs, nullptr), CLOTHMPC_FEEDBACK_INVALID);
  Eigen::VectorXd pinched = x;  // both grasped corners at one point: no local frame
  for (int a = 0; a < 3; ++a) pinched[a * 16 + 15] = pinched[a * 16 + 12];
  Sample no_frame(pinched, kGrid, 4 * kTs);
  EXPECT_EQ(o->Correct(no_frame.m, 4 * kTs, nullptr), CLOTHMPC_FEEDBACK_INVALID);
  EXPECT_EQ(o->Estimate(96), x);
}

TEST_F(BsomTest, AFilterSeesEveryMeasurementBeforeTheGates) {
  auto o = Make(Bsom({{"vision_weight", 1.0},
                      {"max_distance_m", 1.0},
                      {"filter", {{"plugin", "observer/ema"}, {"alpha", 0.5}}}}));
  o->Reset(InitialState(), 4, 4, 0.0);
  const Eigen::VectorXd m1 = InitialState();
  Eigen::VectorXd m2 = m1, m3 = m1;
  m2.head(48).array() += 0.02;
  m3.head(48).array() += 0.04;
  Sample s1(m1, kGrid, 0.0), s2(m2, kGrid, -1.0), s3(m3, kGrid, 0.1);
  ASSERT_EQ(o->Correct(s1.m, 0.0, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  EXPECT_LT(MaxAbs(o->Estimate(96), m1), kBlendTol) << "the first sample initialises the EMA";
  // Captured 1 s ago: LATE for the B-SOM, but the EMA has seen it (the authors' EMA ran
  // upstream of the RT node's gates, Algorithm 1 line 3).
  ASSERT_EQ(o->Correct(s2.m, 0.0, nullptr), CLOTHMPC_FEEDBACK_LATE);
  ASSERT_EQ(o->Correct(s3.m, 0.1, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  const Eigen::VectorXd x = o->Estimate(96);
  // 0.5 m3 + 0.25 m2 + 0.25 m1 = m1 + 0.025 on every position.
  for (int i = 0; i < 48; ++i) EXPECT_NEAR(x[i], m1[i] + 0.025, kBlendTol);
}

TEST_F(BsomTest, ANonlinearBackupModelIsSteppedAndResetThroughThePlugin) {
  const json fem = {{"plugin", "model/fem_som"}, {"n_rows", 4}};
  auto o = Make(Bsom({{"vision_weight", 1.0}, {"max_distance_m", 1.0}}, fem));
  o->Reset(InitialState(), 4, 4, 0.0);
  auto model = Model(fem);
  for (int k = 0; k < 3; ++k) {
    o->Predict(MainGrasp(k), (k + 1) * kTs);
    model->Step(MainGrasp(k), kTs);
  }
  EXPECT_EQ(o->Estimate(96), model->State()) << "the same plug-in, the same calls";
  // A sample one step old is brought forward by a second instance reset to it.
  const Eigen::VectorXd measured = model->State();
  Sample s(measured, kGrid, 2 * kTs);
  ASSERT_EQ(o->Correct(s.m, 3 * kTs, nullptr), CLOTHMPC_FEEDBACK_ACCEPTED);
  auto forward = Model(fem);
  forward->Reset(measured);
  forward->Step(MainGrasp(2), kTs);
  EXPECT_EQ(o->Estimate(96), forward->State());
  // The blended state is given to the model by a reset (which, for this model as for every
  // model of the ABI, also takes its reference shape from it): the next prediction steps a
  // model reset to the blended state.
  const Eigen::VectorXd blended = o->Estimate(96);
  o->Predict(MainGrasp(3), 4 * kTs);
  auto again = Model(fem);
  again->Reset(blended);
  again->Step(MainGrasp(3), kTs);
  EXPECT_EQ(o->Estimate(96), again->State());
}

TEST_F(BsomTest, RejectsBadValuesNamingTheKeyAndTheValue) {
  const std::vector<std::pair<json, std::string>> cases = {
      {{{"vision_weight", 1.5}}, "/vision_weight = 1.5; expected a number in [0, 1]"},
      {{{"vision_weight", -0.1}}, "/vision_weight = -0.1; expected a number in [0, 1]"},
      {{{"max_delay_steps", -1}}, "/max_delay_steps = -1; expected an integer in [0, 1000]"},
      {{{"max_delay_steps", 2.5}}, "/max_delay_steps = 2.5; expected an integer in [0, 1000]"},
      {{{"max_distance_m", 0}}, "/max_distance_m = 0; expected a number > 0"},
      {{{"delay_rounding", "round"}},
       "/delay_rounding = \"round\"; expected one of \"floor\", \"ceil\""},
      {{{"history_steps", 0}}, "/history_steps = 0; expected an integer in [1, 1000]"},
      {{{"history_steps", 5}},
       "/history_steps = 5 is smaller than /max_delay_steps = 12; expected history_steps >= "
       "max_delay_steps (a sample must be brought forward with every input applied since its "
       "capture)"},
      {{{"vison_weight", 0.2}},
       "/vison_weight is not a known key (did you mean \"vision_weight\"?); known: delay_rounding, filter, history_steps, "
       "max_delay_steps, max_distance_m, max_node_distance_m, model, order_gate, vision_weight"},
      {{{"model", {{"plugin", "solver/ipopt"}}}},
       "/model = {\"plugin\":\"solver/ipopt\"}; expected a component entry {\"plugin\": "
       "\"model/<name>\", ...}"},
      {{{"model", {{"plugin", "model/linear_com"}, {"n_rows", 1}}}},
       "/model: model/linear_com: /n_rows = 1; expected an integer >= 2"},
      {{{"filter", {{"plugin", "observer/none"}}}},
       "/filter = {\"plugin\":\"observer/none\"}; expected a filter observer (role FILTER, e.g. "
       "observer/ema); observer/none is an estimator"},
  };
  for (const auto& [overrides, message] : cases) {
    SCOPED_TRACE(overrides.dump());
    json entry = Bsom();
    for (auto it = overrides.begin(); it != overrides.end(); ++it) entry[it.key()] = it.value();
    try {
      Make(entry);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()),
                "observer/bsom failed to create: observer/bsom: " + message);
    }
  }
  // An unknown model plug-in: the host's message lists the known ones.
  try {
    Make(Bsom({}, {{"plugin", "model/linear_cmo"}}));
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("observer/bsom: /model: "));
    EXPECT_THAT(e.what(), HasSubstr("model/linear_com"));
  }
}

TEST_F(BsomTest, CallsBeforeResetAndWrongSizesAreErrors) {
  auto o = Make(Bsom());
  EXPECT_THROW(o->Predict(MainGrasp(0), kTs), RuntimeError);
  EXPECT_THROW(o->Estimate(96), RuntimeError);
  o->Reset(InitialState(), 4, 4, 0.0);
  try {
    o->Estimate(24);
    FAIL() << "expected an error";
  } catch (const RuntimeError& e) {
    EXPECT_STREQ(e.what(), "observer/bsom: get_estimate: observer/bsom: get_estimate: buffer of "
                           "24 doubles, the B-SOM state has 96 (6 x 16 nodes)");
  }
}

}  // namespace
}  // namespace clothmpc
