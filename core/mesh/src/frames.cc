#include "clothmpc/mesh/frames.h"

#include "clothmpc/common/error.h"

namespace clothmpc::mesh {

Eigen::Matrix<double, 6, 1> Interleave(const CornerPair& c) {
  Eigen::Matrix<double, 6, 1> v;
  v << c.left_W.x(), c.right_W.x(), c.left_W.y(), c.right_W.y(), c.left_W.z(), c.right_W.z();
  return v;
}

CornerPair Deinterleave(const Eigen::Matrix<double, 6, 1>& v) {
  CornerPair c;
  c.left_W = {v[0], v[2], v[4]};
  c.right_W = {v[1], v[3], v[5]};
  return c;
}

Eigen::Matrix3d LocalFrame(const CornerPair& corners) {
  const Eigen::Vector3d d = corners.right_W - corners.left_W;
  const double horizontal = std::hypot(d.x(), d.y());
  if (!(d.norm() > 1e-9) || !(horizontal > 1e-9)) {
    throw RuntimeError("local cloth frame undefined: the grasped corners coincide or are "
                       "vertically aligned");
  }
  const Eigen::Vector3d X = d.normalized();
  const Eigen::Vector3d Y = Eigen::Vector3d(-X.y(), X.x(), 0.0).normalized();
  const Eigen::Vector3d Z = X.cross(Y).normalized();
  Eigen::Matrix3d R;
  R.col(0) = X;
  R.col(1) = Y;
  R.col(2) = Z;
  return R;
}

void RotateState(Eigen::VectorXd& state, int n, const Eigen::Matrix3d& R) {
  for (int half = 0; half < 2; ++half) {
    double* base = state.data() + 3 * n * half;
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d v(base[k], base[n + k], base[2 * n + k]);
      const Eigen::Vector3d w = R * v;
      base[k] = w.x();
      base[n + k] = w.y();
      base[2 * n + k] = w.z();
    }
  }
}

Eigen::Matrix<double, 6, 1> RotateCorners(const Eigen::Matrix<double, 6, 1>& v,
                                          const Eigen::Matrix3d& R) {
  CornerPair c = Deinterleave(v);
  c.left_W = R * c.left_W;
  c.right_W = R * c.right_W;
  return Interleave(c);
}

Eigen::Isometry3d TcpFromCorners(const CornerPair& corners, double tcp_offset_m) {
  const Eigen::Matrix3d R_WL = LocalFrame(corners);
  Eigen::Matrix3d R_WT;
  R_WT.col(0) = R_WL.col(1);
  R_WT.col(1) = R_WL.col(0);
  R_WT.col(2) = -R_WL.col(2);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_WT;
  X.translation() =
      0.5 * (corners.left_W + corners.right_W) + R_WL * Eigen::Vector3d(0, 0, tcp_offset_m);
  return X;
}

CornerPair CornersFromTcp(const Eigen::Isometry3d& X_WT, double width_m, double tcp_offset_m) {
  const Eigen::Vector3d X_L = X_WT.linear().col(1);
  const Eigen::Vector3d Z_L = -X_WT.linear().col(2);
  const Eigen::Vector3d mid = X_WT.translation() - tcp_offset_m * Z_L;
  CornerPair c;
  c.left_W = mid - 0.5 * width_m * X_L;
  c.right_W = mid + 0.5 * width_m * X_L;
  return c;
}

}  // namespace clothmpc::mesh
