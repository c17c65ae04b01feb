// Locate (docs/discrepancy.md, step 2): where the base model and the measurement disagree. Residual
// r = model - measured per node, per axis, per phase of the grasp's motion (static, constant
// velocity, acceleration, direction change), in frequency (the swing's dominant frequency and
// damping, measured vs model), in time (the lag by cross-correlation), its correlation with
// the velocity, its share along the cloth normal, the vertical and the cloth's rows, and its
// node pattern. Each is turned into a named feature that the candidate effects predict
// (candidates.json).
#ifndef CLOTHMPC_DIAGNOSE_LOCATE_H_
#define CLOTHMPC_DIAGNOSE_LOCATE_H_

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/diagnose/dataset.h"

namespace clothmpc::diagnose {

/// Thresholds of the features (the names candidates.json uses in "predicts").
struct FeatureThresholds {
  double lag_min_s = 0.005;             ///< "lag": |lag| >= max(this, Ts/2)
  double grasp_residual_ratio = 0.5;    ///< "grasp_residual": upper-corner RMSE / mesh RMSE
  double velocity_correlation = 0.3;    ///< "velocity_correlation": |corr(r, v)|
  double frequency_shift = 0.03;        ///< "frequency": |f_meas - f_model| / f_model
  double damping_change = 0.25;         ///< "damping": |ζ_meas - ζ_model| / max ζ, or amplitude ratio < 1 - this
  double vertical_share = 0.5;          ///< "vertical": z share of the residual energy
  double normal_share = 0.6;            ///< "normal": share along the cloth normal
  double along_rows_share = 0.6;        ///< "along_rows": share along the cloth's rows (sideways in its plane)
  double uniform_offset_share = 0.3;    ///< "uniform_offset": |mean r|² / mean |r|²
  double static_ratio = 0.5;            ///< "static_offset": static RMSE / moving RMSE
  double distance_spearman = 0.8;       ///< "grows_with_distance": Spearman(row from top, row RMSE)
  double hem_ratio = 1.5;               ///< "hem": bottom-row RMSE / next row's
  double acceleration_ratio = 1.5;      ///< "acceleration_phase": accel+turn RMSE / constant-velocity RMSE
};

struct Located {
  nlohmann::json summary;           ///< every number, the flags, in words where useful
  std::set<std::string> present;    ///< the features found
  double lag_s = 0;                 ///< measured trails the model by this (> 0)
  double lag_command_to_tcp_s = 0;  ///< with tcp.csv on every recording
  double lag_tcp_to_mesh_s = 0;
  bool has_tcp_lags = false;
  // For the plots: the first recording's residual |r| per node and frame (N x T) and times,
  // the spectra and the lag curve.
  Eigen::MatrixXd heatmap;
  std::vector<double> heatmap_t_s;
  Eigen::VectorXd frequencies_hz, power_measured, power_model, power_residual;
  Eigen::VectorXd lag_curve_s, lag_curve;
};

Located Locate(const Dataset& data, const std::vector<runner::ReplayResult>& base,
               const FeatureThresholds& thresholds = {});

/// Writes the plot data (heatmap.csv, spectra.csv, lag.csv) atomically into `dir`, with the
/// given file prefix (e.g. "round1_").
void WriteLocateData(const std::filesystem::path& dir, const std::string& prefix, const Located& l);

/// A short table of the located disagreement, for stdout.
std::string LocateText(const Located& l);

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_LOCATE_H_
