// The local cloth frame, the TCP pose of the single arm and the rigid piece
// (paper Sec. III-A "Cloth model orientation", eq. 2_localoffset; docs/method.md §1.6, §1.7).
#ifndef CLOTHMPC_MESH_FRAMES_H_
#define CLOTHMPC_MESH_FRAMES_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace clothmpc::mesh {

/// The two grasped corners in world frame.
struct CornerPair {
  Eigen::Vector3d left_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d right_W = Eigen::Vector3d::Zero();
};

/// Interleaved 6-vector [xL, xR, yL, yR, zL, zR] (the order of u, y and the reference).
Eigen::Matrix<double, 6, 1> Interleave(const CornerPair& c);
CornerPair Deinterleave(const Eigen::Matrix<double, 6, 1>& v);

/// R_WL = [X_L Y_L Z_L]: X_L = unit(right - left), Y_L = unit(-X_y, X_x, 0) (horizontal),
/// Z_L = X_L x Y_L. Roll about X_L is not representable, as in the paper.
/// @throws RuntimeError when the corners coincide or the corner line is vertical.
Eigen::Matrix3d LocalFrame(const CornerPair& corners);

/// Applies R (3x3) to every node position and velocity of a 6N state: p <- R p, v <- R v.
void RotateState(Eigen::VectorXd& state, int num_nodes, const Eigen::Matrix3d& R);

/// Rotates an interleaved 6-vector per corner: [R a_L, R a_R].
Eigen::Matrix<double, 6, 1> RotateCorners(const Eigen::Matrix<double, 6, 1>& v,
                                          const Eigen::Matrix3d& R);

/// Desired TCP pose from the corners (eq. 2_localoffset): p = (left + right)/2 + R_WL (0,0,Δh),
/// R_WT = [Y_L X_L -Z_L]. Δh = tcp_offset_m (0.09 m in the paper).
Eigen::Isometry3d TcpFromCorners(const CornerPair& corners, double tcp_offset_m);

/// The rigid piece: corners from a TCP pose. With X_L = 2nd column, Z_L = -3rd column of
/// R_WT: mid = p - Δh Z_L, corners = mid -/+ (width/2) X_L.
CornerPair CornersFromTcp(const Eigen::Isometry3d& X_WT, double width_m, double tcp_offset_m);

}  // namespace clothmpc::mesh

#endif  // CLOTHMPC_MESH_FRAMES_H_
