// Shared helpers of the robot/wam_sim tests: the project's trajectories as desired TCP poses.
#ifndef CLOTHMPC_WAM_SIM_TESTS_WAM_TEST_UTIL_H_
#define CLOTHMPC_WAM_SIM_TESTS_WAM_TEST_UTIL_H_

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/reference/trajectory.h"

namespace clothmpc::wam::testing {

constexpr double kTcpOffset = 0.09;  // the paper's rigid piece
constexpr double kTs = 0.02;         // the paper's control period

inline reference::Trajectory Numbered(int k) {
  return reference::ResolveNumbered(k, "project", CLOTHMPC_SOURCE_DIR, "");
}

inline reference::Trajectory ErrorAnalysis() {
  return reference::LoadTrajectoryFile(std::string(CLOTHMPC_WAM_SIM_TEST_DATA) +
                                       "/error_analysis.json");
}

inline mesh::CornerPair Lower(const reference::Row& r) { return mesh::Deinterleave(r); }

/// The upper corners of the closed-loop start, exactly as the host places the cloth: the flat
/// vertical square of mesh::InitialStateFromLowerCorners on the first reference row.
inline mesh::CornerPair InitialUpperCorners(const reference::Row& first) {
  const mesh::Grid grid{4, 4};
  const mesh::CornerPair low = Lower(first);
  const Eigen::VectorXd x = mesh::InitialStateFromLowerCorners(grid, low.left_W, low.right_W);
  const int n = grid.num_nodes();
  mesh::CornerPair up;
  up.left_W = mesh::NodePosition(x, n, n - grid.n_cols);
  up.right_W = mesh::NodePosition(x, n, n - 1);
  return up;
}

/// The desired TCP of a rigid cloth whose lower corners follow row r (the paper's "fixed
/// offset" comparison, Sec. V-F): upper corners one width above the lower ones.
inline Eigen::Isometry3d RigidTcp(const reference::Row& r) {
  const mesh::CornerPair low = Lower(r);
  const double width = (low.right_W - low.left_W).norm();
  mesh::CornerPair up = low;
  up.left_W.z() += width;
  up.right_W.z() += width;
  return mesh::TcpFromCorners(up, kTcpOffset);
}

}  // namespace clothmpc::wam::testing

#endif  // CLOTHMPC_WAM_SIM_TESTS_WAM_TEST_UTIL_H_
