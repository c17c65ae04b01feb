// Open-loop replay of a model against a recording (the authors' open-loop validation, paper
// Sec. IV-A): the model starts at frame 0 with zero velocity and is driven by the recorded upper
// corners (the authors'), by the commanded upper corners of grasp.csv, or by the measured TCP
// of tcp.csv through the rigid piece. A lag between command and cloth is visible only when the
// command drives the model.
//
// A recording whose frames are uniform at the model's step is replayed one step per frame (the
// authors' scheme). Any other recording (camera frame times with jitter and gaps, another step)
// is replayed on the model's own grid of steps t_0 + k Ts: the drive is interpolated at each
// step, and the model's state is interpolated linearly at each measured frame's own time, so the
// measurement is compared as it was taken and never resampled.
#ifndef CLOTHMPC_RUNNER_REPLAY_H_
#define CLOTHMPC_RUNNER_REPLAY_H_

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/loader/components.h"
#include "clothmpc/recording/recording.h"

namespace clothmpc::runner {

/// What drives the model's grasped corners.
enum class Drive {
  kAuto,     ///< kCommand when the recording has grasp.csv, else kMesh
  kMesh,     ///< the recorded upper corners of mesh.csv (the authors')
  kCommand,  ///< grasp.csv, linearly interpolated at the frame times (held before/after)
  kTcp       ///< tcp.csv through the rigid piece (mesh::CornersFromTcp), width = frame 0's
};

/// "auto", "mesh", "command", "tcp". @throws InputError naming the allowed values.
Drive ParseDrive(const std::string& name);
const char* DriveName(Drive drive);

/// The drive `drive` means on `rec` (kAuto resolved). @throws InputError when the recording
/// lacks the track it needs ("... has no grasp.csv; --drive command needs the commanded path").
Drive ResolveDrive(const recording::Recording& rec, Drive drive);

/// Samples a track at times `t_s`: linear interpolation, the first/last row held outside.
Eigen::MatrixXd SampleTrack(const recording::Track& track, const std::vector<double>& t_s);

/// The upper corners that drive the model at each frame of `rec` (already on the model's
/// grid): 6 x T rows xL, yL, zL, xR, yR, zR. tcp_offset_m is Δh of the rigid piece.
Eigen::MatrixXd DrivingCorners(const recording::Recording& rec, Drive drive, double tcp_offset_m = 0.09);

/// The same at arbitrary times `t_s` (mesh corners, command or TCP interpolated linearly, held
/// before the first and after the last sample). The rigid piece's width is frame 0's.
Eigen::MatrixXd DrivingCornersAt(const recording::Recording& rec, Drive drive, const std::vector<double>& t_s,
                                 double tcp_offset_m = 0.09);

/// True when `rec` is replayed one model step per frame: uniform frames at the step `ts_s`.
bool StepsPerFrame(const recording::Recording& rec, double ts_s);

/// The state the replay starts from (zero velocity).
enum class Start {
  kFrame0,  ///< frame 0 of the recording (the authors')
  kFlat     ///< a flat vertical square cloth hanging from the driving corners at frame 0: a
            ///< noisy frame 0 would become an inextensible model's rest geometry
};

struct ReplayOptions {
  Drive drive = Drive::kAuto;
  Start start = Start::kFrame0;
  double tcp_offset_m = 0.09;  ///< Δh, the rigid piece (docs/architecture.md "Frames and units"), for kTcp
  /// > 0: the replay stops at the first frame where the model's mesh, in RMS over its nodes,
  /// accelerates faster than this [m/s²] (the second divided difference of three consecutive
  /// frames; ReplayResult::stopped, and every result covers the frames replayed): a stability
  /// probe need not replay a model that flutters at its own step to the end.
  double stop_above_acceleration_m_per_s2 = 0;
};

struct ReplayResult {
  mesh::Grid grid;                 ///< the model's mesh (the recording is brought to it)
  std::vector<double> t_s;
  Eigen::MatrixXd real, model;     ///< 3N x T positions
  double reward = 0;               ///< the authors' row-weighted reward [cm²]
  double lower_corner_rmse_m = 0;
  Eigen::VectorXd node_rmse_m;     ///< N
  std::vector<double> lower_corner_error_m;  ///< per frame, mean of the two corners' 3D errors
  Drive drive = Drive::kMesh;      ///< what drove the model (resolved)
  Eigen::MatrixXd input;           ///< 6 x T: the driving upper corners at the frame times
  /// The no-model baseline on the same frames: each lower corner moves rigidly with its driving
  /// upper corner (`input`) from frame 0's offset, "the cloth moves with the grasp". A model
  /// that does not beat it has learned nothing a sceptic needs a model for.
  double rigid_lower_corner_rmse_m = 0;
  /// 1 - lower_corner_rmse_m / rigid_lower_corner_rmse_m (> 0: better than the baseline).
  double skill_vs_rigid = 0;
  /// The same baseline turned with the grasp (TurningRigidAt from frame 0), and the skill
  /// against it.
  double turning_lower_corner_rmse_m = 0;
  double skill_vs_turning = 0;
  double model_ts_s = 0;           ///< the model's step
  bool per_frame = true;           ///< one step per frame (else on the model's own grid)
  int model_steps = 0;             ///< steps the model took
  bool stopped = false;            ///< ReplayOptions::stop_above_acceleration_m_per_s2 was crossed (t_s, real, model end there)
};

/// The rigid no-model baseline: `real` (3N x T) with each lower corner replaced by its driving
/// upper corner (`input`, 6 x T: xL, yL, zL, xR, yR, zR) plus their offset at frame 0.
Eigen::MatrixXd RigidBaseline(const Eigen::MatrixXd& real, const Eigen::MatrixXd& input, const mesh::Grid& grid);

/// The turning rigid baseline: where a lower corner seen at `lower_from` while the driving
/// corners (xL, yL, zL, xR, yR, zR) were `corners_from` is predicted when they are `corners_to`,
/// its offset to its upper corner u kept in the grasp's local frame R (mesh::LocalFrame):
/// u_to + R_to R_fromᵀ (lower_from - u_from). `side` 0 is the left corner, 3 the right. Where
/// either frame is undefined (the corners coincide or stand vertically) the offset is kept as it
/// is (the rigid baseline).
Eigen::Vector3d TurningRigidAt(const Eigen::VectorXd& corners_from, const Eigen::VectorXd& corners_to,
                               const Eigen::Vector3d& lower_from, int side);

/// R_to R_fromᵀ, the turn of the grasp's local frame between two poses of the driving corners
/// (TurningRigidAt's, for callers that turn both corners by it); the identity where either frame
/// is undefined.
Eigen::Matrix3d GraspTurn(const Eigen::VectorXd& corners_from, const Eigen::VectorXd& corners_to);

/// Replays `model` on `rec`: one step per frame when the frames are uniform at the model's
/// step (StepsPerFrame), else on the model's own step grid (see the top of this file).
/// @throws InputError when options.drive needs a track the recording lacks.
ReplayResult Replay(loader::ModelComponent& model, const recording::Recording& rec,
                    const ReplayOptions& options = {});

/// Writes replay.json (the totals: reward, lower-corner and mesh RMSE, per-node RMSE),
/// replay.csv (per frame: t, real and model lower corners, their error) and node_error.csv
/// (per frame, the 3D error of every node) atomically into `dir`.
void WriteReplay(const std::filesystem::path& dir, const ReplayResult& r, const nlohmann::json& about);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_REPLAY_H_
