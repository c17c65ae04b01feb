// One experiment through the loop (`clothmpc run`) and through the plant path of
// clothmpc_wam_sim_node (the commanded TCP poses in, Plant::Step) gives the same cloth
// trajectory, wind included; the wind of /disturbances is the SOM's effect/wind.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/plant.h"

namespace clothmpc::runner {
namespace {

const std::string kConfig = std::string(CLOTHMPC_SOURCE_DIR) + "/configs/default.json";
// A side wind for 2 s: the default run's cloth swings by centimetres under it.
const std::vector<std::string> kCalm = {"/reference/extra_hold_s=0"};
const std::vector<std::string> kWind = {
    R"(/disturbances/wind={"velocity_m_per_s": [0.0, 3.0, 0.0], "t_start_s": 1.0, "t_end_s": 3.0})",
    "/reference/extra_hold_s=0"};

std::unique_ptr<Experiment> Make(const std::vector<std::string>& sets) { return Build(LoadAndValidate(kConfig, sets)); }

clothmpc_pose Pose(const Vec7& v) {
  clothmpc_pose p{};
  p.struct_size = sizeof(p);
  for (int a = 0; a < 3; ++a) p.p_W[a] = v[a];
  for (int a = 0; a < 4; ++a) p.q_xyzw[a] = v[3 + a];
  return p;
}

// The node's step: the TCP pose a client published, the grasp from the rigid piece at it.
double MaxDeviationOfTheNodePath(const RunResult& loop, const std::vector<std::string>& sets) {
  std::unique_ptr<Experiment> ex = Make(sets);
  Plant plant(*ex);
  const double tcp_offset_m = ex->spec.controller.tcp_offset_m;
  plant.Reset(tcp_offset_m);
  std::vector<double> buffer(3 * 1000);
  double worst = 0;
  for (const StepLog& row : loop.log) {
    const clothmpc_robot_command c =
        CommandFromTcp(Pose(row.tcp_desired), row.step * ex->ts_s, ex->cloth_width_m, tcp_offset_m);
    const clothmpc_robot_state& rs = plant.Step(c, row.step);
    while (true) {  // the node publishes every mesh the camera delivers
      clothmpc_measurement m{};
      m.struct_size = sizeof(m);
      m.positions = buffer.data();
      m.capacity_nodes = static_cast<uint32_t>(buffer.size() / 6);
      m.velocities = buffer.data() + buffer.size() / 2;
      if (!plant.Poll((row.step + 1) * ex->ts_s, m)) break;
    }
    const mesh::Grid& g = plant.grid();
    const int n = g.num_nodes();
    const Vec6 y = mesh::Interleave({mesh::NodePosition(plant.cloth(), n, g.lower_left()),
                                     mesh::NodePosition(plant.cloth(), n, g.lower_right())});
    worst = std::max(worst, (y - row.output).cwiseAbs().maxCoeff());
    for (int a = 0; a < 3; ++a) worst = std::max(worst, std::abs(rs.X_WT.p_W[a] - row.tcp_actual[a]));
  }
  return worst;
}

TEST(Plant, TheLoopAndTheSimulatorNodesPathGiveTheSameTrajectory) {
  std::unique_ptr<Experiment> ex = Make(kWind);
  const RunResult loop = RunClosedLoop(*ex, RunOptions{});
  ASSERT_GT(loop.log.size(), 100u);
  // The node takes the command as a TCP pose: the grasp it derives from the pose differs from
  // the loop's corners by rounding (1e-16 m), which the cloth's dynamics may grow, but far below
  // a micrometre over the run.
  EXPECT_LT(MaxDeviationOfTheNodePath(loop, kWind), 1e-9);
  // The same commands without the wind leave the cloth centimetres off: the wind acts on the
  // node's path.
  EXPECT_GT(MaxDeviationOfTheNodePath(loop, kCalm), 1e-3);
}

TEST(Plant, TheWindIsTheSomsWindEffectOnlyWhenItBlows) {
  const ValidatedConfig windy = LoadAndValidate(kConfig, kWind);
  const nlohmann::json& effects = windy.doc.value["som"]["effects"];
  ASSERT_TRUE(effects.is_array());
  ASSERT_EQ(effects.size(), 1u);
  const nlohmann::json& w = effects[0];
  EXPECT_EQ(w["plugin"], "effect/wind");
  EXPECT_EQ(w["velocity_x_m_per_s"], 0.0);
  EXPECT_EQ(w["velocity_y_m_per_s"], 3.0);
  EXPECT_EQ(w["t_start_s"], 1.0);
  EXPECT_EQ(w["t_end_s"], 3.0);
  // The keys not given take the effect's defaults: the same as the experiment schema's, which
  // `clothmpc report` reads (the wind's window).
  const WindSpec calm_spec = ParseExperimentSpec(LoadAndValidate(kConfig, kCalm).doc).disturbances.wind;
  EXPECT_EQ(w["drag_coefficient"], 1.2);
  EXPECT_EQ(w["drag_coefficient"], calm_spec.drag_coefficient);
  EXPECT_EQ(w["air_density_kg_per_m3"], calm_spec.air_density_kg_per_m3);
  const ValidatedConfig always = LoadAndValidate(kConfig, {R"(/disturbances/wind={"velocity_m_per_s": [1.0, 0.0, 0.0]})"});
  EXPECT_EQ(always.doc.value["som"]["effects"][0]["t_start_s"], calm_spec.t_start_s);
  EXPECT_EQ(always.doc.value["som"]["effects"][0]["t_end_s"], calm_spec.t_end_s);
  EXPECT_EQ(windy.doc.OriginOf("/som/effects/0/t_start_s"), windy.doc.OriginOf("/disturbances/wind/t_start_s"));
  // A config written from the validated document and loaded again gets the wind once.
  nlohmann::json as_given = windy.doc.value;
  StripInjectedDisturbances(as_given);
  EXPECT_FALSE(as_given["som"].contains("effects"));
  EXPECT_EQ(as_given["disturbances"]["wind"], windy.doc.value["disturbances"]["wind"]);
  // Still air adds nothing to the SOM.
  const ValidatedConfig calm = LoadAndValidate(kConfig, kCalm);
  EXPECT_FALSE(calm.doc.value["som"].contains("effects") && !calm.doc.value["som"]["effects"].empty());
  // A wind the effect refuses is named where it was given.
  try {
    LoadAndValidate(kConfig, {R"(/disturbances/wind={"velocity_m_per_s": [0.0, 300.0, 0.0]})"});
    ADD_FAILURE() << "a 300 m/s wind was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("velocity_y_m_per_s = 300"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--set"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(handed on from /disturbances/wind)"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace clothmpc::runner
