// The authors' calibration node (docs/method.md §2.5; paper eq. 4_tcw_tew_tec).
#include <cmath>
#include <string>

#include <Eigen/SVD>

#include "clothmpc/common/error.h"
#include "clothmpc/vision/vision.h"

namespace clothmpc::vision {

Eigen::Matrix4d TcpFromMeshInCamera(const CanonicalMesh& mesh_C,
                                    const TcpFromMeshOptions& options) {
  const mesh::Grid& g = mesh_C.grid;
  mesh::CheckGrid(g);
  if (mesh_C.p.cols() != g.num_nodes()) {
    throw InputError("TcpFromMeshInCamera: " + std::to_string(mesh_C.p.cols()) +
                     " nodes for a " + std::to_string(g.n_rows) + "x" + std::to_string(g.n_cols) +
                     " mesh");
  }
  const Eigen::Vector3d top_left = mesh_C.p.col(g.upper_left());
  const Eigen::Vector3d top_right = mesh_C.p.col(g.upper_right());
  const Eigen::Vector3d bottom_left = mesh_C.p.col(g.lower_left());
  if (!top_left.allFinite() || !top_right.allFinite() || !bottom_left.allFinite()) {
    throw InputError("TcpFromMeshInCamera: a corner of the mesh is not finite");
  }
  const Eigen::Vector3d across = top_right - top_left, down = bottom_left - top_left;
  if (!(across.norm() > 1e-9) || !(down.norm() > 1e-9)) {
    throw InputError("TcpFromMeshInCamera: the mesh's top edge or left edge has zero length");
  }
  const Eigen::Vector3d y_E = across.normalized();
  const Eigen::Vector3d z_E = down.normalized();
  const Eigen::Vector3d x_E = y_E.cross(z_E);  // not re-normalised: the authors' rule
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (int c = 0; c < g.n_cols; ++c) {
    const Eigen::Vector3d p = mesh_C.p.col(g.node(g.n_rows - 1, c));
    if (!p.allFinite()) throw InputError("TcpFromMeshInCamera: a top-row node is not finite");
    origin += p;
  }
  origin /= g.n_cols;
  const Eigen::Vector3d up_shift =
      options.offset_axis == OffsetAxis::kCameraY ? Eigen::Vector3d::UnitY() : z_E;
  origin -= options.tcp_offset_m * up_shift;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 1>(0, 0) = x_E;
  T.block<3, 1>(0, 1) = y_E;
  T.block<3, 1>(0, 2) = z_E;
  T.block<3, 1>(0, 3) = origin;
  return options.orthonormalise ? Orthonormalised(T) : T;
}

Eigen::Matrix4d Orthonormalised(const Eigen::Matrix4d& T) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(T.block<3, 3>(0, 0),
                                        Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  if ((U * svd.matrixV().transpose()).determinant() < 0) U.col(2) *= -1.0;
  Eigen::Matrix4d out = T;
  out.block<3, 3>(0, 0) = U * svd.matrixV().transpose();
  out.row(3) << 0, 0, 0, 1;
  return out;
}

CameraCalibration::CameraCalibration(const CalibrationOptions& options) : options_(options) {}

double CameraCalibration::GateScore(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  // The bottom rows are (0 0 0 1) in both, so only 12 entries can differ: hence /12.
  return (A - B).cwiseAbs().sum() / 12.0;
}

CalibrationOutcome CameraCalibration::AddSample(const Eigen::Matrix4d& T_CE,
                                                const Eigen::Isometry3d& X_WE) {
  if (accepted_ == 0) {
    mean_T_CE_ = T_CE;
    accepted_ = 1;
    last_score_ = 0.0;
    X_WE_first_ = X_WE_last_ = X_WE;
    return CalibrationOutcome::kFirst;
  }
  last_score_ = GateScore(mean_T_CE_, T_CE);
  if (!(last_score_ < options_.gate)) {
    ++rejected_;
    return CalibrationOutcome::kRejectedGate;
  }
  mean_T_CE_ = (mean_T_CE_ * accepted_ + T_CE) / (accepted_ + 1);
  ++accepted_;
  X_WE_last_ = X_WE;
  max_tcp_motion_m_ =
      std::max(max_tcp_motion_m_, (X_WE.translation() - X_WE_first_.translation()).norm());
  return CalibrationOutcome::kAveraged;
}

Eigen::Matrix4d CameraCalibration::T_WC() const {
  if (accepted_ == 0) throw RuntimeError("camera calibration: no sample was accepted");
  const Eigen::Matrix4d T_CE = options_.orthonormalise ? Orthonormalised(mean_T_CE_) : mean_T_CE_;
  return X_WE_last_.matrix() * T_CE.inverse();
}

Eigen::Matrix4d DefaultT_WC() {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  T.block<3, 1>(0, 3) << 0.1, -1.4, 0.2;
  return T;
}

}  // namespace clothmpc::vision
