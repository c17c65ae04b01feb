// Every robot plug-in (the WAM and its stand-ins) and every sensor plug-in (the camera and its
// stand-ins) found, through the C vtable only. A plug-in that talks to hardware over ROS gets a
// master on loopback (entries.json "environment") and, with no driver on the other side, must
// refuse to start within its timeout with one line, not hang.
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "conformance.h"

namespace clothmpc::conformance {
namespace {

using nlohmann::json;

// A plug-in that needs a partner process (a robot driver, a camera node) to do anything.
bool NeedsAPartner(const Plugin& p) { return !Partner(p).empty(); }

// The TCP pose of the paper's Eq. (7) for a horizontal corner line along x: the rigid piece
// 9 cm above the corners' midpoint, R_TCP = [Y X -Z] (a half turn about (1, 1, 0)/sqrt 2).
clothmpc_robot_command CommandFor(const clothmpc_grasp& g, double t) {
  clothmpc_robot_command c{};
  c.struct_size = sizeof(c);
  c.X_WT.struct_size = sizeof(c.X_WT);
  for (int a = 0; a < 3; ++a) c.X_WT.p_W[a] = 0.5 * (g.left_W[a] + g.right_W[a]);
  c.X_WT.p_W[2] += 0.09;
  const double s = std::sqrt(0.5);
  c.X_WT.q_xyzw[0] = s;
  c.X_WT.q_xyzw[1] = s;
  c.X_WT.q_xyzw[2] = 0;
  c.X_WT.q_xyzw[3] = 0;
  c.grasp = g;
  c.t_s = t;
  return c;
}

class RobotConformance : public ::testing::TestWithParam<Plugin> {
 protected:
  void SetUp() override {
    ASSERT_EQ(PrepareEnvironment(GetParam()), "");
    robot_ = Make();
    ASSERT_TRUE(robot_->ok()) << robot_->message();
  }
  std::unique_ptr<Instance> Make() {
    return std::make_unique<Instance>(GetParam(), Entry(GetParam()), Context(GetParam(), "robot"));
  }
  const clothmpc_robot_vtable& v() const { return VtableOf<clothmpc_robot_vtable>(GetParam()); }
  // Holds the pose of the flat cloth's grasp for 2 s; the state at the end.
  clothmpc_robot_state Hold(Instance& r) {
    const clothmpc_grasp g = GraspOf(FlatHangingState(4, 4), 4, 4);
    clothmpc_robot_command c = CommandFor(g, 0.0);
    EXPECT_EQ(v().reset(r.get(), &c, r.error()), CLOTHMPC_OK) << r.message();
    for (int k = 1; k <= 100; ++k) {
      c.t_s = 0.02 * k;
      EXPECT_EQ(v().command(r.get(), &c, r.error()), CLOTHMPC_OK) << r.message();
      EXPECT_EQ(v().advance(r.get(), 0.02, r.error()), CLOTHMPC_OK) << r.message();
    }
    clothmpc_robot_state s{};
    s.struct_size = sizeof(s);
    EXPECT_EQ(v().get_state(r.get(), &s, r.error()), CLOTHMPC_OK) << r.message();
    return s;
  }
  std::unique_ptr<Instance> robot_;
};

TEST_P(RobotConformance, HoldsAStillCommand) {
  if (NeedsAPartner(GetParam())) return;  // RefusesToStartWithoutItsDriver covers it
  const clothmpc_robot_state s = Hold(*robot_);
  const clothmpc_grasp g = GraspOf(FlatHangingState(4, 4), 4, 4);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(s.grasp.left_W[a], g.left_W[a], 0.01) << "left corner, axis " << a;
    EXPECT_NEAR(s.grasp.right_W[a], g.right_W[a], 0.01) << "right corner, axis " << a;
    EXPECT_TRUE(std::isfinite(s.X_WT.p_W[a]));
  }
  const double qn = std::hypot(std::hypot(s.X_WT.q_xyzw[0], s.X_WT.q_xyzw[1]),
                               std::hypot(s.X_WT.q_xyzw[2], s.X_WT.q_xyzw[3]));
  EXPECT_NEAR(qn, 1.0, 1e-9) << "a unit quaternion";
  EXPECT_EQ(s.stale, 0);
  EXPECT_GE(s.num_joints, 0);
  EXPECT_LE(s.num_joints, 7);
}

TEST_P(RobotConformance, IsDeterministic) {
  if (NeedsAPartner(GetParam())) return;
  auto other = Make();
  ASSERT_TRUE(other->ok());
  const clothmpc_robot_state a = Hold(*robot_), b = Hold(*other);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a.X_WT.p_W[i], b.X_WT.p_W[i]);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(a.joints_rad[i], b.joints_rad[i]);
}

TEST_P(RobotConformance, RefusesToStartWithoutItsDriver) {
  if (!NeedsAPartner(GetParam())) return;
  json entry = Entry(GetParam());
  if (entry.contains("connect_timeout_s")) entry["connect_timeout_s"] = 0.5;
  Instance robot(GetParam(), entry, Context(GetParam(), "robot"));
  ASSERT_TRUE(robot.ok()) << robot.message();
  clothmpc_robot_command c = CommandFor(GraspOf(FlatHangingState(4, 4), 4, 4), 0.0);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(v().reset(robot.get(), &c, robot.error()), CLOTHMPC_ERROR);
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_FALSE(robot.message().empty());
  EXPECT_EQ(robot.message().find('\n'), std::string::npos) << "one line";
  EXPECT_LT(waited, 30.0) << "it gives up instead of waiting for " << Partner(GetParam());
}

INSTANTIATE_TEST_SUITE_P(Every, RobotConformance, ::testing::ValuesIn(OfKind(CLOTHMPC_KIND_ROBOT)),
                         [](const auto& info) { return TestName(info.param); });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(RobotConformance);

// --- sensors ------------------------------------------------------------------------------------

struct Delivered {
  double capture_s, delivery_s;
  int n_rows, n_cols, frame;
  std::vector<double> positions;
  bool operator==(const Delivered& o) const {
    auto same = [](const std::vector<double>& a, const std::vector<double>& b) {
      if (a.size() != b.size()) return false;
      for (size_t i = 0; i < a.size(); ++i) {
        if (!(a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i])))) return false;
      }
      return true;
    };
    return capture_s == o.capture_s && delivery_s == o.delivery_s && n_rows == o.n_rows &&
           n_cols == o.n_cols && frame == o.frame && same(positions, o.positions);
  }
};

class SensorConformance : public ::testing::TestWithParam<Plugin> {
 protected:
  static constexpr int kRows = 10, kCols = 10;
  void SetUp() override {
    ASSERT_EQ(PrepareEnvironment(GetParam()), "");
    sensor_ = Make();
    ASSERT_TRUE(sensor_->ok()) << sensor_->message();
    clothmpc_sensor_info info{};
    info.struct_size = sizeof(info);
    ASSERT_EQ(v().get_info(sensor_->get(), &info, sensor_->error()), CLOTHMPC_OK);
    info_ = info;
  }
  std::unique_ptr<Instance> Make() {
    return std::make_unique<Instance>(GetParam(), Entry(GetParam()), Context(GetParam(), "sensor"));
  }
  const clothmpc_sensor_vtable& v() const { return VtableOf<clothmpc_sensor_vtable>(GetParam()); }
  // Shows the sensor a cloth swinging sideways for 2 s at 50 Hz; everything it delivers.
  std::vector<Delivered> Watch(Instance& s) {
    std::vector<Delivered> out;
    const clothmpc_grasp g = GraspOf(FlatHangingState(kRows, kCols), kRows, kCols);
    const clothmpc_pose X_WT = CommandFor(g, 0).X_WT;
    const size_t capacity = 200 * 200;
    std::vector<double> positions(3 * capacity), velocities(3 * capacity);
    for (int k = 0; k <= 100; ++k) {
      const double t = 0.02 * k;
      std::vector<double> x = FlatHangingState(kRows, kCols);
      for (int i = 0; i < kRows * kCols; ++i) x[static_cast<size_t>(i)] += 0.02 * std::sin(3 * t);
      const clothmpc_cloth_view truth{sizeof(clothmpc_cloth_view), kRows, kCols, x.data(), t};
      EXPECT_EQ(v().sense(s.get(), &truth, &X_WT, s.error()), CLOTHMPC_OK) << s.message();
      for (;;) {
        clothmpc_measurement m{};
        m.struct_size = sizeof(m);
        m.positions = positions.data();
        m.velocities = velocities.data();
        m.capacity_nodes = static_cast<uint32_t>(capacity);
        int32_t available = 0;
        EXPECT_EQ(v().poll(s.get(), t, &m, &available, s.error()), CLOTHMPC_OK) << s.message();
        if (available == 0) break;
        const size_t nodes = static_cast<size_t>(m.n_rows) * m.n_cols;
        out.push_back({m.capture_time_s, m.delivery_time_s, m.n_rows, m.n_cols, m.frame,
                       std::vector<double>(positions.begin(), positions.begin() +
                                                                   static_cast<long>(3 * nodes))});
        EXPECT_LE(m.capture_time_s, m.delivery_time_s + 1e-12);
        EXPECT_LE(m.delivery_time_s, t + 1e-12) << "delivered before it was due";
        if (out.size() > 10000) return out;
      }
    }
    return out;
  }
  std::unique_ptr<Instance> sensor_;
  clothmpc_sensor_info info_{};
};

TEST_P(SensorConformance, DeliversMeshesOfItsDeclaredSizeAndFrame) {
  EXPECT_TRUE(info_.frame == CLOTHMPC_FRAME_WORLD || info_.frame == CLOTHMPC_FRAME_CAMERA ||
              info_.frame == CLOTHMPC_FRAME_CAMERA_RAW);
  if (NeedsAPartner(GetParam())) {
    // Nothing publishes: a poll returns no measurement (and does not block).
    EXPECT_TRUE(Watch(*sensor_).empty());
    return;
  }
  const std::vector<Delivered> got = Watch(*sensor_);
  ASSERT_FALSE(got.empty()) << "nothing delivered in 2 s";
  for (const Delivered& d : got) {
    EXPECT_EQ(d.frame, info_.frame);
    EXPECT_EQ(d.n_rows, info_.n_rows > 0 ? info_.n_rows : kRows);
    EXPECT_EQ(d.n_cols, info_.n_cols > 0 ? info_.n_cols : kCols);
    int finite = 0;
    for (double p : d.positions) finite += std::isfinite(p);
    if (d.frame != CLOTHMPC_FRAME_CAMERA_RAW) {
      EXPECT_EQ(finite, static_cast<int>(d.positions.size())) << "holes only in raw camera meshes";
    }
    EXPECT_GT(finite, 0);
  }
}

TEST_P(SensorConformance, IsDeterministicUnderASeed) {
  if (NeedsAPartner(GetParam())) return;
  auto other = Make();
  ASSERT_TRUE(other->ok());
  EXPECT_TRUE(Watch(*sensor_) == Watch(*other));
}

TEST_P(SensorConformance, RefusesABufferTooSmall) {
  if (NeedsAPartner(GetParam())) return;
  const clothmpc_grasp g = GraspOf(FlatHangingState(kRows, kCols), kRows, kCols);
  const clothmpc_pose X_WT = CommandFor(g, 0).X_WT;
  std::vector<double> x = FlatHangingState(kRows, kCols);
  std::vector<double> tiny(3), tiny_v(3);
  bool refused = false;
  for (int k = 0; k <= 100 && !refused; ++k) {
    const clothmpc_cloth_view truth{sizeof(clothmpc_cloth_view), kRows, kCols, x.data(), 0.02 * k};
    ASSERT_EQ(v().sense(sensor_->get(), &truth, &X_WT, sensor_->error()), CLOTHMPC_OK);
    clothmpc_measurement m{};
    m.struct_size = sizeof(m);
    m.positions = tiny.data();
    m.velocities = tiny_v.data();
    m.capacity_nodes = 1;
    int32_t available = 0;
    if (v().poll(sensor_->get(), 0.02 * k, &m, &available, sensor_->error()) == CLOTHMPC_ERROR) {
      refused = true;
      EXPECT_FALSE(sensor_->message().empty());
    } else {
      ASSERT_EQ(available, 0) << "a mesh written into a buffer of one node";
    }
  }
  EXPECT_TRUE(refused) << "no measurement was due in 2 s";
}

INSTANTIATE_TEST_SUITE_P(Every, SensorConformance, ::testing::ValuesIn(OfKind(CLOTHMPC_KIND_SENSOR)),
                         [](const auto& info) { return TestName(info.param); });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SensorConformance);

}  // namespace
}  // namespace clothmpc::conformance
