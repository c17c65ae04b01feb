// The error decomposition of the paper's Sec. V-F ("Error Analysis") over one run folder
// (config.resolved.json, log.csv, kpis.json): DecomposeRun computes it as a struct, and the
// renderers turn that struct into report.json, report.md and the tables `clothmpc report` prints
// (docs/cli.md, "clothmpc report"). Nothing here plots or prints.
#ifndef CLOTHMPC_REPORT_ERROR_DECOMPOSITION_H_
#define CLOTHMPC_REPORT_ERROR_DECOMPOSITION_H_

#include <array>
#include <cstddef>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace clothmpc::report {

/// A disturbance window of Sec. V-E: camera_block, push or wind, [t_start_s, t_end_s].
struct Window {
  std::string kind;
  double t_start_s = 0, t_end_s = 0;
};

/// The rows a statistic is taken over: every row, outside the camera blocks (the paper's
/// 5.5/5.6 cm), outside every disturbance window.
enum SubsetIndex { kAllRows = 0, kOutsideCameraBlock = 1, kOutsideDisturbances = 2 };
constexpr int kSubsetCount = 3;

struct Subset {
  std::string key, description;
  int rows = 0;  // the rows in it
};

/// Per-axis statistics of one error vector signal over one subset. With rows_used == 0 every
/// value is NaN (null in report.json, "–" in the tables).
struct ErrorStats {
  int rows_used = 0, rows_excluded_nan = 0;
  Eigen::Vector3d rmse_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d max_abs_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d mean_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double rmse_norm_m = std::numeric_limits<double>::quiet_NaN();
  double max_norm_m = std::numeric_limits<double>::quiet_NaN();
  double t_max_norm_s = std::numeric_limits<double>::quiet_NaN();
};

/// The rotation angle between two orientations over one subset (orientation differences).
struct AngleStats {
  int rows_used = 0;
  double rmse_rad = std::numeric_limits<double>::quiet_NaN();
  double max_rad = std::numeric_limits<double>::quiet_NaN();
};

/// One difference of Sec. V-F, (a) .. (g): per corner (or, for an orientation difference, one
/// for the TCP) and subset.
struct Difference {
  std::string key, label, definition;
  bool tcp_level = false;   // orientation: one error for the TCP, in corner[0]
  std::string unavailable;  // non-empty: not computed, why
  std::array<std::array<ErrorStats, kSubsetCount>, 2> corner{};  // [left, right][subset]
  std::array<AngleStats, kSubsetCount> angle{};                  // tcp_level only
};

/// The vision outcomes per log row (vis_outcome: -1 none, 0 passed, 1 accepted, 2 late, 3 far,
/// 4 invalid); rejected = late + far + invalid.
struct VisionOutcomes {
  std::array<int, 6> rows{};  // none, passed, accepted, late, far, invalid
  int rejected = 0;
};

/// Everything report.json holds, as computed from one run folder.
struct ErrorDecomposition {
  std::string run_dir;
  std::size_t rows = 0;
  double t_first_s = 0, t_last_s = 0;
  double tcp_offset_m = 0;  // Δh
  bool has_true_corners = false, has_vision = false, has_estimate = false;
  bool has_capture_times = false, has_outcomes = false;
  double offset_t_s = 0;  // the row the fixed offset is taken at
  std::array<Eigen::Vector3d, 2> offset_m;  // lower corner - actual TCP, [left, right]
  std::vector<Window> windows;              // those used to leave rows out
  std::array<Subset, kSubsetCount> subsets;
  std::vector<Difference> differences;      // (a) .. (g), then the two orientation ones
  double kpi1_from_log_m = std::numeric_limits<double>::quiet_NaN();
  nlohmann::json kpis;                      // the run's kpis.json, as read
  std::optional<VisionOutcomes> vision_outcomes;
  std::optional<double> robot_clipped_total;
  std::vector<std::string> notes;

  /// The difference named `key` (e.g. "e_tracking"), or nullptr.
  const Difference* Find(const std::string& key) const;
};

/// The corners a text or Markdown rendering shows (report.json always holds both).
enum class Corners { kLeft, kRight, kBoth };

/// "left", "right" or "both" -> Corners.
/// @throws InputError for any other word ("--corner X: expected left, right or both").
Corners ParseCorners(const std::string& word);

/// Reads the run folder and computes the decomposition; writes nothing.
/// @throws InputError (a missing or malformed run file, "FILE:LINE: ..." or "FILE: /pointer ...").
ErrorDecomposition DecomposeRun(const std::filesystem::path& dir);

/// report.json (format clothmpc-report/1).
nlohmann::json ToJson(const ErrorDecomposition& d);
/// report.md: the tables of `corners`, the definitions, the windows, KPI1 and the notes.
std::string ToMarkdown(const ErrorDecomposition& d, Corners corners);
/// The tables as `clothmpc report` prints them.
std::string ToText(const ErrorDecomposition& d, Corners corners);

/// Writes DIR/report.json and DIR/report.md (the corners of `corners`), each atomically.
/// @throws RuntimeError when writing fails.
void WriteReport(const std::filesystem::path& dir, const ErrorDecomposition& d, Corners corners);

/// The report of one run folder as `clothmpc report DIR --no-plot` writes it (report.json and
/// report.md, atomically), printing nothing; returns report.json's content.
/// @throws InputError, RuntimeError as DecomposeRun and WriteReport.
nlohmann::json WriteRunReport(const std::filesystem::path& dir);

}  // namespace clothmpc::report

#endif  // CLOTHMPC_REPORT_ERROR_DECOMPOSITION_H_
