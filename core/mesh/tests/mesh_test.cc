#include <gtest/gtest.h>

#include <cmath>

#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"

namespace clothmpc::mesh {
namespace {

TEST(Mesh, InitialStateHasLowerCornersOnReference) {
  const Grid g{4, 4};
  const Eigen::Vector3d L(-0.15, -0.4, -0.05), R(0.15, -0.4, -0.05);
  const Eigen::VectorXd x = InitialStateFromLowerCorners(g, L, R);
  EXPECT_LT((NodePosition(x, 16, g.lower_left()) - L).norm(), 1e-15);
  EXPECT_LT((NodePosition(x, 16, g.lower_right()) - R).norm(), 1e-15);
  // Upper corners 0.30 m above, the cloth is vertical.
  EXPECT_NEAR(NodePosition(x, 16, g.upper_left()).z(), 0.25, 1e-15);
  EXPECT_EQ(x.tail(48).norm(), 0.0);
}

TEST(Mesh, SubMeshMapMatchesTakeReducedMesh) {
  // docs/method.md §1.5: small node i -> (i mod nS) p + floor(i / nS) p nL.
  for (auto [nl, ns] : {std::pair{10, 4}, {13, 7}, {13, 4}, {7, 4}, {4, 4}}) {
    const std::vector<int> nodes = SubMeshNodes({nl, nl}, {ns, ns});
    const int p = (nl - 1) / (ns - 1);
    for (int i = 0; i < ns * ns; ++i) EXPECT_EQ(nodes[i], (i % ns) * p + (i / ns) * p * nl);
  }
}

TEST(Mesh, NonNestedSizesArePinned) {
  try {
    SubMeshNodes({10, 10}, {7, 7});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "mesh sizes 10 -> 7 are not nested: (10-1) is not a multiple of (7-1).");
  }
}

TEST(Mesh, ResampleEqualsReduceWhenNestedAndIsBilinear) {
  const Grid big{7, 7}, small{4, 4};
  Eigen::VectorXd x = FlatMesh(big, 0.3, 0.3, {0.1, -0.4, 0.2}, 0.3);
  x.tail(3 * 49).setRandom();
  EXPECT_LT((ResampleState(x, big, small) - ReduceState(x, big, small)).norm(), 1e-12);
  // A flat mesh resampled to a non-nested size is still the flat mesh of that size.
  const Eigen::VectorXd flat = FlatMesh({8, 8}, 0.3, 0.3, {0, 0, 0}, 0.0);
  EXPECT_LT((ResampleState(flat, {8, 8}, {4, 4}) - FlatMesh({4, 4}, 0.3, 0.3, {0, 0, 0}, 0.0))
                .norm(),
            1e-12);
}

TEST(Frames, LocalFrameIsRightHandedAndHorizontalY) {
  CornerPair c;
  c.left_W = {0.0, 0.0, 0.0};
  c.right_W = {0.2, 0.2, 0.05};
  const Eigen::Matrix3d R = LocalFrame(c);
  EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_NEAR(R(2, 1), 0.0, 1e-15);
  EXPECT_GT(R(2, 2), 0.0);  // Z_L points up
}

TEST(Frames, TcpRoundTripThroughTheRigidPiece) {
  CornerPair c;
  c.left_W = {-0.15, -0.4, 0.25};
  c.right_W = {0.15, -0.35, 0.27};
  const double width = (c.right_W - c.left_W).norm();
  const Eigen::Isometry3d X = TcpFromCorners(c, 0.09);
  // TCP z axis points down into the cloth for a level corner line.
  EXPECT_LT(X.linear()(2, 2), -0.9);
  const CornerPair back = CornersFromTcp(X, width, 0.09);
  EXPECT_LT((back.left_W - c.left_W).norm(), 1e-12);
  EXPECT_LT((back.right_W - c.right_W).norm(), 1e-12);
}

TEST(Frames, VerticalCornerLineIsAnError) {
  CornerPair c;
  c.right_W = {0, 0, 0.3};
  EXPECT_THROW(LocalFrame(c), RuntimeError);
}

}  // namespace
}  // namespace clothmpc::mesh
