// The mesh log of /output/mesh_every_steps: what the recorder keeps, the file round trip, the
// errors of a bad file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "clothmpc/common/error.h"
#include "clothmpc/runner/mesh_log.h"

namespace clothmpc::runner {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// A 6N state whose node k sits at (k + s, 10 k + s, 100 k + s).
Eigen::VectorXd State(const mesh::Grid& g, double s) {
  const int n = g.num_nodes();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(6 * n);
  for (int k = 0; k < n; ++k) {
    x[k] = k + s;
    x[n + k] = 10 * k + s;
    x[2 * n + k] = 100 * k + s;
  }
  return x;
}

// A tap downstream of the recorder: it must see every hook.
struct Counting final : RunTap {
  int cloth = 0, world = 0;
  void Cloth(int, double, const Eigen::VectorXd&, const mesh::Grid&, const Eigen::VectorXd&, const mesh::Grid&) override { ++cloth; }
  void WorldSample(double, const clothmpc_measurement&) override { ++world; }
};

TEST(MeshLog, KeepsEveryNthStepAndEveryVisionSampleAndPassesHooksOn) {
  Counting next;
  MeshRecorder rec(3, 0.02, &next);
  const mesh::Grid som{3, 3}, est{2, 2};
  for (int k = 0; k < 7; ++k) rec.Cloth(k, (k + 1) * 0.02, State(som, k), som, State(est, -k), est);
  Eigen::VectorXd v = State(som, 0.5);
  clothmpc_measurement m{};
  m.n_rows = 3;
  m.n_cols = 3;
  m.positions = v.data();
  m.capture_time_s = 0.01;
  rec.WorldSample(0.11, m);
  m.n_rows = 2;  // another size: not logged, counted
  rec.WorldSample(0.2, m);
  EXPECT_EQ(next.cloth, 7);
  EXPECT_EQ(next.world, 2);
  const MeshLog& log = rec.log();
  ASSERT_EQ(log.som.num_frames(), 3);  // steps 0, 3, 6
  EXPECT_DOUBLE_EQ(log.som.t_s[1], 4 * 0.02);
  // Node-major float32: frame 1 (step 3), node 2 = (2 + 3, 20 + 3, 200 + 3).
  EXPECT_FLOAT_EQ(log.som.positions[(1 * 9 + 2) * 3 + 0], 5.f);
  EXPECT_FLOAT_EQ(log.som.positions[(1 * 9 + 2) * 3 + 1], 23.f);
  EXPECT_FLOAT_EQ(log.som.positions[(1 * 9 + 2) * 3 + 2], 203.f);
  EXPECT_EQ(log.estimate.grid.num_nodes(), 4);
  EXPECT_FLOAT_EQ(log.estimate.positions[(2 * 4 + 1) * 3 + 2], 100.f - 6.f);
  ASSERT_EQ(log.vision.num_frames(), 1);
  EXPECT_EQ(log.vision.dropped, 1);
  EXPECT_DOUBLE_EQ(log.vision.capture_s[0], 0.01);
  EXPECT_DOUBLE_EQ(log.vision.t_s[0], 0.11);

  const fs::path dir = fs::temp_directory_path() / ("clothmpc_mesh_log_test_" + std::to_string(::getpid()));
  WriteMeshLog(dir, log);
  const MeshLog back = ReadMeshLog(dir / kMeshLogFile);
  EXPECT_EQ(back.every_steps, 3);
  EXPECT_EQ(back.som.positions, log.som.positions);
  EXPECT_EQ(back.estimate.positions, log.estimate.positions);
  EXPECT_EQ(back.vision.capture_s, log.vision.capture_s);
  EXPECT_EQ(back.som.t_s, log.som.t_s);

  std::ofstream(dir / "other.json") << R"({"format": "clothmpc-recording/1"})";
  EXPECT_THAT([&] { ReadMeshLog(dir / "other.json"); },
              ThrowsMessage<InputError>(HasSubstr("/format = \"clothmpc-recording/1\"; expected \"clothmpc-mesh-log/1\"")));
  std::ofstream(dir / "short.json") << R"({"format": "clothmpc-mesh-log/1", "som": {"n_rows": 2, "n_cols": 2, "t_s": [0.1],
    "positions_f32": "AACAPw=="}, "estimate": {}, "vision": {}})";
  EXPECT_THAT([&] { ReadMeshLog(dir / "short.json"); },
              ThrowsMessage<InputError>(HasSubstr("/som/positions_f32 holds 1 floats; expected 12 (frames 1 x nodes 4 x 3)")));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace clothmpc::runner
