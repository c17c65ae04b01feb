// The signals of a real closed-loop run and of its simulated twin in one form (host/sim_vs_real):
// at each vision state as update_som published it, the reference row, the commanded and the
// measured TCP (docs/recordings.md "Simulated against real").
#ifndef CLOTHMPC_SIM_VS_REAL_SAMPLES_H_
#define CLOTHMPC_SIM_VS_REAL_SAMPLES_H_

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "clothmpc/recording/recording.h"

#include "clothmpc/reference/trajectory.h"

namespace clothmpc::sim_vs_real {

namespace fs = std::filesystem;
using nlohmann::json;
using Vec6 = Eigen::Matrix<double, 6, 1>;  ///< interleaved [xL xR yL yR zL zR]
using Vec7 = Eigen::Matrix<double, 7, 1>;  ///< x, y, z, qx, qy, qz, qw

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// update_som publishes the vision state at 20 Hz, the latest mesh's (the pack's
// som_state_4x4.csv: 20 Hz, its content changing at the mesh rate); the naive KPI1 of the pack
// samples the vision there, so the simulated run's vision is sampled at the same rate.
inline constexpr double kStatePeriodS = 0.05;
// The question asked of the simulation: the same tracking error to within 1 cm.
inline constexpr double kBandM = 0.01;

/// printf-formatted `v`; "–" when it is not finite.
std::string Fmt(double v, const char* fmt);

/// Shortest text that reads back to the same double; "nan" for NaN (ReadNumericCsv's spelling).
std::string Exact(double v);

// One row of the comparison's log: the signals of both runs at one vision state.
struct Sample {
  double t_s = 0;
  Vec6 ref = Vec6::Constant(kNaN), y = Vec6::Constant(kNaN), vis = Vec6::Constant(kNaN);
  Vec7 des = Vec7::Constant(kNaN), act = Vec7::Constant(kNaN);
};

/// A real run of the pack: every state_SOM in the window, with the reference row, the latest
/// u_TCP (the commanded TCP) and the measured TCP interpolated at its stamp.
std::vector<Sample> RealSamples(const fs::path& run, const reference::Trajectory& reference, double ts_s);

/// The simulated run's log sampled as update_som would have published its vision (every
/// kStatePeriodS from the first row) up to t_end_s.
std::vector<Sample> SimSamples(const fs::path& log_file, const reference::Trajectory& reference, double ts_s, double t_end_s);

/// The seen offset of each lower corner, vis − measured TCP position (world frame), at the first
/// sample that has both: [left; right]. @throws RuntimeError when no sample has both.
Vec6 SeenOffset(const std::vector<Sample>& samples);

/// `samples` with every vision sample moved by the constant `by` ([left; right], world frame).
std::vector<Sample> VisionMoved(std::vector<Sample> samples, const Vec6& by);

/// How late the commanded TCP follows the reference [s]: the shift τ in [0, max_lag_s] that
/// minimises the RMS horizontal distance between the commanded TCP at t and the reference's
/// corner midpoint at t − τ (the TCP is above that midpoint when the rigid piece is level), on the
/// samples' grid and refined by a parabola through the best three; NaN with fewer than 10 pairs.
double CommandLagS(const std::vector<Sample>& samples, double max_lag_s = 1.5);

/// `samples` compared with the reference `late_s` later: each sample's reference row is
/// round((t − late_s) / Ts), clamped to the reference (the first row before it starts).
std::vector<Sample> ReferenceLate(std::vector<Sample> samples, const reference::Trajectory& reference, double ts_s,
                                  double late_s);

/// The camera pose a real run was calibrated to, T_C^W (camera_pose.csv, read by
/// recording::ReadCameraPose: the last row, as the pack's README says to use it). false when
/// the run has no camera_pose.csv (cl10 of 2021-07-14). @throws InputError for a malformed file.
bool RecordedCameraPose(const fs::path& run, Eigen::Isometry3d* X_WC);

/// How old the cloth a raw vision mesh shows is at its stamp [s], measured on the grasped
/// corners, which move with the measured TCP: the shift τ in [0, max_s] for which the midpoint
/// of the mesh's two upper corners (world frame through `X_WC`; the corners of the raw order,
/// the upper two by height) minus the grasp's midpoint from the measured TCP pose at t − τ
/// (0.09 m along the TCP's z, as u_TCP is defined) varies least (its mean,
/// the grasp offset, removed), on a 5 ms grid refined by a parabola. `mesh_csv`: rec_ns,
/// stamp_ns, seq, n, x0.., y.., z.. (camera frame); `tcp_csv`: rec_ns, stamp_ns, seq, px..qw.
/// NaN with fewer than 20 usable frames.
double VisionAgeS(const fs::path& mesh_csv, const fs::path& tcp_csv, const Eigen::Isometry3d& X_WC, double max_s = 0.8);

/// What is left of the grasp's error once its age is taken out: the residual of VisionAgeS at
/// `age_s` (mean removed) in the camera frame (x right, y down, z depth), its RMS per axis and
/// its correlation time (the correlation from one frame to the next, over the three axes, as
/// exp(-Δt / τ) at the median frame interval; 0 when it does not decay that way). Zero with
/// fewer than 20 usable frames. It is the segmentation's wander and whatever else moves the
/// seen grasp against the arm's (the calibration's rotation error, the grasp itself).
struct VisionWander {
  Eigen::Vector3d sigma_m = Eigen::Vector3d::Zero();
  double correlation_s = 0;
};
VisionWander VisionWanderAt(const fs::path& mesh_csv, const fs::path& tcp_csv, const Eigen::Isometry3d& X_WC, double age_s);

/// Both from one reading of the two files: the age (VisionAgeS) and the wander at that age.
struct VisionTiming {
  double age_s = kNaN;
  VisionWander wander;
};
VisionTiming VisionAgeAndWander(const fs::path& mesh_csv, const fs::path& tcp_csv, const Eigen::Isometry3d& X_WC);

/// How much smaller than the cloth the camera's segmentation sees it, in pixels per side: over
/// the first `frames` frames of a raw vision mesh (recording::ReadPackMesh of the pack's
/// `*_mesh.csv` or mesh_camera.csv: camera frame, raw order) whose four corner nodes are all
/// seen, the mean of the mesh's four side lengths s and of the corners' depth z; band =
/// fx (width − s) / 2 / z. The cloth at rest before the motion starts: a segmentation that
/// misses its outline by k pixels sees it k pixels smaller on every side (sensor/rgbd_sim
/// `segmentation_erosion_px`). NaN when no frame has the four corners.
double SeenBandPx(const recording::Recording& raw_mesh, double cloth_width_m, double fx_px, int frames = 10);

/// The width of the lower edge the vision sees (|vis_L − vis_R|) averaged over the first
/// `count` samples that have it; NaN when none does.
double SeenLowerWidthM(const std::vector<Sample>& samples, int count = 10);

/// A run folder `clothmpc report` reads: config.resolved.json, log.csv, kpis.json (last).
void WriteReportFolder(const fs::path& dir, const std::vector<Sample>& samples, bool with_y, const json& config, const json& kpis);

}  // namespace clothmpc::sim_vs_real

#endif  // CLOTHMPC_SIM_VS_REAL_SAMPLES_H_
