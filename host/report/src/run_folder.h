// Reading a run folder for the error decomposition (config.resolved.json, log.csv, kpis.json):
// every signal the differences need, one entry per log row, and the disturbance windows.
#ifndef CLOTHMPC_REPORT_RUN_FOLDER_H_
#define CLOTHMPC_REPORT_RUN_FOLDER_H_

#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/report/error_decomposition.h"

namespace clothmpc::report {

using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;  ///< interleaved [xL xR yL yR zL zR]

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A TCP pose of the log; NaN where the row has none (or its quaternion is not a rotation).
struct Pose {
  Vec3 p = Vec3::Constant(kNaN);
  Eigen::Matrix3d R = Eigen::Matrix3d::Constant(kNaN);
};

/// Corner c (0 left, 1 right) of an interleaved corner pair.
inline Vec3 Corner(const Vec6& v, int c) { return Vec3(v[c], v[2 + c], v[4 + c]); }

/// The run folder's signals, one entry per log row.
struct RunSignals {
  nlohmann::json kpis;
  double dh = 0;
  std::vector<Window> all_windows;
  std::filesystem::path log_file;
  size_t n = 0;
  std::vector<double> t, capture, outcome;
  std::vector<Vec6> ref, y, vis, est;
  std::vector<Pose> des, act;
  bool has_y = false, has_vis = false, has_est = false, has_capture = false, has_outcome = false;
  std::optional<double> robot_clipped_total;
};

/// Reads everything first: a bad input stops the report before anything is written. The
/// vision signal is put back at its capture times (see VisionAtCaptureTimes in run_folder.cc).
/// @throws InputError for a missing or malformed run file.
RunSignals ReadRun(const std::filesystem::path& dir);

}  // namespace clothmpc::report

#endif  // CLOTHMPC_REPORT_RUN_FOLDER_H_
