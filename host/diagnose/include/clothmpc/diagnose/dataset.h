// Align and compare (docs/discrepancy.md, step 1): the recordings brought to the
// model's mesh, what drives the model in each (the command when grasp.csv is there), the split
// into fitting and held-out windows (or whole recordings), the vision noise floor; and the
// errors of a replay on them. Recordings may have any frame times (a camera's jitter and
// dropped frames): the model steps at its own Ts and is compared at each frame's own time
// (runner::Replay), and the blocks are cut by time.
#ifndef CLOTHMPC_DIAGNOSE_DATASET_H_
#define CLOTHMPC_DIAGNOSE_DATASET_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "clothmpc/loader/components.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/runner/replay.h"

namespace clothmpc::diagnose {

enum class Holdout { kWindows, kRecordings };

struct AlignOptions {
  runner::Drive drive = runner::Drive::kAuto;
  Holdout holdout = Holdout::kWindows;
  /// Length of a scoring block [s]. Blocks alternate fit / held-out (windows); the
  /// significance test compares base and candidate block by block, since residuals are
  /// correlated in time within a block (about one swing of the cloth).
  double block_s = 0.4;
  /// Shift the command by a constant so that it starts at frame 0's upper corners (a vision
  /// calibration offset between arm and camera, several cm on the real data).
  bool align_command_offset = false;
  double tcp_offset_m = 0.09;
  /// Where replays start: kFlat (default) hangs the cloth flat from the driving corners, since
  /// 1 mm of vision noise in frame 0 gives an inextensible FEM cloth a crumpled rest geometry
  /// and 2 cm of replay error on an otherwise exact model.
  runner::Start start = runner::Start::kFlat;
  /// The white vision noise σ per coordinate [m] when known (the camera's datasheet, a static
  /// recording); 0: estimated from the frames (NoiseSigma / NoiseSigmaAt).
  double noise_sigma_m = 0;
};

/// Frames [first, last) of one recording, scored together.
struct Block {
  int recording = 0;
  int first = 0, last = 0;
  bool heldout = false;
};

struct Dataset {
  mesh::Grid grid;
  double ts_s = 0;             ///< the model's step
  bool uniform_frames = true;  ///< every recording uniform at ts_s (one model step per frame)
  double feature_step_s = 0;   ///< the grid Locate resamples irregular frames to (median interval)
  std::vector<std::string> names;
  std::vector<recording::Recording> recordings;  ///< on `grid`; command shifted when aligned
  std::vector<runner::Drive> drives;             ///< resolved per recording
  std::vector<Block> blocks;                     ///< every scored block, fit and held-out
  std::vector<Eigen::Vector3d> command_offset_m; ///< per recording (zero unless aligned)
  double noise_sigma_m = 0;  ///< white vision noise per coordinate (4th differences in time, or given)
  bool noise_given = false;
  double tcp_offset_m = 0.09;
  runner::Start start = runner::Start::kFlat;
  bool all_have_tcp = false;
  bool all_have_grasp = false;  ///< grasp.csv (the command) on every recording
  /// Every recording is driven by its measured TCP: the cloth cannot lag the arm that holds it,
  /// so a lag between the drive and the mesh is the sensing's (decide.cc).
  bool driven_by_tcp() const;
  int num_heldout_blocks() const;
};

/// Builds the dataset; `ts_s` is the model's step. @throws InputError (naming the recording)
/// for a missing track for the drive, a command or TCP track that does not cover the frames, or
/// too few blocks to hold any out.
Dataset Align(const std::vector<std::string>& names, const std::vector<recording::Recording>& recordings,
              const mesh::Grid& grid, double ts_s, const AlignOptions& options);

/// White-noise σ per coordinate of a 3N x T position matrix from 4th differences in time
/// (they cancel motion up to cubic in t; var(Δ⁴x) = 70 σ² for white noise).
double NoiseSigma(const Eigen::MatrixXd& positions);

/// The same for frames at any times t_s: the 4th divided difference of five consecutive
/// frames, Σ_i w_i x(t_i) with w_i = 1 / Π_{j≠i} (t_i − t_j), cancels motion up to cubic for any
/// spacing, and for white noise its variance is σ² Σ_i w_i²; σ² = Σ d² / Σ Σ w_i² over all
/// windows and coordinates. On uniform frames it is NoiseSigma.
double NoiseSigmaAt(const Eigen::MatrixXd& positions, const std::vector<double>& t_s);

/// Replays `model` on every recording of `data` with its drive.
std::vector<runner::ReplayResult> ReplayAll(loader::ModelComponent& model, const Dataset& data);

/// Errors of one replay set: the mean squared 3D node error (whole mesh and lower corners)
/// over the fitting and the held-out frames, per recording and pooled, and per block.
struct Scores {
  double fit_mse = 0, heldout_mse = 0, heldout_corner_mse = 0;  ///< [m²], pooled over frames
  std::vector<double> heldout_rmse_m, heldout_corner_rmse_m;    ///< per recording (NaN: none)
  /// The no-model baseline on the same held-out frames: each lower corner rigid with its
  /// driving upper corner from frame 0's offset (runner::ReplayResult's rigid baseline).
  double heldout_rigid_corner_mse = 0;
  std::vector<double> heldout_rigid_corner_rmse_m;
  std::vector<double> block_mse;                                 ///< per Dataset::blocks entry
  bool finite = true;
};
Scores Score(const Dataset& data, const std::vector<runner::ReplayResult>& replays);

/// Per frame mean over nodes of |model - real|² (3D), and the same over the two lower corners.
Eigen::VectorXd MeshSquaredError(const runner::ReplayResult& r);
Eigen::VectorXd CornerSquaredError(const runner::ReplayResult& r);
/// The same for the rigid no-model baseline (needs r.input, the driving corners per frame).
Eigen::VectorXd RigidCornerSquaredError(const runner::ReplayResult& r);

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_DATASET_H_
