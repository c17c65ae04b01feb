// The authors' open-loop recordings (data pack cloth_id/<session>/<n>_traj<T>_<trial>_mesh.csv:
// camera frame, raw vision order, NaN depth) into the canonical format, with the authors'
// processing (ConvertVisionTrajData.m; docs/method.md §6, data README §3), every step named and
// optional.
#ifndef CLOTHMPC_RECORDING_PACK_IMPORT_H_
#define CLOTHMPC_RECORDING_PACK_IMPORT_H_

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "clothmpc/recording/recording.h"

namespace clothmpc::recording {

struct PackProcessing {
  bool reorder = true;    ///< raw vision order -> canonical (the authors' rule)
  bool nan_fill = true;   ///< NaN depth -> mean of the valid 4-neighbours
  bool transform = true;  ///< camera -> world with the last calibration row
  bool drop_swapped = false;  ///< drop frames whose corners the reorder rule swapped
  /// Replace node jumps >= outlier_threshold_m between frames by the neighbours' mean. The
  /// authors computed it but did not use it for the recorded rewards (docs/method.md §6).
  /// meta.json records replaced, total (node samples examined) and fraction.
  bool outliers = false;
  double outlier_threshold_m = 0.04;
  /// "three_tap" ((0.6, 1, 0.6)/2.2: the recipe that reproduces the authors' rewards),
  /// "gaussian" (σ = 2 samples, ±5 taps: the later script), or "none".
  std::string smoothing = "three_tap";
  double resample_ts_s = 0.0;  ///< uniform resampling step (0 = keep the camera's times)
  int resize_n = 0;            ///< bilinear resize to n x n (0 = keep)
  bool trim = true;            ///< trim to the moving span, then pad static samples
  double trim_threshold_m = 0.001;
  int trim_pad = 50;
};

/// Pose of the camera in world (T_C^W) from the LAST row of a campose CSV
/// (rec_ns,px,py,pz,qx,qy,qz,qw).
Eigen::Isometry3d ReadCameraPose(const std::filesystem::path& campose_csv);

/// A raw mesh CSV (rec_ns,stamp_ns,seq,n,x0..,y0..,z0..): times from stamp_ns, relative to the
/// first sample; positions in the file's order and frame.
/// @throws InputError "FILE:LINE: ..." (missing columns, wrong node count, non-monotonic time).
Recording ReadPackMesh(const std::filesystem::path& mesh_csv);

/// The authors' reorder rule (data docs/simulation.md) applied to one frame in place
/// (3N). Returns true when the rule took a branch that swaps corners (the flaw of the
/// authors' pipeline at strong in-plane rotations).
bool ReorderFrame(Eigen::Ref<Eigen::VectorXd> frame, int n);

/// The measured TCP of a pack recording (`<n>_traj<T>_<k>_tcp.csv` beside its mesh: rec_ns,
/// stamp_ns, seq, px..qw, world frame) as the recording's tcp track, on the times of
/// `processed`, the mesh after Process: stamp_ns relative to the mesh file's first stamp, moved
/// as a trim moved the frames (meta.json processing "trim": kept_from_s, pad) and held at its
/// first and last pose so that it covers every frame. Rows whose stamp does not advance are
/// left out (the WAM's driver repeats a stamp now and then).
/// @throws InputError "FILE:LINE: ..." for a malformed file, or when the TCP starts after the
/// first kept frame or ends before the last (more than one TCP period).
Track ReadPackTcp(const std::filesystem::path& tcp_csv, const std::filesystem::path& mesh_csv, const Recording& processed);

/// `<stem>_tcp.csv` beside `<stem>_mesh.csv` (empty when the mesh file is not named so).
std::filesystem::path PackTcpFileFor(const std::filesystem::path& mesh_csv);

/// Runs the chosen processing on a raw recording; `camera_pose` is used by `transform`.
Recording Process(const Recording& raw, const Eigen::Isometry3d& camera_pose,
                  const PackProcessing& steps);

/// Finds the calibration of a pack recording: <dir>/n<n>_calibration_campose.csv of the same
/// mesh size n (the pack's names; the camera was re-calibrated for every mesh size).
/// @throws InputError naming the mesh file and the expected calibration file when there is none.
std::filesystem::path CameraPoseFileFor(const std::filesystem::path& mesh_csv, int n);

/// True when `first_line` is the pack's mesh header: rec_ns,stamp_ns,seq,n,x0..x{N-1},
/// y0..y{N-1},z0..z{N-1} for some N >= 1. Whether N is a square is left to ReadPackMesh, so
/// that a damaged mesh recording is reported (file:line), not skipped.
bool IsPackMeshHeader(const std::string& first_line);

/// Whether `file` is a pack mesh recording by its content (IsPackMeshHeader of its first line),
/// whatever its name. Special files are not opened. When it is not, `why` (if given) says why
/// in a few words: "is a directory", "empty", "columns rec_ns,px,py,pz,...".
bool IsPackMeshFile(const std::filesystem::path& file, std::string* why = nullptr);

/// A session folder by content: its mesh recordings (sorted) and every other entry with why it
/// is not one (tcp, joints, campose, somstate, anything else). Sub-folders are not searched.
struct PackSession {
  std::vector<std::filesystem::path> meshes;
  std::vector<std::pair<std::filesystem::path, std::string>> skipped;  ///< entry, why
};
PackSession ScanPackSession(const std::filesystem::path& dir);

/// One line naming the skipped entries and why: "skipped 2 files that are not pack mesh
/// recordings: a_tcp.csv (columns rec_ns,stamp_ns,seq,px,...), notes (empty)"; "" when none.
std::string SkippedText(const PackSession& session);

/// A mesh recording's name: the file stem without a trailing "_mesh" (n10_traj8_1_mesh.csv ->
/// n10_traj8_1, take_A.csv -> take_A).
std::string PackRecordingName(const std::filesystem::path& mesh_csv);

/// Above this fraction of replaced node samples the outlier step is replacing motion, not
/// outliers (OutlierReport says so).
constexpr double kOutlierFractionWarning = 0.05;

/// The outlier step's one-line account from a processed recording's meta.json "processing"
/// (replaced of total node samples, the fraction, and a warning when that is more than
/// outliers); nullopt when the step did not run.
std::optional<std::string> OutlierReport(const nlohmann::json& processing);

}  // namespace clothmpc::recording

#endif  // CLOTHMPC_RECORDING_PACK_IMPORT_H_
