// The paper's vision processing chain (Sec. IV "Vision feedback", docs/method.md §2.5, the
// authors' `update_som` and `calibration` nodes): a raw vision mesh in the camera optical frame
// is reordered into the canonical node order, its missing nodes are filled, it is moved into
// the world frame with the calibrated camera pose and given finite-difference velocities.
//
// Frames (monogram notation): C = camera optical frame (x right, y down, z depth), W = world
// (robot base), E = the end effector (TCP). T_AB is a 4x4 homogeneous matrix that maps
// coordinates in B to coordinates in A (p_A = T_AB p_B). The authors' T_E^C (pose of E in C)
// is T_CE here, their T_C^W is T_WC. Matrices are 4x4 rather than Isometry3d because the
// authors' calibration is not re-orthogonalised (see TcpFromMeshInCamera).
#ifndef CLOTHMPC_VISION_VISION_H_
#define CLOTHMPC_VISION_VISION_H_

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clothmpc/mesh/mesh.h"
#include "clothmpc/sdk/abi.h"

namespace clothmpc::vision {

/// Node positions in the canonical order (abi.h: node k = r n_cols + c, r from the bottom
/// edge, c from the left), one column per node (3 x N), in the frame its user states.
struct CanonicalMesh {
  mesh::Grid grid;
  Eigen::Matrix3Xd p;
};

/// What Reorder did to the raw order (diagnostics).
struct Orientation {
  bool transposed = false;    ///< column 0 spanned < 40 % of the x range
  bool flipped_fast = false;  ///< x decreased along the fast index
  bool flipped_slow = false;  ///< camera y increased along the slow index
};

struct Reordered {
  CanonicalMesh mesh;  ///< camera frame, canonical order
  Orientation orientation;
};

/// The authors' reorder rule (update_som / calibration, docs/method.md §2.5). raw_C holds the
/// n_fast * n_slow nodes of a vision mesh in camera optical coordinates; it is reshaped
/// column-major into an n_fast x n_slow matrix M (raw node k is M(k % n_fast, k / n_fast)),
///  1. transposed when column 0 of M spans < 40 % of the x range of the mesh,
///  2. flipped along the fast index unless x increases along it (left -> right),
///  3. flipped along the slow index unless camera y decreases along it (bottom -> top),
/// and flattened column-major again, which is then the canonical order: the fast index is
/// the column c (n_cols = its length), the slow index the row r. Non-finite nodes are ignored
/// by the tests of 1-3. Spans are max - min; "increases" is the sign of the covariance
/// between the index and the coordinate over the finite nodes (the same decision as the
/// authors' for any mesh that is monotone along its index, and robust to a missing corner).
/// @throws InputError when raw_C has not n_fast * n_slow columns, n_fast or n_slow < 2, or
///   fewer than two finite nodes.
Reordered Reorder(const Eigen::Matrix3Xd& raw_C, int n_fast, int n_slow);

/// The authors' NaN fill (data docs/simulation.md, update_som): each non-finite
/// coordinate of a node (on the real camera only z is ever NaN) becomes the mean of the same
/// coordinate of its 4-neighbours (k-n, k+n, k-1, k+1) that are finite, in canonical order and
/// in place, so a value filled earlier in the pass counts; the pass is repeated (at most
/// max(n_rows, n_cols) times) while NaN remain. The finite coordinates of a node are kept: a
/// missing depth does not move the point sideways. The same rule as core/recording's pack
/// import (a test checks both on the authors' raw meshes). A node left with a NaN makes the
/// sample unusable (VisionChain rejects it). Returns the number of nodes left with a NaN;
/// writes the number of nodes repaired into *filled when given.
int FillNaN(CanonicalMesh& m, int* filled = nullptr);

/// Where the 9 cm rigid piece between the top row and the TCP points.
enum class OffsetAxis {
  kCameraY,  ///< the authors': -0.09 m along camera y (upwards in the image); exact only for
             ///< a level camera (camera y = world -z, as the default T_RC)
  kClothZ    ///< -0.09 m along z_E (the cloth's own up direction); exact for any camera pose
};

struct TcpFromMeshOptions {
  double tcp_offset_m = 0.09;  ///< Δh, the rigid piece (docs/method.md §1.7)
  OffsetAxis offset_axis = OffsetAxis::kCameraY;
  /// Project the rotation onto the nearest rotation (SVD) before returning. Off by default
  /// for one sample: the calibration averages the authors' raw matrices and orthonormalises
  /// the mean (CalibrationOptions::orthonormalise).
  bool orthonormalise = false;
};

/// T_CE (the authors' T_E^C) from one reordered, filled camera-frame mesh (calibration node):
/// y_E = unit(top-right - top-left), z_E = unit(bottom-left - top-left), x_E = y_E x z_E (not
/// re-orthogonalised, so the rotation block is only near-orthonormal for a noisy mesh), origin
/// = mean of the top row shifted by -Δh along the offset axis. For a flat vertical cloth this
/// is the project's TCP frame (TcpFromCorners: R_WT = [Y_L X_L -Z_L]): y_E = X_L, z_E = -Z_L,
/// x_E = X_L x (-Z_L) = Y_L.
/// @throws InputError when the mesh has a non-finite corner or degenerate edges.
Eigen::Matrix4d TcpFromMeshInCamera(const CanonicalMesh& mesh_C,
                                    const TcpFromMeshOptions& options = {});

/// Nearest rigid transform: the rotation block replaced by U V^T of its SVD (det +1).
Eigen::Matrix4d Orthonormalised(const Eigen::Matrix4d& T);

struct CalibrationOptions {
  /// The authors' gate: a sample is averaged in only if (Σ over the 16 entries |T - T_i|)/12
  /// < gate, T the running mean of T_CE.
  double gate = 0.025;
  /// Return T_WC with an orthonormal rotation (the mean's rotation projected by SVD before the
  /// inverse). Default on: a camera pose must be rigid (it is logged as a quaternion, and a
  /// non-orthonormal R_WC shears every mesh by about its deviation times the depth); the
  /// running mean and the gate are the authors' either way. Off = the authors' T_WC exactly.
  bool orthonormalise = true;
};

enum class CalibrationOutcome {
  kFirst,        ///< initialised the running mean
  kAveraged,     ///< passed the gate and was averaged in
  kRejectedGate  ///< failed the gate
};

/// The authors' `calibration` node: a running mean of T_CE over the accepted samples, T_WC =
/// T_WE (mean T_CE)^-1 with T_WE the robot's TCP pose at the latest accepted sample's capture
/// time. The robot is expected to hold still (as in the authors' launch); the spread of T_WE
/// over the accepted samples is reported by max_tcp_motion_m().
class CameraCalibration {
 public:
  explicit CameraCalibration(const CalibrationOptions& options = {});

  /// The gate's score (Σ_ij |A_ij - B_ij|)/12.
  static double GateScore(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B);

  /// Adds one sample: T_CE from TcpFromMeshInCamera, X_WE the actual TCP pose when the image
  /// was taken.
  CalibrationOutcome AddSample(const Eigen::Matrix4d& T_CE, const Eigen::Isometry3d& X_WE);

  bool has_estimate() const { return accepted_ > 0; }
  int num_accepted() const { return accepted_; }
  int num_rejected() const { return rejected_; }
  /// Score of the last sample against the mean before it (0 for the first).
  double last_score() const { return last_score_; }
  const Eigen::Matrix4d& mean_T_CE() const { return mean_T_CE_; }
  /// Largest distance of an accepted sample's TCP position from the first one's [m].
  double max_tcp_motion_m() const { return max_tcp_motion_m_; }
  /// T_WC = T_WE (mean T_CE)^-1. @throws RuntimeError before the first sample.
  Eigen::Matrix4d T_WC() const;

 private:
  CalibrationOptions options_;
  Eigen::Matrix4d mean_T_CE_ = Eigen::Matrix4d::Identity();
  Eigen::Isometry3d X_WE_first_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WE_last_ = Eigen::Isometry3d::Identity();
  int accepted_ = 0, rejected_ = 0;
  double last_score_ = 0.0, max_tcp_motion_m_ = 0.0;
};

/// The authors' default T_RC (= T_WC) when there is no calibration: rotation rows (1,0,0),
/// (0,0,1), (0,-1,0), translation (0.1, -1.4, 0.2) m: a level camera 1.4 m in front of the
/// robot base looking along world +y.
Eigen::Matrix4d DefaultT_WC();

struct VisionChainOptions {
  Eigen::Matrix4d T_WC = DefaultT_WC();  ///< camera pose used until SetCameraPose/calibration
  TcpFromMeshOptions tcp;
  CalibrationOptions calibration;
};

/// One processed vision sample.
struct VisionSample {
  bool usable = false;
  std::string reason;  ///< why it is unusable ("" when usable)
  double capture_time_s = 0.0;
  double delivery_time_s = 0.0;
  mesh::Grid grid;
  Eigen::VectorXd state;  ///< 6N, world frame, canonical order: [px; py; pz; vx; vy; vz]
  Orientation orientation;
  int filled_nodes = 0;   ///< NaN nodes repaired by FillNaN
  bool has_velocity = false;  ///< false for the first sample (velocity set to zero)
};

/// What a calibration sample did.
struct CalibrationStep {
  bool usable = false;
  std::string reason;
  CalibrationOutcome outcome = CalibrationOutcome::kRejectedGate;
  double score = 0.0;
  Eigen::Matrix4d T_CE = Eigen::Matrix4d::Identity();
};

/// The host side of a camera: turns CAMERA_RAW (or CAMERA, canonical order) measurements into
/// world-frame canonical states with velocities (update_som), and runs the calibration phase.
/// Not thread-safe; one instance per sensor.
class VisionChain {
 public:
  explicit VisionChain(const VisionChainOptions& options = {});

  /// Sets T_WC for every later sample (and forgets the previous sample: no velocity across a
  /// change of calibration).
  void SetCameraPose(const Eigen::Matrix4d& T_WC);
  const Eigen::Matrix4d& camera_pose() const { return T_WC_; }

  /// Processes one measurement: frame CLOTHMPC_FRAME_CAMERA_RAW (raw order, column-major over
  /// an n_rows x n_cols matrix, see Reorder) or CLOTHMPC_FRAME_CAMERA (already canonical).
  /// Steps: reorder, FillNaN, p_W = T_WC p_C, v = (p - p_prev)/(t_c - t_c,prev) with the
  /// previous usable sample (zero for the first, or after a size change). Unusable (with the
  /// reason): size 0, NaN left after the fill, a capture time not after the previous one.
  /// @throws InputError for another frame or inconsistent buffers (a programming error).
  VisionSample Process(const clothmpc_measurement& raw);
  VisionSample Process(const Eigen::Matrix3Xd& p_C, int n_rows, int n_cols, int frame,
                       double capture_time_s, double delivery_time_s);

  /// Calibration phase: one raw measurement with the robot's TCP pose at its capture time;
  /// reorder, fill, T_CE (TcpFromMeshInCamera), CameraCalibration::AddSample.
  CalibrationStep Calibrate(const clothmpc_measurement& raw, const Eigen::Isometry3d& X_WE);
  CalibrationStep Calibrate(const Eigen::Matrix3Xd& p_C, int n_rows, int n_cols, int frame,
                            const Eigen::Isometry3d& X_WE);
  /// Ends the calibration: camera pose <- calibration().T_WC(). @throws RuntimeError when no
  /// sample was accepted.
  void FinishCalibration();
  const CameraCalibration& calibration() const { return calibration_; }

  /// Forgets the previous sample (the next one gets zero velocity).
  void ResetHistory() { have_previous_ = false; }

  /// Writes a usable sample into a host-owned measurement (frame WORLD, has_velocity 1).
  /// @throws InputError when out's buffers are too small.
  static void Write(const VisionSample& sample, clothmpc_measurement& out);

 private:
  // Reorders (CAMERA_RAW) or wraps (CAMERA) and fills; "" or the reason it is unusable.
  std::string Prepare(const Eigen::Matrix3Xd& p_C, int n_rows, int n_cols, int frame,
                      Reordered& out, int& filled) const;

  VisionChainOptions options_;
  Eigen::Matrix4d T_WC_;
  CameraCalibration calibration_;
  bool have_previous_ = false;
  double previous_time_s_ = 0.0;
  mesh::Grid previous_grid_;
  Eigen::Matrix3Xd previous_p_W_;
};

/// Copies a measurement's 3N positions ([x..; y..; z..]) into a 3 x N matrix.
Eigen::Matrix3Xd PositionsOf(const clothmpc_measurement& m);

}  // namespace clothmpc::vision

#endif  // CLOTHMPC_VISION_VISION_H_
