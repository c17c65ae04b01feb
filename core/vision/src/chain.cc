// The host side of a camera (update_som, docs/method.md §2.5): reorder, fill, change of base,
// finite-difference velocities; and the calibration phase.
#include <cstdio>
#include <string>

#include "clothmpc/common/error.h"
#include "clothmpc/vision/vision.h"

namespace clothmpc::vision {
namespace {

std::string Seconds(double t) {
  char b[48];
  std::snprintf(b, sizeof(b), "%.6g s", t);
  return b;
}

void CheckFrame(int frame) {
  if (frame != CLOTHMPC_FRAME_CAMERA_RAW && frame != CLOTHMPC_FRAME_CAMERA) {
    throw InputError("vision chain: measurement frame " + std::to_string(frame) +
                     "; expected CLOTHMPC_FRAME_CAMERA_RAW (2) or CLOTHMPC_FRAME_CAMERA (1)");
  }
}

}  // namespace

Eigen::Matrix3Xd PositionsOf(const clothmpc_measurement& m) {
  const long n = static_cast<long>(m.n_rows) * m.n_cols;
  if (n < 0) throw InputError("measurement size " + std::to_string(m.n_rows) + "x" +
                              std::to_string(m.n_cols) + " is negative");
  if (n > 0 && m.positions == nullptr) throw InputError("measurement has no position buffer");
  Eigen::Matrix3Xd p(3, n);
  for (long k = 0; k < n; ++k) {
    p(0, k) = m.positions[k];
    p(1, k) = m.positions[n + k];
    p(2, k) = m.positions[2 * n + k];
  }
  return p;
}

VisionChain::VisionChain(const VisionChainOptions& options)
    : options_(options), T_WC_(options.T_WC), calibration_(options.calibration) {}

void VisionChain::SetCameraPose(const Eigen::Matrix4d& T_WC) {
  T_WC_ = T_WC;
  have_previous_ = false;
}

std::string VisionChain::Prepare(const Eigen::Matrix3Xd& p_C, int n_rows, int n_cols, int frame,
                                 Reordered& out, int& filled) const {
  CheckFrame(frame);
  if (n_rows <= 0 || n_cols <= 0) {
    return "size " + std::to_string(n_rows) + "x" + std::to_string(n_cols) + " (no cloth seen)";
  }
  if (p_C.cols() != static_cast<Eigen::Index>(n_rows) * n_cols) {
    throw InputError("vision chain: " + std::to_string(p_C.cols()) + " nodes for a " +
                     std::to_string(n_rows) + "x" + std::to_string(n_cols) + " measurement");
  }
  if (n_rows < 2 || n_cols < 2) {
    return "size " + std::to_string(n_rows) + "x" + std::to_string(n_cols) +
           " is too small (at least 2x2)";
  }
  if (frame == CLOTHMPC_FRAME_CAMERA_RAW) {
    try {
      // Raw order: column-major over an n_rows x n_cols matrix (abi.h, CAMERA_RAW).
      out = Reorder(p_C, n_rows, n_cols);
    } catch (const InputError& e) {
      return e.what();
    }
  } else {
    out = Reordered{};
    out.mesh.grid = {n_rows, n_cols};
    out.mesh.p = p_C;
  }
  const int left = FillNaN(out.mesh, &filled);
  if (left > 0) {
    return std::to_string(left) + " of " + std::to_string(out.mesh.grid.num_nodes()) +
           " nodes are NaN after the fill (no valid 4-neighbour)";
  }
  return "";
}

VisionSample VisionChain::Process(const clothmpc_measurement& raw) {
  return Process(PositionsOf(raw), raw.n_rows, raw.n_cols, raw.frame, raw.capture_time_s,
                 raw.delivery_time_s);
}

VisionSample VisionChain::Process(const Eigen::Matrix3Xd& p_C, int n_rows, int n_cols, int frame,
                                  double capture_time_s, double delivery_time_s) {
  VisionSample s;
  s.capture_time_s = capture_time_s;
  s.delivery_time_s = delivery_time_s;
  Reordered r;
  s.reason = Prepare(p_C, n_rows, n_cols, frame, r, s.filled_nodes);
  if (!s.reason.empty()) return s;
  if (have_previous_ && !(capture_time_s > previous_time_s_)) {
    s.reason = "capture time " + Seconds(capture_time_s) + " is not after the previous sample's " +
               Seconds(previous_time_s_);
    return s;
  }
  s.orientation = r.orientation;
  s.grid = r.mesh.grid;
  const int n = s.grid.num_nodes();
  // p_W = T_WC p_C (paper eq. 4_tcw_tew_tec; the rotation block may be non-orthonormal when
  // the calibration is not orthonormalised, so the matrix is applied as it is).
  const Eigen::Matrix3Xd p_W =
      (T_WC_.block<3, 3>(0, 0) * r.mesh.p).colwise() + T_WC_.block<3, 1>(0, 3);
  s.state.setZero(6 * n);
  for (int k = 0; k < n; ++k) {
    for (int a = 0; a < 3; ++a) s.state[a * n + k] = p_W(a, k);
  }
  if (have_previous_ && previous_grid_ == s.grid) {
    const double dt = capture_time_s - previous_time_s_;
    for (int k = 0; k < n; ++k) {
      for (int a = 0; a < 3; ++a) {
        s.state[(3 + a) * n + k] = (p_W(a, k) - previous_p_W_(a, k)) / dt;
      }
    }
    s.has_velocity = true;
  }
  have_previous_ = true;
  previous_time_s_ = capture_time_s;
  previous_grid_ = s.grid;
  previous_p_W_ = p_W;
  s.usable = true;
  return s;
}

CalibrationStep VisionChain::Calibrate(const clothmpc_measurement& raw,
                                       const Eigen::Isometry3d& X_WE) {
  return Calibrate(PositionsOf(raw), raw.n_rows, raw.n_cols, raw.frame, X_WE);
}

CalibrationStep VisionChain::Calibrate(const Eigen::Matrix3Xd& p_C, int n_rows, int n_cols,
                                       int frame, const Eigen::Isometry3d& X_WE) {
  CalibrationStep step;
  Reordered r;
  int filled = 0;
  step.reason = Prepare(p_C, n_rows, n_cols, frame, r, filled);
  if (!step.reason.empty()) return step;
  try {
    step.T_CE = TcpFromMeshInCamera(r.mesh, options_.tcp);
  } catch (const InputError& e) {
    step.reason = e.what();
    return step;
  }
  step.usable = true;
  step.outcome = calibration_.AddSample(step.T_CE, X_WE);
  step.score = calibration_.last_score();
  return step;
}

void VisionChain::FinishCalibration() { SetCameraPose(calibration_.T_WC()); }

void VisionChain::Write(const VisionSample& sample, clothmpc_measurement& out) {
  const int n = sample.grid.num_nodes();
  if (!sample.usable) throw InputError("vision chain: cannot write an unusable sample");
  if (out.positions == nullptr || out.velocities == nullptr ||
      out.capacity_nodes < static_cast<uint32_t>(n)) {
    throw InputError("vision chain: measurement buffers hold " +
                     std::to_string(out.capacity_nodes) + " nodes, need " + std::to_string(n));
  }
  out.capture_time_s = sample.capture_time_s;
  out.delivery_time_s = sample.delivery_time_s;
  out.n_rows = sample.grid.n_rows;
  out.n_cols = sample.grid.n_cols;
  out.frame = CLOTHMPC_FRAME_WORLD;
  out.has_velocity = 1;
  for (int i = 0; i < 3 * n; ++i) {
    out.positions[i] = sample.state[i];
    out.velocities[i] = sample.state[3 * n + i];
  }
}

}  // namespace clothmpc::vision
