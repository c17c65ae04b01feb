// robot/wam_sim through its C vtable: dlopen the built plug-in, as the host loads it.
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clothmpc/sdk/abi.h"
#include "clothmpc/testing/plugin_library.h"
#include "wam_sim_config.h"
#include "wam_test_util.h"

namespace clothmpc::wam {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

class WamSimPlugin : public ::clothmpc::testing::PluginVtableTest<clothmpc_robot_vtable> {
 protected:
  void SetUp() override { OpenVtable(CLOTHMPC_WAM_SIM_PLUGIN_PATH); }

  clothmpc_instance* Create(const nlohmann::json& config, double width = 0.3) {
    return PluginVtableTest::Create(
        config, {{"ts_s", testing::kTs}, {"cloth_width_m", width}, {"role", "robot"}});
  }

  static clothmpc_robot_command Cmd(const mesh::CornerPair& corners, double t) {
    clothmpc_robot_command c{};
    c.struct_size = sizeof(c);
    const Eigen::Isometry3d X = mesh::TcpFromCorners(corners, testing::kTcpOffset);
    const Eigen::Quaterniond q(X.linear());
    c.X_WT.struct_size = sizeof(c.X_WT);
    for (int i = 0; i < 3; ++i) c.X_WT.p_W[i] = X.translation()[i];
    c.X_WT.q_xyzw[0] = q.x();
    c.X_WT.q_xyzw[1] = q.y();
    c.X_WT.q_xyzw[2] = q.z();
    c.X_WT.q_xyzw[3] = q.w();
    c.grasp.struct_size = sizeof(c.grasp);
    for (int i = 0; i < 3; ++i) {
      c.grasp.left_W[i] = corners.left_W[i];
      c.grasp.right_W[i] = corners.right_W[i];
    }
    c.t_s = t;
    return c;
  }

  clothmpc_robot_state State(clothmpc_instance* self) {
    clothmpc_robot_state s{};
    s.struct_size = sizeof(s);
    EXPECT_EQ(vtable_->get_state(self, &s, &error_), CLOTHMPC_OK) << error_text_;
    return s;
  }

  static mesh::CornerPair Start() {
    return testing::InitialUpperCorners(testing::Numbered(10).rows[0]);
  }

};

// The descriptor and the schema's shape are the conformance suite's (tests/conformance).

// The defaults are written once, in WamSimOptions{} / EntryOptions{}: the option table takes
// them from there, so the schema cannot drift from the code.
TEST_F(WamSimPlugin, AnEmptyEntryReadsAsTheBuiltInDefaults) {
  const EntryOptions a = ReadEntry(nlohmann::json::object()), b;
  EXPECT_EQ(a.sim.geometry.d_m, b.sim.geometry.d_m);
  EXPECT_EQ(a.sim.rest_rad, b.sim.rest_rad);
  EXPECT_EQ(a.sim.servo.natural_frequency_rad_s, b.sim.servo.natural_frequency_rad_s);
  EXPECT_EQ(a.sim.servo.max_acceleration_rad_s2, b.sim.servo.max_acceleration_rad_s2);
  EXPECT_EQ(a.sim.safety.box_max_m, b.sim.safety.box_max_m);
  EXPECT_EQ(a.sim.ik.damping, b.sim.ik.damping);
  EXPECT_EQ(a.tcp_offset_m, b.tcp_offset_m);
  EXPECT_TRUE(a.sim.pushes.empty());
}

TEST_F(WamSimPlugin, BadConfigsGiveOneLineNamingTheKeyTheValueAndWhatIsAllowed) {
  struct Case {
    nlohmann::json config;
    std::string expected;
  };
  const Case cases[] = {
      {{{"natural_frequency", 5}},
       "robot/wam_sim: /natural_frequency is not a known key (did you mean \"natural_frequency_rad_s\"?); known: base_position_m, "},
      {{{"ik", {{"damping", -1}}}},
       "robot/wam_sim: /ik/damping = -1; expected a number in [0, 10]"},
      {{{"natural_frequency_rad_s", {1, 2, 3}}},
       "robot/wam_sim: /natural_frequency_rad_s = [1,2,3]; expected a number in (0, 10000] or "
       "an array of 7 [rad/s]"},
      {{{"damping_ratio", {1, 1, 1, 0, 1, 1, 1}}},
       "robot/wam_sim: /damping_ratio/3 = 0; expected a number in (0, 100] [1]"},
      {{{"workspace", {{"min_m", {0, 0, 0}}, {"max_m", {1, -1, 1}}}}},
       "robot/wam_sim: /workspace/max_m/1 = -1.0; expected a number above /workspace/min_m/1 = 0 [m]"},
      {{{"rest_posture_rad", {0, 0, 0, 3.5, 0, 0, 0}}},
       "robot/wam_sim: /rest_posture_rad/3 = 3.5; expected a number within the joint limits "
       "[-0.9, 3.1] [rad]"},
      {{{"pushes", {{{"kind", "joint"}, {"t_start_s", 1}, {"duration_s", 0},
                     {"joint_acceleration_rad_s2", {0, 0, 0, 1, 0, 0, 0}}}}}},
       "robot/wam_sim: /pushes/0/duration_s = 0; expected a number > 0 [s]"},
      {{{"pushes", {{{"kind", "tcp"}, {"t_start_s", 1}, {"duration_s", 1},
                     {"displacement_m", {0, 0, -0.01}}},
                    {{"kind", "elbow"}, {"t_start_s", 1}, {"duration_s", 1}}}}},
       "robot/wam_sim: /pushes/1/kind = \"elbow\"; expected one of \"joint\", \"tcp\""},
      {{{"pushes", {{{"kind", "tcp"}, {"t_start_s", 1}, {"duration_s", 1},
                     {"joint_acceleration_rad_s2", {0, 0, 0, 1, 0, 0, 0}}}}}},
       "robot/wam_sim: /pushes/0/displacement_m = null; expected an array of 3 numbers [m] (required for kind \"tcp\")"},
      {{{"pushes", {{{"kind", "joint"}, {"t_start_s", 1}, {"duration_s", 1},
                     {"joint_acceleration_rad_s2", {0, 0, 0, 1, 0, 0}}}}}},
       "robot/wam_sim: /pushes/0/joint_acceleration_rad_s2 = [0,0,0,1,0,0]; expected an array "
       "of 7 numbers [rad/s^2]"},
  };
  for (const Case& c : cases) {
    clothmpc_instance* self = Create(c.config);
    EXPECT_EQ(self, nullptr) << c.config.dump();
    EXPECT_THAT(std::string(error_text_), StartsWith(c.expected)) << c.config.dump();
    EXPECT_EQ(std::string(error_text_).find('\n'), std::string::npos);
  }
}

TEST_F(WamSimPlugin, ResetCommandAdvanceStateThroughTheVtable) {
  clothmpc_instance* self = Create(nlohmann::json::object());
  ASSERT_NE(self, nullptr) << error_text_;
  const mesh::CornerPair start = Start();
  clothmpc_robot_command c0 = Cmd(start, 0.0);
  ASSERT_EQ(vtable_->reset(self, &c0, &error_), CLOTHMPC_OK) << error_text_;
  clothmpc_robot_state s = State(self);
  EXPECT_EQ(s.num_joints, 7);
  EXPECT_EQ(s.stale, 0);
  EXPECT_EQ(s.clipped_total, 0);
  // At rest exactly on the initial pose: the rigid piece puts the corners where commanded.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.grasp.left_W[i], start.left_W[i], 1e-9);
    EXPECT_NEAR(s.grasp.right_W[i], start.right_W[i], 1e-9);
  }
  // Move the corners 2 cm along -y over 20 steps, then hold 2 s: the state follows.
  mesh::CornerPair c = start;
  for (int k = 0; k < 120; ++k) {
    if (k < 20) {
      c.left_W.y() -= 0.001;
      c.right_W.y() -= 0.001;
    }
    const clothmpc_robot_command cmd = Cmd(c, k * testing::kTs);
    ASSERT_EQ(vtable_->command(self, &cmd, &error_), CLOTHMPC_OK) << error_text_;
    ASSERT_EQ(vtable_->advance(self, testing::kTs, &error_), CLOTHMPC_OK) << error_text_;
  }
  s = State(self);
  EXPECT_NEAR(s.t_s, 120 * testing::kTs, 1e-9);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.grasp.left_W[i], c.left_W[i], 1e-6);
    EXPECT_NEAR(s.grasp.right_W[i], c.right_W[i], 1e-6);
  }
  const Eigen::Vector3d l(s.grasp.left_W), r(s.grasp.right_W);
  EXPECT_NEAR((r - l).norm(), 0.3, 1e-12);  // the context's cloth_width_m
  vtable_->destroy(self);
}

TEST_F(WamSimPlugin, WidthFromTheConfigOverridesTheContext) {
  clothmpc_instance* self = Create({{"width_m", 0.25}}, 0.3);
  ASSERT_NE(self, nullptr) << error_text_;
  clothmpc_robot_command c0 = Cmd(Start(), 0.0);
  ASSERT_EQ(vtable_->reset(self, &c0, &error_), CLOTHMPC_OK) << error_text_;
  const clothmpc_robot_state s = State(self);
  const Eigen::Vector3d l(s.grasp.left_W), r(s.grasp.right_W);
  EXPECT_NEAR((r - l).norm(), 0.25, 1e-12);
  vtable_->destroy(self);
}

TEST_F(WamSimPlugin, ATcpPushDisplacesTheGraspByItsAmountAtThePeak) {
  const nlohmann::json config = {
      {"pushes", {{{"kind", "tcp"}, {"t_start_s", 0.5}, {"duration_s", 0.2},
                   {"displacement_m", {0.0, 0.01, -0.02}}}}}};
  clothmpc_instance* self = Create(config);
  ASSERT_NE(self, nullptr) << error_text_;
  clothmpc_robot_command c0 = Cmd(Start(), 0.0);
  ASSERT_EQ(vtable_->reset(self, &c0, &error_), CLOTHMPC_OK) << error_text_;
  const clothmpc_robot_state before = State(self);
  for (int k = 0; k < 30; ++k) {  // to t = 0.6 s, the peak
    const clothmpc_robot_command cmd = Cmd(Start(), k * testing::kTs);
    ASSERT_EQ(vtable_->command(self, &cmd, &error_), CLOTHMPC_OK);
    ASSERT_EQ(vtable_->advance(self, testing::kTs, &error_), CLOTHMPC_OK);
  }
  const clothmpc_robot_state peak = State(self);
  const Eigen::Vector3d d(0.0, 0.01, -0.02);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(peak.grasp.left_W[i] - before.grasp.left_W[i], d[i], 1e-9);
    EXPECT_NEAR(peak.grasp.right_W[i] - before.grasp.right_W[i], d[i], 1e-9);
    EXPECT_NEAR(peak.X_WT.p_W[i] - before.X_WT.p_W[i], d[i], 1e-9);
  }
  vtable_->destroy(self);
}

TEST_F(WamSimPlugin, UnreachableResetIsAnErrorLine) {
  clothmpc_instance* self = Create(
      {{"workspace", {{"min_m", {-3, -3, -3}}, {"max_m", {3, 3, 3}}, {"max_reach_m", 2.0}}}});
  ASSERT_NE(self, nullptr) << error_text_;
  mesh::CornerPair far = Start();
  far.left_W.y() = far.right_W.y() = -1.3;
  clothmpc_robot_command c0 = Cmd(far, 0.0);
  ASSERT_EQ(vtable_->reset(self, &c0, &error_), CLOTHMPC_ERROR);
  EXPECT_THAT(std::string(error_text_),
              StartsWith("robot/wam_sim: reset: the initial TCP pose p_W = (0.0000, -1.3000, "
                         "0.3400) m, q_xyzw = ("));
  EXPECT_THAT(std::string(error_text_), HasSubstr("is unreachable: IK residual"));
  vtable_->destroy(self);
}

TEST_F(WamSimPlugin, OutOfWorkspaceCommandsAreCountedInTheState) {
  clothmpc_instance* self = Create(nlohmann::json::object());
  ASSERT_NE(self, nullptr) << error_text_;
  clothmpc_robot_command c0 = Cmd(Start(), 0.0);
  ASSERT_EQ(vtable_->reset(self, &c0, &error_), CLOTHMPC_OK) << error_text_;
  mesh::CornerPair up = Start();
  up.left_W.z() += 1.0;  // 1 m up: too fast and above the box
  up.right_W.z() += 1.0;
  for (int k = 0; k < 3; ++k) {
    const clothmpc_robot_command cmd = Cmd(up, k * testing::kTs);
    ASSERT_EQ(vtable_->command(self, &cmd, &error_), CLOTHMPC_OK) << error_text_;
    ASSERT_EQ(vtable_->advance(self, testing::kTs, &error_), CLOTHMPC_OK);
  }
  EXPECT_EQ(State(self).clipped_total, 3);
  vtable_->destroy(self);
}

}  // namespace
}  // namespace clothmpc::wam
