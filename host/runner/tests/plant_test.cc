// One experiment through the loop (`clothmpc run`) and through the plant path of
// clothmpc_wam_sim_node (the commanded TCP poses in, Plant::Step) gives the same cloth
// trajectory, wind included.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/plant.h"

namespace clothmpc::runner {
namespace {

const std::string kConfig = std::string(CLOTHMPC_SOURCE_DIR) + "/configs/default.json";
// A side wind for 2 s: the default run's cloth swings by centimetres under it.
const std::vector<std::string> kWind = {
    R"(/disturbances/wind={"velocity_m_per_s": [0.0, 3.0, 0.0], "t_start_s": 1.0, "t_end_s": 3.0})",
    "/reference/extra_hold_s=0"};

std::unique_ptr<Experiment> Make() { return Build(LoadAndValidate(kConfig, kWind)); }

clothmpc_pose Pose(const Vec7& v) {
  clothmpc_pose p{};
  p.struct_size = sizeof(p);
  for (int a = 0; a < 3; ++a) p.p_W[a] = v[a];
  for (int a = 0; a < 4; ++a) p.q_xyzw[a] = v[3 + a];
  return p;
}

// The node's step: the TCP pose a client published, the grasp from the rigid piece at it.
double MaxDeviationOfTheNodePath(const RunResult& loop, bool with_effects) {
  std::unique_ptr<Experiment> ex = Make();
  Plant plant(*ex, with_effects ? PlantEffectsOf(*ex) : std::vector<std::unique_ptr<PlantEffect>>());
  const double tcp_offset_m = ex->cfg.doc.value["controller"]["tcp_offset_m"].get<double>();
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
  std::unique_ptr<Experiment> ex = Make();
  const RunResult loop = RunClosedLoop(*ex, RunOptions{});
  ASSERT_GT(loop.log.size(), 100u);
  // The node takes the command as a TCP pose: the grasp it derives from the pose differs from
  // the loop's corners by rounding (1e-16 m), which the cloth's dynamics may grow, but far below
  // a micrometre over the run.
  EXPECT_LT(MaxDeviationOfTheNodePath(loop, true), 1e-9);
  // Without the wind (the node before it shared the plant) the cloth is centimetres off.
  EXPECT_GT(MaxDeviationOfTheNodePath(loop, false), 1e-3);
}

TEST(Plant, WindIsAnEffectOnlyWhenItBlows) {
  WindSpec calm;
  calm.t_end_s = 1e9;
  calm.drag_coefficient = 1.2;
  calm.air_density_kg_per_m3 = 1.2;
  EXPECT_EQ(MakeWind(calm, 0.09), nullptr);
  calm.velocity_m_per_s = Eigen::Vector3d(1.0, 0.0, 0.0);
  EXPECT_NE(MakeWind(calm, 0.09), nullptr);
}

}  // namespace
}  // namespace clothmpc::runner
