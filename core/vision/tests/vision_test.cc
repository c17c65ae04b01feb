// Tests of core/vision: the reorder rule in all 8 orientations, the NaN fill, the calibration
// (the authors' axis rule against the project's TCP convention, exact recovery of T_WC, the
// averaging gate) and the chain end to end.
#include <cmath>
#include <limits>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/vision/vision.h"

namespace clothmpc::vision {
namespace {

using ::testing::HasSubstr;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Matrix3Xd PositionsOfState(const Eigen::VectorXd& x, int n) {
  Eigen::Matrix3Xd p(3, n);
  for (int k = 0; k < n; ++k) p.col(k) = mesh::NodePosition(x, n, k);
  return p;
}

Eigen::Matrix3Xd Apply(const Eigen::Matrix4d& T, const Eigen::Matrix3Xd& p) {
  return (T.block<3, 3>(0, 0) * p).colwise() + T.block<3, 1>(0, 3);
}

// The sensor's raw order (abi.h CAMERA_RAW): column-major over the image, node (a from the
// top, b from the left) at a + b n_rows. For a cloth seen from the front by a level camera,
// image row a is canonical row n_rows - 1 - a, image column b is canonical column b.
Eigen::Matrix3Xd ToImageColumnMajor(const Eigen::Matrix3Xd& canonical, const mesh::Grid& g) {
  Eigen::Matrix3Xd raw(3, g.num_nodes());
  for (int a = 0; a < g.n_rows; ++a) {
    for (int b = 0; b < g.n_cols; ++b) raw.col(a + b * g.n_rows) = canonical.col(g.node(g.n_rows - 1 - a, b));
  }
  return raw;
}

// A 4 x 5 (non-square, so that a swap of rows and columns shows) cloth hanging in front of the
// default camera, every node moved by a seeded offset of up to 5 mm so that no two orders
// agree by accident; camera frame, canonical order.
CanonicalMesh HangingClothInCamera(const mesh::Grid& g, unsigned seed) {
  const Eigen::VectorXd x = mesh::FlatMesh(g, 0.3, 0.24, Eigen::Vector3d(0.05, -0.4, 0.3), 0.1);
  Eigen::Matrix3Xd p_W = PositionsOfState(x, g.num_nodes());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> offset(-0.005, 0.005);
  for (int k = 0; k < g.num_nodes(); ++k) {
    for (int a = 0; a < 3; ++a) p_W(a, k) += offset(rng);
  }
  return {g, Apply(DefaultT_WC().inverse(), p_W)};
}

// ---------------------------------------------------------------------------------------------
// Reorder
// ---------------------------------------------------------------------------------------------

TEST(VisionReorder, AllEightOrientationsRecoverTheCanonicalOrder) {
  const mesh::Grid g{4, 5};
  const CanonicalMesh truth = HangingClothInCamera(g, 7);
  for (int code = 0; code < 8; ++code) {
    const bool transpose = code & 1, flip_c = code & 2, flip_r = code & 4;
    // Canonical matrix C(c, r) (fast c); flip, then optionally transpose, then flatten.
    const int F = transpose ? g.n_rows : g.n_cols, S = transpose ? g.n_cols : g.n_rows;
    Eigen::Matrix3Xd raw(3, g.num_nodes());
    for (int r = 0; r < g.n_rows; ++r) {
      for (int c = 0; c < g.n_cols; ++c) {
        const int cc = flip_c ? g.n_cols - 1 - c : c, rr = flip_r ? g.n_rows - 1 - r : r;
        const int k = transpose ? rr + cc * F : cc + rr * F;
        raw.col(k) = truth.p.col(g.node(r, c));
      }
    }
    const Reordered out = Reorder(raw, F, S);
    SCOPED_TRACE("transpose " + std::to_string(transpose) + " flip_c " +
                 std::to_string(flip_c) + " flip_r " + std::to_string(flip_r));
    EXPECT_EQ(out.mesh.grid, g);
    EXPECT_EQ(out.orientation.transposed, transpose);
    EXPECT_EQ(out.orientation.flipped_fast, flip_c);
    EXPECT_EQ(out.orientation.flipped_slow, flip_r);
    // A permutation: exact.
    EXPECT_EQ((out.mesh.p - truth.p).cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(VisionReorder, TheSensorsImageColumnMajorOrderIsTransposedAndFlipped) {
  const mesh::Grid g{5, 5};
  const CanonicalMesh truth = HangingClothInCamera(g, 3);
  const Reordered out = Reorder(ToImageColumnMajor(truth.p, g), g.n_rows, g.n_cols);
  EXPECT_TRUE(out.orientation.transposed);
  EXPECT_FALSE(out.orientation.flipped_fast);
  EXPECT_TRUE(out.orientation.flipped_slow);
  EXPECT_EQ((out.mesh.p - truth.p).cwiseAbs().maxCoeff(), 0.0);
}

TEST(VisionReorder, MissingCornersDoNotChangeTheDecision) {
  const mesh::Grid g{4, 4};
  const CanonicalMesh truth = HangingClothInCamera(g, 11);
  Eigen::Matrix3Xd raw = ToImageColumnMajor(truth.p, g);
  raw.col(0).setConstant(kNaN);                // top-left in the image
  raw.col(g.num_nodes() - 1).setConstant(kNaN);  // bottom-right
  const Reordered out = Reorder(raw, g.n_rows, g.n_cols);
  for (int k = 0; k < g.num_nodes(); ++k) {
    if (k == g.upper_left() || k == g.lower_right()) {
      EXPECT_TRUE(out.mesh.p.col(k).hasNaN()) << k;
    } else {
      EXPECT_EQ((out.mesh.p.col(k) - truth.p.col(k)).norm(), 0.0) << k;
    }
  }
}

TEST(VisionReorder, BadSizesArePinned) {
  EXPECT_THROW(Reorder(Eigen::Matrix3Xd::Zero(3, 15), 4, 4), InputError);
  try {
    Reorder(Eigen::Matrix3Xd::Zero(3, 15), 4, 4);
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "vision mesh has 15 nodes, expected 4x4");
  }
  Eigen::Matrix3Xd all_nan(3, 4);
  all_nan.setConstant(kNaN);
  EXPECT_THROW(Reorder(all_nan, 2, 2), InputError);
}

// ---------------------------------------------------------------------------------------------
// FillNaN
// ---------------------------------------------------------------------------------------------

TEST(VisionFillNaN, EachMissingCoordinateIsTheMeanOfItsNeighboursInCanonicalOrder) {
  const mesh::Grid g{4, 4};
  CanonicalMesh m{g, Eigen::Matrix3Xd(3, 16)};
  for (int k = 0; k < 16; ++k) m.p.col(k) = Eigen::Vector3d(k, 10.0 * k, k * k);
  const CanonicalMesh before = m;
  m.p.col(g.node(1, 1)).setConstant(kNaN);  // interior, all three missing
  m.p(2, g.node(0, 3)) = kNaN;              // corner, only z missing (the real camera's case)
  m.p.col(g.node(2, 1)).setConstant(kNaN);  // after (1,1) in canonical order
  int filled = -1;
  EXPECT_EQ(FillNaN(m, &filled), 0);
  EXPECT_EQ(filled, 3);
  const auto mean = [&](const CanonicalMesh& from, std::initializer_list<int> ks) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (int k : ks) s += from.p.col(k);
    return Eigen::Vector3d(s / ks.size());
  };
  // (1,1) comes first (k = 5): (0,1), (1,0), (1,2) are finite, (2,1) is not yet.
  EXPECT_LT((m.p.col(g.node(1, 1)) - mean(before, {g.node(0, 1), g.node(1, 0), g.node(1, 2)})).norm(), 1e-12);
  // (2,1) (k = 9) sees (1,1) as filled in this pass: four neighbours.
  CanonicalMesh partly = before;
  partly.p.col(g.node(1, 1)) = m.p.col(g.node(1, 1));
  EXPECT_LT((m.p.col(g.node(2, 1)) -
             mean(partly, {g.node(1, 1), g.node(3, 1), g.node(2, 0), g.node(2, 2)})).norm(), 1e-12);
  // (0,3): its x and y are kept, z is the mean of the neighbours' z.
  EXPECT_EQ(m.p(0, g.node(0, 3)), before.p(0, g.node(0, 3)));
  EXPECT_EQ(m.p(1, g.node(0, 3)), before.p(1, g.node(0, 3)));
  EXPECT_NEAR(m.p(2, g.node(0, 3)), 0.5 * (before.p(2, g.node(0, 2)) + before.p(2, g.node(1, 3))), 1e-12);
}

TEST(VisionFillNaN, RepeatsThePassAndLeavesNaNOnlyWithoutAnyFiniteValue) {
  const mesh::Grid g{3, 3};
  CanonicalMesh m{g, Eigen::Matrix3Xd::Ones(3, 9)};
  // (0,0) has no finite neighbour in the first pass; (0,1) and (1,0) are filled in it, so the
  // second pass fills (0,0).
  for (int k : {g.node(0, 0), g.node(0, 1), g.node(1, 0)}) m.p.col(k).setConstant(kNaN);
  int filled = -1;
  EXPECT_EQ(FillNaN(m, &filled), 0);
  EXPECT_EQ(filled, 3);
  EXPECT_TRUE(m.p.isApproxToConstant(1.0));
  // z missing everywhere: nothing to fill from; every node is left NaN (the sample unusable).
  CanonicalMesh flat{g, Eigen::Matrix3Xd::Ones(3, 9)};
  flat.p.row(2).setConstant(kNaN);
  EXPECT_EQ(FillNaN(flat, &filled), 9);
  EXPECT_EQ(filled, 0);
  EXPECT_TRUE(flat.p.col(4).hasNaN());
}

// ---------------------------------------------------------------------------------------------
// Calibration
// ---------------------------------------------------------------------------------------------

struct Scene {
  mesh::Grid grid{7, 7};
  Eigen::Matrix4d T_WC;
  Eigen::Isometry3d X_WE;
  Eigen::Matrix3Xd p_W;
};

// A flat vertical cloth hanging from a TCP that follows the project's convention
// (TcpFromCorners, Δh 0.09 m), corner line at a yaw of 0.35 rad; camera pose given.
Scene MakeScene(const Eigen::Matrix4d& T_WC) {
  Scene s;
  s.T_WC = T_WC;
  const double yaw = 0.35, w = 0.3;
  const Eigen::Vector3d dir(std::cos(yaw), std::sin(yaw), 0);
  const Eigen::Vector3d lower_left(-0.1, -0.45, 0.1);
  const Eigen::VectorXd x =
      mesh::InitialStateFromLowerCorners(s.grid, lower_left, lower_left + w * dir);
  const int n = s.grid.num_nodes();
  s.p_W = PositionsOfState(x, n);
  mesh::CornerPair upper;
  upper.left_W = s.p_W.col(s.grid.upper_left());
  upper.right_W = s.p_W.col(s.grid.upper_right());
  s.X_WE = mesh::TcpFromCorners(upper, 0.09);
  return s;
}

// The default camera turned about world z (still level) and moved.
Eigen::Matrix4d LevelCamera() {
  Eigen::Matrix4d T = DefaultT_WC();
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.block<3, 3>(0, 0) = Rz * T.block<3, 3>(0, 0);
  T.block<3, 1>(0, 3) << 0.3, -1.5, 0.35;
  return T;
}

// The same camera pitched down 0.3 rad and rolled 0.1 rad (camera y is no longer world -z).
Eigen::Matrix4d TiltedCamera() {
  Eigen::Matrix4d T = LevelCamera();
  const Eigen::Matrix3d R_CC = (Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
  T.block<3, 3>(0, 0) = T.block<3, 3>(0, 0) * R_CC;
  T.block<3, 1>(0, 3) << 0.3, -1.5, 0.8;
  return T;
}

TEST(VisionCalibration, TheAuthorsAxisRuleIsTheProjectsTcpFrameForAFlatVerticalCloth) {
  const Scene s = MakeScene(LevelCamera());
  const CanonicalMesh m{s.grid, Apply(s.T_WC.inverse(), s.p_W)};
  const Eigen::Matrix4d T_CE = TcpFromMeshInCamera(m);
  const Eigen::Matrix4d T_WE = s.T_WC * T_CE;
  // Rotation and origin equal TcpFromCorners' (R_WT = [Y_L X_L -Z_L]).
  EXPECT_LT((T_WE.block<3, 3>(0, 0) - s.X_WE.linear()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((T_WE.block<3, 1>(0, 3) - s.X_WE.translation()).norm(), 1e-12);
  // For corners along world +x that rotation has rows (0,1,0), (1,0,0), (0,0,-1).
  Eigen::Matrix3d expected;
  expected << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  mesh::CornerPair along_x;
  along_x.left_W = {0, 0, 0};
  along_x.right_W = {0.3, 0, 0};
  EXPECT_LT((mesh::TcpFromCorners(along_x, 0.09).linear() - expected).cwiseAbs().maxCoeff(),
            1e-15);
}

TEST(VisionCalibration, RecoversALevelCameraExactlyWithTheAuthorsOffset) {
  const Scene s = MakeScene(LevelCamera());
  const CanonicalMesh m{s.grid, Apply(s.T_WC.inverse(), s.p_W)};
  for (bool ortho : {false, true}) {
    CalibrationOptions o;
    o.orthonormalise = ortho;
    CameraCalibration cal(o);
    EXPECT_EQ(cal.AddSample(TcpFromMeshInCamera(m), s.X_WE), CalibrationOutcome::kFirst);
    EXPECT_EQ(cal.AddSample(TcpFromMeshInCamera(m), s.X_WE), CalibrationOutcome::kAveraged);
    EXPECT_LT((cal.T_WC() - s.T_WC).cwiseAbs().maxCoeff(), 1e-9) << ortho;
  }
}

TEST(VisionCalibration, ATiltedCameraNeedsTheClothAxisOffset) {
  const Scene s = MakeScene(TiltedCamera());
  const CanonicalMesh m{s.grid, Apply(s.T_WC.inverse(), s.p_W)};
  TcpFromMeshOptions cloth_axis;
  cloth_axis.offset_axis = OffsetAxis::kClothZ;
  CameraCalibration exact;
  exact.AddSample(TcpFromMeshInCamera(m, cloth_axis), s.X_WE);
  EXPECT_LT((exact.T_WC() - s.T_WC).cwiseAbs().maxCoeff(), 1e-9);
  // The authors' shift along camera y errs by 0.09 m x |y_C + z_W| in the camera position:
  // here 0.09 * 2 sin(acos(cos 0.3 cos 0.1)/2) ≈ 28 mm.
  CameraCalibration authors;
  authors.AddSample(TcpFromMeshInCamera(m), s.X_WE);
  const double err = (authors.T_WC().block<3, 1>(0, 3) - s.T_WC.block<3, 1>(0, 3)).norm();
  const Eigen::Vector3d y_C_in_W = s.T_WC.block<3, 1>(0, 1);
  EXPECT_NEAR(err, 0.09 * (y_C_in_W + Eigen::Vector3d::UnitZ()).norm(), 1e-9);
  EXPECT_GT(err, 0.02);
}

TEST(VisionCalibration, TheGateRejectsAnOutlierAndKeepsTheMean) {
  const Scene s = MakeScene(LevelCamera());
  const CanonicalMesh m{s.grid, Apply(s.T_WC.inverse(), s.p_W)};
  const Eigen::Matrix4d T0 = TcpFromMeshInCamera(m);
  CameraCalibration cal;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.002);
  Eigen::Matrix4d sum = Eigen::Matrix4d::Zero();
  for (int i = 0; i < 6; ++i) {
    Eigen::Matrix4d T = T0;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) T(r, c) += noise(rng);
    }
    sum += T;
    EXPECT_NE(cal.AddSample(T, s.X_WE), CalibrationOutcome::kRejectedGate);
  }
  const Eigen::Matrix4d mean = cal.mean_T_CE();
  EXPECT_LT((mean - sum / 6).cwiseAbs().maxCoeff(), 1e-15);
  // An outlier: the cloth seen 0.35 m off along camera x (a wrong segmentation). Its score is
  // 0.35/12 ≈ 0.029 > 0.025 (plus the noise-free vs noisy entries).
  Eigen::Matrix4d outlier = T0;
  outlier(0, 3) += 0.35;
  EXPECT_EQ(cal.AddSample(outlier, s.X_WE), CalibrationOutcome::kRejectedGate);
  EXPECT_GT(cal.last_score(), 0.025);
  EXPECT_EQ(cal.num_accepted(), 6);
  EXPECT_EQ(cal.num_rejected(), 1);
  EXPECT_EQ((cal.mean_T_CE() - mean).cwiseAbs().maxCoeff(), 0.0);
  // The score is the authors' formula.
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity(), B = A;
  B(0, 1) = 0.12;
  B(2, 3) = -0.06;
  EXPECT_DOUBLE_EQ(CameraCalibration::GateScore(A, B), 0.18 / 12);
}

TEST(VisionCalibration, NoSampleIsARuntimeError) {
  CameraCalibration cal;
  EXPECT_FALSE(cal.has_estimate());
  EXPECT_THROW(cal.T_WC(), RuntimeError);
}

// ---------------------------------------------------------------------------------------------
// The chain
// ---------------------------------------------------------------------------------------------

TEST(VisionChainTest, EndToEndReorderFillBaseChangeAndVelocity) {
  const mesh::Grid g{5, 5};
  const int n = g.num_nodes();
  const Eigen::Matrix4d T_WC = TiltedCamera();
  const Eigen::VectorXd x0 =
      mesh::InitialStateFromLowerCorners(g, Eigen::Vector3d(-0.15, -0.4, 0.1),
                                         Eigen::Vector3d(0.15, -0.4, 0.1));
  const Eigen::Matrix3Xd p0_W = PositionsOfState(x0, n);
  Eigen::Matrix3Xd p1_W = p0_W;
  for (int k = 0; k < n; ++k) p1_W.col(k) += Eigen::Vector3d(0.01, -0.02 * k / n, 0.003);

  VisionChainOptions o;
  o.T_WC = DefaultT_WC();
  VisionChain chain(o);
  chain.SetCameraPose(T_WC);
  // Raw measurement buffers: column-major over the image, camera frame, one NaN node.
  const auto raw_of = [&](const Eigen::Matrix3Xd& p_W) {
    // The tilted camera still sees the cloth upright and from the front.
    return ToImageColumnMajor(Apply(T_WC.inverse(), p_W), g);
  };
  Eigen::Matrix3Xd raw0 = raw_of(p0_W), raw1 = raw_of(p1_W);
  raw1.col(7).setConstant(kNaN);  // image row 2, column 1 -> canonical (2, 1), interior
  std::vector<double> buf(3 * n);
  clothmpc_measurement m{};
  m.struct_size = sizeof(m);
  m.n_rows = g.n_rows;
  m.n_cols = g.n_cols;
  m.frame = CLOTHMPC_FRAME_CAMERA_RAW;
  m.positions = buf.data();
  m.capacity_nodes = n;
  const auto load = [&](const Eigen::Matrix3Xd& raw, double tc) {
    for (int k = 0; k < n; ++k) {
      for (int a = 0; a < 3; ++a) buf[a * n + k] = raw(a, k);
    }
    m.capture_time_s = tc;
    m.delivery_time_s = tc + 0.1;
  };
  load(raw0, 1.0);
  const VisionSample s0 = chain.Process(m);
  ASSERT_TRUE(s0.usable) << s0.reason;
  EXPECT_FALSE(s0.has_velocity);
  EXPECT_EQ(s0.grid, g);
  EXPECT_DOUBLE_EQ(s0.capture_time_s, 1.0);
  EXPECT_DOUBLE_EQ(s0.delivery_time_s, 1.1);
  for (int k = 0; k < n; ++k) {
    EXPECT_LT((mesh::NodePosition(s0.state, n, k) - p0_W.col(k)).norm(), 1e-12) << k;
    EXPECT_EQ(mesh::NodeVelocity(s0.state, n, k).norm(), 0.0);
  }
  load(raw1, 1.1);
  const VisionSample s1 = chain.Process(m);
  ASSERT_TRUE(s1.usable) << s1.reason;
  EXPECT_TRUE(s1.has_velocity);
  EXPECT_EQ(s1.filled_nodes, 1);
  const int filled = g.node(2, 1);
  for (int k = 0; k < n; ++k) {
    if (k == filled) continue;
    EXPECT_LT((mesh::NodePosition(s1.state, n, k) - p1_W.col(k)).norm(), 1e-12) << k;
    const Eigen::Vector3d v = (p1_W.col(k) - p0_W.col(k)) / 0.1;
    EXPECT_LT((mesh::NodeVelocity(s1.state, n, k) - v).norm(), 1e-9) << k;
  }
  // The filled node is the mean of its 4 neighbours (the cloth is flat and evenly spaced, so
  // that is its true position up to the 1e-3-level non-uniform shift above).
  EXPECT_LT((mesh::NodePosition(s1.state, n, filled) - p1_W.col(filled)).norm(), 1e-3);

  // Written out for the observer: world frame with velocities.
  std::vector<double> pos(3 * n), vel(3 * n);
  clothmpc_measurement out{};
  out.struct_size = sizeof(out);
  out.positions = pos.data();
  out.velocities = vel.data();
  out.capacity_nodes = n;
  VisionChain::Write(s1, out);
  EXPECT_EQ(out.frame, CLOTHMPC_FRAME_WORLD);
  EXPECT_EQ(out.has_velocity, 1);
  EXPECT_DOUBLE_EQ(out.capture_time_s, 1.1);
  EXPECT_DOUBLE_EQ(pos[n + 3], s1.state[n + 3]);
  EXPECT_DOUBLE_EQ(vel[2 * n + 4], s1.state[5 * n + 4]);

  // Unusable samples, each with its reason; they do not disturb the history.
  load(raw1, 1.1);
  VisionSample bad = chain.Process(m);
  EXPECT_FALSE(bad.usable);
  EXPECT_THAT(bad.reason, HasSubstr("is not after the previous sample's 1.1 s"));
  // A corner whose neighbours are missing too is filled in the second pass of the fill.
  Eigen::Matrix3Xd holes = raw1;
  for (int k : {0, 1, 5}) holes.col(k).setConstant(kNaN);  // image top-left (0,0) and around it
  load(holes, 1.2);
  const VisionSample refilled = chain.Process(m);
  EXPECT_TRUE(refilled.usable) << refilled.reason;
  EXPECT_EQ(refilled.filled_nodes, 4);  // these three and the interior node of raw1
  EXPECT_TRUE(refilled.state.allFinite());
  // No depth anywhere: nothing to fill from.
  Eigen::Matrix3Xd no_depth = raw1;
  no_depth.row(2).setConstant(kNaN);
  load(no_depth, 1.3);
  bad = chain.Process(m);
  EXPECT_FALSE(bad.usable);
  EXPECT_FALSE(bad.reason.empty());
  m.n_rows = m.n_cols = 0;
  bad = chain.Process(m);
  EXPECT_FALSE(bad.usable);
  EXPECT_THAT(bad.reason, HasSubstr("size 0x0"));
  m.n_rows = m.n_cols = 5;
  m.frame = CLOTHMPC_FRAME_WORLD;
  EXPECT_THROW(chain.Process(m), InputError);
}

TEST(VisionChainTest, CalibrationPhaseThenMeasurementsInWorld) {
  const Scene s = MakeScene(LevelCamera());
  VisionChain chain;  // starts from the authors' default T_RC
  const Eigen::Matrix3Xd raw = ToImageColumnMajor(Apply(s.T_WC.inverse(), s.p_W), s.grid);
  for (int i = 0; i < 3; ++i) {
    const CalibrationStep step =
        chain.Calibrate(raw, s.grid.n_rows, s.grid.n_cols, CLOTHMPC_FRAME_CAMERA_RAW, s.X_WE);
    ASSERT_TRUE(step.usable) << step.reason;
    EXPECT_EQ(step.outcome, i == 0 ? CalibrationOutcome::kFirst : CalibrationOutcome::kAveraged);
  }
  chain.FinishCalibration();
  EXPECT_LT((chain.camera_pose() - s.T_WC).cwiseAbs().maxCoeff(), 1e-9);
  const VisionSample v =
      chain.Process(raw, s.grid.n_rows, s.grid.n_cols, CLOTHMPC_FRAME_CAMERA_RAW, 2.0, 2.1);
  ASSERT_TRUE(v.usable);
  for (int k = 0; k < s.grid.num_nodes(); ++k) {
    EXPECT_LT((mesh::NodePosition(v.state, s.grid.num_nodes(), k) - s.p_W.col(k)).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace clothmpc::vision
