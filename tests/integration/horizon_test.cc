// Prediction at the MPC's horizon (runner/horizon.h, clothmpc replay --horizon-s, learn model
// "objective": "horizon") and the model ABI's set_state (a state estimate keeps the rest shape).
// Every recording here is made in the test: a cloth moving rigidly with its grasp (the rigid
// baseline is then exact), and the FEM SOM's own motion (truth from one model, scored with it
// and with the linear COM).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "test_models.h"
#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/horizon.h"
#include "clothmpc/runner/replay.h"

namespace clothmpc {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using clothmpc::testing::CliResult;
using clothmpc::testing::RunCli;

constexpr double kTs = 0.02;

json LinearModel() { return clothmpc::testing::LinearComN4Ts20(); }

// An n x n cloth (0.3 m) whose nodes all move with the upper corners: a lateral swing and a
// push along the normal for move_s, then a hold.
recording::Recording Rigid(int n, double move_s, double hold_s) {
  recording::Recording r;
  r.grid = {n, n};
  const int frames = static_cast<int>(std::lround((move_s + hold_s) / kTs)) + 1, N = n * n;
  const Eigen::VectorXd x0 = mesh::FlatMesh(r.grid, 0.3, 0.3, Eigen::Vector3d(0, -0.4, 0.2), 0.0);
  r.positions.resize(3 * N, frames);
  for (int t = 0; t < frames; ++t) {
    const double s = std::min(t * kTs, move_s);
    const double ramp = 0.5 * (1 - std::cos(M_PI * s / move_s));
    const Eigen::Vector3d d(0.05 * std::sin(2 * M_PI * s / move_s) * ramp, 0.10 * ramp, 0.03 * ramp);
    r.t_s.push_back(t * kTs);
    for (int k = 0; k < N; ++k) {
      for (int a = 0; a < 3; ++a) r.positions(a * N + k, t) = x0[a * N + k] + d[a];
    }
  }
  r.meta = {{"source", "horizon_test"}};
  return r;
}

// An n x n cloth (0.3 m wide) held tilted, its lower edge 0.15 m out along the normal (as a
// cloth pushed by a swing or held by a stiff hem is), turning rigidly with its grasp about the
// vertical through the grasp's midpoint, by up to 60 degrees over move_s, then held; while it
// turns, the midpoint drifts 5 cm sideways. (A cloth hanging straight down would not show a
// turn: its lower corners stay below the upper ones.)
recording::Recording Turning(int n, double move_s, double hold_s) {
  recording::Recording r;
  r.grid = {n, n};
  const int frames = static_cast<int>(std::lround((move_s + hold_s) / kTs)) + 1, N = n * n;
  const Eigen::Vector3d mid(0, -0.4, 0.2);
  const Eigen::VectorXd x0 = mesh::FlatMesh(r.grid, 0.3, 0.3, mid - Eigen::Vector3d(0, 0, 0.15), 0.0);
  r.positions.resize(3 * N, frames);
  for (int t = 0; t < frames; ++t) {
    const double s = std::min(t * kTs, move_s);
    const double ramp = 0.5 * (1 - std::cos(M_PI * s / move_s));
    const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 3 * ramp, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d drift(0.05 * ramp, 0, 0);
    r.t_s.push_back(t * kTs);
    for (int k = 0; k < N; ++k) {
      const Eigen::Vector3d flat(x0[k], x0[N + k], x0[2 * N + k]);
      const Eigen::Vector3d tilted = flat + Eigen::Vector3d(0, 0.5 * (flat.z() - mid.z()), 0);
      const Eigen::Vector3d p = mid + drift + R * (tilted - mid);
      for (int a = 0; a < 3; ++a) r.positions(a * N + k, t) = p[a];
    }
  }
  r.meta = {{"source", "horizon_test"}};
  return r;
}

class Horizon : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = clothmpc::testing::FreshDir(std::string("horizon_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::unique_ptr<loader::ModelComponent> Model(const json& entry, double ts = kTs) {
    const fs::path cfg = dir_ / ("model_" + std::to_string(made_++) + ".json");
    WriteFileAtomically(cfg, json{{"som", entry}}.dump(2));
    configs_.push_back(runner::LoadAndValidate(cfg, {}, false));
    return runner::CreateModel(configs_.back(), "/som", ts);
  }

  // The FEM SOM n 5 driven by the rigid recording's upper corners: its own motion is the truth.
  recording::Recording FemTruth() {
    const recording::Recording drive = Rigid(5, 2.0, 0.6);
    auto fem = Model({{"plugin", "model/fem_som"}, {"n_rows", 5}});
    recording::Recording truth = drive;
    truth.positions = runner::Replay(*fem, drive).model;
    return truth;
  }

  fs::path dir_;
  int made_ = 0;
  std::vector<runner::ValidatedConfig> configs_;
};

TEST_F(Horizon, TheRigidBaselineIsExactWhenTheClothMovesWithTheGrasp) {
  auto com = Model(LinearModel());
  runner::HorizonOptions o;
  o.horizon_s = 0.3;
  const runner::HorizonResult r = runner::HorizonReplay(*com, Rigid(4, 2.0, 0.5), o);
  EXPECT_LT(r.rigid.at_horizon_m, 1e-12);
  EXPECT_LT(r.rigid.over_horizon_m, 1e-12);
  EXPECT_GT(r.constant_velocity.at_horizon_m, 1e-3) << "the swing accelerates: a constant velocity misses it";
  EXPECT_GT(r.model.at_horizon_m, 1e-3) << "a springy model hanging from frame 0 sags and swings";
  EXPECT_LT(r.skill_vs_rigid(), 0);
  // Every frame but the first (its backward difference) and the last 0.3 s starts a window.
  EXPECT_EQ(static_cast<int>(r.starts.size()), 126 - 1 - 15);
  for (const runner::HorizonStart& s : r.starts) EXPECT_NEAR(s.lead_s, 0.3, 1e-9);
  const json j = runner::HorizonJson(r);
  EXPECT_EQ(j["start"], "state");
  EXPECT_FALSE(j["model_beats_rigid"].get<bool>());
}

TEST_F(Horizon, TheTurningBaselineIsExactWhenTheClothTurnsWithTheGraspAndTheRigidOneIsNot) {
  auto com = Model(LinearModel());
  const recording::Recording rec = Turning(4, 2.0, 0.5);
  ASSERT_NEAR(rec.positions(mesh::Grid{4, 4}.lower_left(), 0), -0.15, 1e-12) << "the flat cloth as the test assumes";
  runner::HorizonOptions o;
  o.horizon_s = 0.3;
  const runner::HorizonResult h = runner::HorizonReplay(*com, rec, o);
  EXPECT_LT(h.turning.at_horizon_m, 1e-12);
  EXPECT_LT(h.turning.over_horizon_m, 1e-12);
  EXPECT_GT(h.rigid.at_horizon_m, 5e-3) << "the lower corners swing round with the turn: a fixed offset misses it";
  EXPECT_LT(h.skill_vs_turning(), 0);
  const json j = runner::HorizonJson(h);
  EXPECT_FALSE(j["model_beats_turning_rigid"].get<bool>());
  EXPECT_DOUBLE_EQ(j["turning_rigid"]["at_horizon_m"].get<double>(), h.turning.at_horizon_m);
  // Open loop from frame 0, as clothmpc replay scores it: the same.
  const runner::ReplayResult r = runner::Replay(*com, rec);
  EXPECT_LT(r.turning_lower_corner_rmse_m, 1e-12);
  EXPECT_GT(r.rigid_lower_corner_rmse_m, 0.05) << "60 degrees turn each lower corner's 0.15 m offset by 0.15 m";
  EXPECT_LT(r.skill_vs_turning, 0);
  // Where the grasp has no line (both corners at one point), nothing turns: the rigid baseline.
  Eigen::VectorXd together = Eigen::VectorXd::Zero(6), moved(6);
  moved << 0.1, 0.0, 0.0, 0.1, 0.0, 0.0;
  const Eigen::Vector3d lower(0.0, 0.0, -0.3);
  EXPECT_TRUE(runner::TurningRigidAt(together, moved, lower, 0).isApprox(Eigen::Vector3d(0.1, 0.0, -0.3)));
}

TEST_F(Horizon, TheTrueModelPredictsItsOwnMotionAndBeatsTheLinearComOnIt) {
  const recording::Recording truth = FemTruth();
  runner::HorizonOptions o;
  o.horizon_s = 0.5;
  auto fem = Model({{"plugin", "model/fem_som"}, {"n_rows", 5}});
  const runner::HorizonResult own = runner::HorizonReplay(*fem, truth, o);
  EXPECT_GT(own.skill_vs_rigid(), 0.8) << own.model.at_horizon_m << " vs rigid " << own.rigid.at_horizon_m;
  EXPECT_GT(own.skill_vs_constant_velocity(), 0.8);
  EXPECT_GT(own.rigid.at_horizon_m, 5e-3) << "the FEM cloth lags and swings: the rigid baseline must miss it";
  // The linear COM on the FEM's motion (n 4 of the 5 x 5: the recording is resampled): worse.
  auto com = Model(LinearModel());
  const runner::HorizonResult other = runner::HorizonReplay(*com, truth, o);
  EXPECT_GT(other.model.at_horizon_m, 2 * own.model.at_horizon_m);
}

TEST_F(Horizon, SetStateKeepsTheRestShapeAndResetTakesANewOne) {
  for (const json& entry : {LinearModel(), json{{"plugin", "model/fem_som"}, {"n_rows", 4}},
                            json{{"plugin", "model/bullet_som"}, {"n_rows", 4}}}) {
    const std::string name = entry["plugin"];
    auto m = Model(entry);
    ASSERT_TRUE(m->SetsState()) << name;
    const mesh::Grid g{4, 4};
    const Eigen::VectorXd x0 = mesh::FlatMesh(g, 0.3, 0.3, Eigen::Vector3d(0, -0.4, 0.2), 0.0);
    Eigen::VectorXd x1 = x0;  // the lower row 2 cm lower, moving down at 0.1 m/s
    for (int c = 0; c < 4; ++c) {
      x1[2 * 16 + c] -= 0.02;
      x1[3 * 16 + 2 * 16 + c] = -0.1;
    }
    clothmpc_grasp still{};
    still.struct_size = sizeof(still);
    for (int a = 0; a < 3; ++a) {
      still.left_W[a] = x0[a * 16 + g.upper_left()];
      still.right_W[a] = x0[a * 16 + g.upper_right()];
    }
    auto roll = [&](int steps) {
      for (int k = 0; k < steps; ++k) m->Step(still, kTs);
      return Eigen::VectorXd(m->State());
    };
    m->Reset(x0);
    const Eigen::VectorXd a = roll(10);
    m->SetState(x0);
    EXPECT_LT((m->State() - x0).cwiseAbs().maxCoeff(), 1e-12) << name << ": the state is what was set";
    EXPECT_LT((roll(10) - a).cwiseAbs().maxCoeff(), 1e-9) << name << ": set_state(x0) replays reset(x0)'s motion";
    m->SetState(x1);
    EXPECT_LT((m->State() - x1).cwiseAbs().maxCoeff(), 1e-12) << name;
    const Eigen::VectorXd from_set = roll(10);
    m->Reset(x1);
    const Eigen::VectorXd from_reset = roll(10);
    EXPECT_GT((from_set - from_reset).head(48).cwiseAbs().maxCoeff(), 1e-3)
        << name << ": after set_state the stretched row pulls back to the rest shape of x0; after reset it is the rest";
  }
}

TEST_F(Horizon, AnOutputEffectHasNoSetStateAndTheHorizonResetsAtEveryStart) {
  json drag = LinearModel();
  drag["effects"] = {{{"plugin", "effect/drag"}, {"linear_n_s_per_m3", 1.0}}};
  EXPECT_TRUE(Model(drag)->SetsState());
  json late = LinearModel();
  late["effects"] = {{{"plugin", "effect/sensor_latency"}, {"latency_s", 0.04}}};
  auto m = Model(late);
  EXPECT_FALSE(m->SetsState()) << "an estimate cannot go back through an output effect";
  runner::HorizonOptions o;
  o.horizon_s = 0.2;
  const runner::HorizonResult r = runner::HorizonReplay(*m, Rigid(4, 1.0, 0.3), o);
  EXPECT_EQ(runner::HorizonJson(r)["start"], "reset");
  o.start = runner::HorizonStartMode::kObserver;
  EXPECT_THROW(runner::HorizonReplay(*m, Rigid(4, 1.0, 0.3), o), InputError);
}

// A still cloth in a shape the linear COM does not hold (flat: the COM sags), turned 30 degrees
// about the vertical and moved 10 cm between two holds. From the frames themselves (`state`) the
// COM falls away from the measured shape at every start; in deviation from its own rest shape it
// predicts both holds, the second in a pose it never settled in (b turns with the grasp: right
// for a model that turns with its grasp, as the COM in its local frame and the SOMs do).
TEST_F(Horizon, TheDeviationStartPredictsAStillClothInAnyPoseWhateverShapeTheModelHolds) {
  const int n = 4, N = n * n;
  const double hold_s = 1.0, move_s = 2.0;
  recording::Recording r;
  r.grid = {n, n};
  const Eigen::VectorXd x0 = mesh::FlatMesh(r.grid, 0.3, 0.3, Eigen::Vector3d(0, -0.4, 0.2), 0.0);
  const Eigen::Vector3d mid(0, -0.4, 0.35);  // the midpoint of the upper corners
  const int frames = static_cast<int>(std::lround((2 * hold_s + move_s) / kTs)) + 1;
  r.positions.resize(3 * N, frames);
  for (int t = 0; t < frames; ++t) {
    const double s = std::clamp((t * kTs - hold_s) / move_s, 0.0, 1.0), ramp = 0.5 * (1 - std::cos(M_PI * s));
    const Eigen::Matrix3d R = Eigen::AngleAxisd(ramp * M_PI / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d shift(0.1 * ramp, 0, 0);
    r.t_s.push_back(t * kTs);
    for (int k = 0; k < N; ++k) {
      const Eigen::Vector3d p = R * (Eigen::Vector3d(x0[k], x0[N + k], x0[2 * N + k]) - mid) + mid + shift;
      for (int a = 0; a < 3; ++a) r.positions(a * N + k, t) = p[a];
    }
  }
  json turning = LinearModel();
  turning["local_frame"] = true;
  auto com = Model(turning);
  runner::HorizonOptions o;
  o.horizon_s = 0.3;
  o.every_s = 0.1;
  const runner::HorizonResult state = runner::HorizonReplay(*com, r, o);
  o.start = runner::HorizonStartMode::kDeviation;
  const runner::HorizonResult dev = runner::HorizonReplay(*com, r, o);
  EXPECT_GT(dev.deviation_rms_m, 5e-3) << "the flat frame is not the COM's hanging shape";
  int still = 0;
  for (size_t i = 0; i < dev.starts.size(); ++i) {
    const double t = dev.starts[i].t_s;
    if (!(t + o.horizon_s < hold_s - 1e-9 || t > hold_s + move_s + 1e-9)) continue;  // a window in a hold
    ++still;
    EXPECT_LT(dev.starts[i].model.at_horizon_m, 1e-4) << "t " << t;
    EXPECT_GT(state.starts[i].model.at_horizon_m, 3e-3) << "t " << t << ": from the frame itself the COM sags";
  }
  EXPECT_EQ(still, 14);  // 7 starts in each hold
  const json j = runner::HorizonJson(dev);
  EXPECT_EQ(j["start"], "deviation");
  EXPECT_GT(j["settle_s"].get<double>(), 0.0);
  // An estimate cannot be set through an output effect: refused, as for the observer.
  json late = turning;
  late["effects"] = {{{"plugin", "effect/sensor_latency"}, {"latency_s", 0.04}}};
  EXPECT_THROW(runner::HorizonReplay(*Model(late), r, o), InputError);
}

TEST_F(Horizon, AnObserverAtFullVisionWeightStartsFromTheFrames) {
  const recording::Recording truth = FemTruth();
  auto fem = Model({{"plugin", "model/fem_som"}, {"n_rows", 5}});
  runner::HorizonOptions o;
  o.horizon_s = 0.3;
  const runner::HorizonResult state = runner::HorizonReplay(*fem, truth, o);
  o.start = runner::HorizonStartMode::kObserver;
  o.vision_weight = 1.0;
  const runner::HorizonResult full = runner::HorizonReplay(*fem, truth, o);
  EXPECT_NEAR(full.model.at_horizon_m, state.model.at_horizon_m, 1e-12);
  o.vision_weight = 0.2;
  const runner::HorizonResult blended = runner::HorizonReplay(*fem, truth, o);
  EXPECT_NE(blended.model.at_horizon_m, state.model.at_horizon_m);
  EXPECT_EQ(runner::HorizonJson(blended)["vision_weight"], 0.2);
  o.vision_weight = 0;
  EXPECT_THROW(runner::HorizonReplay(*fem, truth, o), InputError);
}

TEST_F(Horizon, ReplayWritesTheHorizonFirstAndRefusesBadOptions) {
  const fs::path rec = dir_ / "rec";
  recording::Write(rec, Rigid(4, 1.0, 0.5));
  const fs::path cfg = dir_ / "c.json";
  WriteFileAtomically(cfg, json{{"som", LinearModel()}, {"controller", {{"ts_s", kTs}, {"horizon_steps", 10}}}}.dump(2));
  const std::string base = "replay '" + cfg.string() + "' --recording '" + rec.string() + "' --out '";
  const CliResult ok = RunCli(base + (dir_ / "out").string() + "'");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("at the horizon 0.20 s"), std::string::npos) << ok.out << ": Hp Ts of the config";
  EXPECT_LT(ok.out.find("at the horizon"), ok.out.find("open loop")) << "the horizon comes first";
  const json j = json::parse(std::ifstream(dir_ / "out" / "replay.json"));
  EXPECT_EQ(j["horizon"]["horizon_s"], 0.2);
  EXPECT_LT(j["horizon"]["rigid"]["at_horizon_m"].get<double>(), 1e-12);
  std::ifstream csv(dir_ / "out" / "horizon.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "t_start_s,lead_s,model_at_m,rigid_at_m,constant_velocity_at_m,model_over_m,rigid_over_m,constant_velocity_over_m,"
                    "turning_rigid_at_m,turning_rigid_over_m");
  EXPECT_NE(ok.out.find("rigid turning with the grasp"), std::string::npos) << ok.out;
  EXPECT_LT(j["horizon"]["turning_rigid"]["at_horizon_m"].get<double>(), 1e-12) << "no turn: the same as rigid";
  EXPECT_LT(j["turning_baseline"]["lower_corner_rmse_m"].get<double>(), 1e-12);
  struct Bad {
    std::string flags, says;
  };
  for (const Bad& b : {Bad{"--horizon-s 0", "--horizon-s 0: expected a horizon in (0, 60] s"},
                       Bad{"--horizon-s x", "--horizon-s x"}, Bad{"--horizon-every-s -1", "expected a spacing"},
                       Bad{"--horizon-start soon", "expected state, reset, offset, observer or deviation"},
                       Bad{"--velocity fast", "expected backward, central or zero"},
                       Bad{"--horizon-s 5", "spans 1.500 s; a horizon of 5.000 s needs a longer one"}}) {
    const fs::path out = dir_ / "bad";
    const CliResult r = RunCli(base + out.string() + "' " + b.flags);
    EXPECT_EQ(r.exit_code, 2) << b.flags;
    EXPECT_NE(r.err.find(b.says), std::string::npos) << b.flags << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << b.flags << ": nothing written";
  }
  // Provenance: the recording as read, what was done to it, the parameters and their source.
  EXPECT_EQ(j["recording_as_read"]["n_rows"], 4);
  EXPECT_NEAR(j["recording_as_read"]["uniform_step_s"].get<double>(), kTs, 1e-12);
  EXPECT_FALSE(j["recording_as_read"].contains("brought_to_model_grid"));
  EXPECT_EQ(j["parameters"]["kx_n_per_m"], LinearModel()["stiffness_n_per_m"][0]);
  const json given = j["model_entry_keys_given"];
  EXPECT_NE(std::find(given.begin(), given.end(), "stiffness_n_per_m"), given.end()) << given;
  EXPECT_EQ(std::find(given.begin(), given.end(), "mass_kg"), given.end()) << given << ": a default, not given";
  const fs::path rec7 = dir_ / "rec7";
  recording::Write(rec7, Rigid(7, 1.0, 0.5));
  ASSERT_EQ(RunCli("replay '" + cfg.string() + "' --recording '" + rec7.string() + "' --out '" + (dir_ / "out7").string() + "'").exit_code, 0);
  EXPECT_EQ(json::parse(std::ifstream(dir_ / "out7" / "replay.json"))["recording_as_read"]["brought_to_model_grid"],
            "nested sub-mesh (every node is a recorded node)");
  EXPECT_EQ(RunCli(base + (dir_ / "off").string() + "' --no-horizon").exit_code, 0);
  EXPECT_FALSE(fs::exists(dir_ / "off" / "horizon.csv"));
}

TEST_F(Horizon, LearnModelOnTheHorizonShipsAConfigThatReplaysToItsReward) {
  // Truth: the FEM's motion; the linear COM learns its stiffness and damping for the horizon.
  const recording::Recording truth = FemTruth();
  const fs::path rec = dir_ / "fem_truth";
  recording::Write(rec, truth);
  const json learn = {
      {"model", LinearModel()}, {"recordings", {rec.string()}}, {"validation_recordings", {rec.string()}},
      {"n", 4}, {"ts_s", kTs}, {"objective", "horizon"}, {"horizon", {{"horizon_s", 0.4}, {"every_s", 0.1}}},
      {"learner", "bobyqa"}, {"nlopt", {{"max_evaluations", 60}}},
      {"parameters", {{"free", {"kx_n_per_m", "kz_n_per_m", "bz_n_s_per_m"}},
                      {"scale", {100, 100, 100, 1, 1, 1, 0.01}},
                      {"mean", {-0.418, -0.392, -0.915, -1.73, -1.33, -2.26, 7.1}},
                      {"variance", {0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 1}},
                      {"lower", {-10, -10, -10, -10, -10, -10, 0}}, {"upper", {0, 0, 0, 0, 0, 0, 60}}}}};
  const fs::path cfg = dir_ / "learn.json";
  WriteFileAtomically(cfg, learn.dump(2));
  const CliResult r = RunCli("learn model '" + cfg.string() + "' --quiet --out '" + (dir_ / "learned").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json result = json::parse(std::ifstream(dir_ / "learned" / "result.json"));
  const json& initial = result["details"]["validation_initial"];
  const json& learned = result["details"]["validation_learned"];
  EXPECT_LT(learned["horizon_rms_m"].get<double>(), initial["horizon_rms_m"].get<double>());
  EXPECT_TRUE(learned.contains("horizon_rigid_rms_m"));
  EXPECT_TRUE(result["validation"][0].contains("rigid_lower_corner_rmse_m"));
  // The recording does not turn: the turning baseline is the rigid one.
  EXPECT_NEAR(learned["horizon_turning_rigid_rms_m"].get<double>(), learned["horizon_rigid_rms_m"].get<double>(), 1e-9);
  EXPECT_NEAR(result["validation"][0]["turning_lower_corner_rmse_m"].get<double>(),
              result["validation"][0]["rigid_lower_corner_rmse_m"].get<double>(), 1e-9);
  // The shipped config replays (as the linear COM at /com) to the learning's own reward.
  const fs::path fitted = dir_ / "learned" / "fitted.json";
  const json f = json::parse(std::ifstream(fitted));
  EXPECT_NE(f["description"].get<std::string>().find("clothmpc learn model"), std::string::npos);
  EXPECT_EQ(f["controller"]["horizon_steps"], 20);
  const CliResult rp = RunCli("replay '" + fitted.string() + "' --model /com --recording '" + rec.string() +
                              "' --horizon-every-s 0.1 --out '" + (dir_ / "rp").string() + "'");
  ASSERT_EQ(rp.exit_code, 0) << rp.err;
  const json j = json::parse(std::ifstream(dir_ / "rp" / "replay.json"));
  const double at = j["horizon"]["model"]["at_horizon_m"];
  EXPECT_NEAR(-1e4 * at * at, result["reward_cm2"].get<double>(), 1e-9 * std::abs(result["reward_cm2"].get<double>()) + 1e-12);
}

TEST_F(Horizon, AModelBuiltAgainstSdk12LoadsRunsAndFallsBackWhereItMust) {
  // model/old_sdk presents the vtable size and ABI minor of an SDK 1.2 plug-in: no
  // set_node_mass (1.3), no set_state (1.4).
  const std::string plugins = CLOTHMPC_TEST_PLUGIN_DIR;
  const json entry = {{"plugin", "model/old_sdk"}};
  const fs::path cfg = dir_ / "old.json";
  WriteFileAtomically(cfg, json{{"plugin_path", {plugins}}, {"som", entry},
                                {"controller", {{"ts_s", kTs}, {"horizon_steps", 10}}}}.dump(2));
  const CliResult list = RunCli("plugins --json", "CLOTHMPC_PLUGIN_PATH=" + plugins);
  ASSERT_EQ(list.exit_code, 0) << list.err;
  bool listed = false;
  for (const json& p : json::parse(list.out)) {
    if (p["name"] == "model/old_sdk") listed = p["abi"] == "1.2";
  }
  EXPECT_TRUE(listed) << list.out;
  const fs::path rec = dir_ / "rec";
  recording::Write(rec, Rigid(4, 1.0, 0.5));
  const CliResult r = RunCli("replay '" + cfg.string() + "' --recording '" + rec.string() + "' --out '" + (dir_ / "out").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(std::ifstream(dir_ / "out" / "replay.json"));
  EXPECT_EQ(j["horizon"]["start"], "reset") << "no set_state: reset at every start";
  EXPECT_LT(j["lower_corner_rmse_m"].get<double>(), 1e-9) << "it moves rigidly with the grasp, as the recording";
  // What needs an entry it lacks is refused by name.
  json hem = entry;
  hem["effects"] = {{{"plugin", "effect/hem_mass"}, {"extra_mass_kg", 0.01}}};
  const fs::path bad = dir_ / "hem.json";
  WriteFileAtomically(bad, json{{"plugin_path", {plugins}}, {"som", hem}}.dump(2));
  const CliResult refused = RunCli("replay '" + bad.string() + "' --recording '" + rec.string() + "' --out '" + (dir_ / "hem").string() + "'");
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  EXPECT_NE(refused.err.find("no set_node_mass"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(dir_ / "hem"));
  // In process: the loader sees the short vtable.
  const fs::path in = dir_ / "in.json";
  WriteFileAtomically(in, json{{"plugin_path", {plugins}}, {"som", entry}}.dump(2));
  configs_.push_back(runner::LoadAndValidate(in, {}, false));
  auto m = runner::CreateModel(configs_.back(), "/som", kTs);
  EXPECT_FALSE(m->SetsState());
  EXPECT_FALSE(m->TakesNodeMass());
}

TEST_F(Horizon, AModelWrittenInCAgainstSdk13LoadsAndRuns) {
  // model/sdk13 is plain C built against the ABI header exactly as SDK 1.3 shipped it
  // (tests/fixtures/sdk_1_3): the previous minor, with no C++ adapter in between.
  const std::string plugins = CLOTHMPC_TEST_PLUGIN_DIR;
  const CliResult list = RunCli("plugins --json", "CLOTHMPC_PLUGIN_PATH=" + plugins);
  ASSERT_EQ(list.exit_code, 0) << list.err;
  bool listed = false;
  for (const json& p : json::parse(list.out)) {
    if (p["name"] == "model/sdk13") listed = p["abi"] == "1.3";
  }
  EXPECT_TRUE(listed) << list.out;
  const fs::path cfg = dir_ / "sdk13.json";
  WriteFileAtomically(cfg, json{{"plugin_path", {plugins}}, {"som", {{"plugin", "model/sdk13"}}},
                                {"controller", {{"ts_s", kTs}, {"horizon_steps", 10}}}}.dump(2));
  const fs::path rec = dir_ / "rec13";
  recording::Write(rec, Rigid(4, 1.0, 0.5));
  const CliResult r = RunCli("replay '" + cfg.string() + "' --recording '" + rec.string() + "' --out '" + (dir_ / "out13").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(std::ifstream(dir_ / "out13" / "replay.json"));
  EXPECT_EQ(j["horizon"]["start"], "reset") << "no set_state (1.4): reset at every start";
  EXPECT_LT(j["lower_corner_rmse_m"].get<double>(), 1e-9);
}

TEST_F(Horizon, TheShippedFittedConfigsLoadAndTheirLutsHoldTheSameRows) {
  const fs::path fitted = fs::path(CLOTHMPC_SOURCE_DIR) / "configs" / "fitted";
  int com = 0, som = 0;
  for (const auto& e : fs::directory_iterator(fitted)) {
    if (e.path().extension() != ".json") continue;
    const json f = json::parse(std::ifstream(e.path()));
    ASSERT_TRUE(f.contains("description") && f["description"].get<std::string>().find("clothmpc learn model") != std::string::npos)
        << e.path() << ": says how it was made";
    const double ts = f["controller"]["ts_s"];
    configs_.push_back(runner::LoadAndValidate(e.path(), {}, false));
    const bool linear = f.contains("com");
    auto m = runner::CreateModel(configs_.back(), linear ? "/com" : "/som", ts);
    ASSERT_TRUE(m->Params().allFinite()) << e.path();
    if (!linear) {
      ++som;
      continue;
    }
    ++com;
    // The same (n, Ts) row from the shipped LUT of the same objective, through lut_file.
    const std::string name = e.path().stem().string();
    const std::string objective = name.substr(name.rfind('_') + 1);
    json entry = {{"plugin", "model/linear_com"}, {"n_rows", f["com"]["n_rows"]},
                  {"lut_file", (fitted / ("ThetaMdl_LUT_" + objective + ".csv")).string()}};
    auto from_lut = Model(entry, ts);
    const Eigen::VectorXd a = m->Params(), b = from_lut->Params();
    for (Eigen::Index i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-9 * std::abs(a[i]) + 1e-12) << name << " parameter " << i;
  }
  EXPECT_EQ(com, 16) << "the linear COM at n 4 and 7, four Ts, two objectives";
  EXPECT_EQ(som, 4) << "the Bullet and the FEM SOM, two objectives";
}

}  // namespace
}  // namespace clothmpc
