#include "clothmpc/diagnose/locate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <utility>

#include <Eigen/Geometry>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/diagnose/stats.h"

namespace clothmpc::diagnose {
namespace {

using nlohmann::json;

// Central-difference velocity of a (channels x T) signal, one-sided at the ends.
Eigen::MatrixXd Velocity(const Eigen::MatrixXd& x, double dt) {
  const Eigen::Index T = x.cols();
  Eigen::MatrixXd v = Eigen::MatrixXd::Zero(x.rows(), T);
  if (T < 3) return v;
  for (Eigen::Index t = 1; t + 1 < T; ++t) v.col(t) = (x.col(t + 1) - x.col(t - 1)) / (2 * dt);
  v.col(0) = (x.col(1) - x.col(0)) / dt;
  v.col(T - 1) = (x.col(T - 1) - x.col(T - 2)) / dt;
  return v;
}

// Upper-corner midpoint of a 6 x T corner signal.
Eigen::MatrixXd Mid(const Eigen::MatrixXd& u) { return 0.5 * (u.topRows(3) + u.bottomRows(3)); }

// The swing: lower-corner midpoint minus upper-corner midpoint (3 x T) of a 3N x T matrix.
Eigen::MatrixXd Swing(const Eigen::MatrixXd& p, const mesh::Grid& g) {
  const int n = g.num_nodes();
  Eigen::MatrixXd s(3, p.cols());
  for (int a = 0; a < 3; ++a) {
    s.row(a) = 0.5 * (p.row(a * n + g.lower_left()) + p.row(a * n + g.lower_right())) -
               0.5 * (p.row(a * n + g.upper_left()) + p.row(a * n + g.upper_right()));
  }
  return s;
}

// The tangent along the row (towards higher columns) and along the column (towards higher
// rows) of node k of frame t, central differences inside, one-sided on the edges.
std::pair<Eigen::Vector3d, Eigen::Vector3d> Tangents(const Eigen::MatrixXd& p, const mesh::Grid& g, int k, Eigen::Index t) {
  const int n = g.num_nodes(), r = k / g.n_cols, c = k % g.n_cols;
  auto at = [&](int rr, int cc) {
    const int kk = rr * g.n_cols + cc;
    return Eigen::Vector3d(p(kk, t), p(n + kk, t), p(2 * n + kk, t));
  };
  return {at(r, std::min(c + 1, g.n_cols - 1)) - at(r, std::max(c - 1, 0)),
          at(std::min(r + 1, g.n_rows - 1), c) - at(std::max(r - 1, 0), c)};
}

Eigen::Vector3d Unit(const Eigen::Vector3d& v) {
  const double len = v.norm();
  return len > 0 ? Eigen::Vector3d(v / len) : Eigen::Vector3d::Zero();
}

// Unit normal of node k of frame t: row tangent x column tangent.
Eigen::Vector3d Normal(const Eigen::MatrixXd& p, const mesh::Grid& g, int k, Eigen::Index t) {
  const auto [tc, tr] = Tangents(p, g, k, t);
  return Unit(tc.cross(tr));
}

// Unit tangent of node k of frame t along its row: in the cloth's plane, sideways.
Eigen::Vector3d RowDirection(const Eigen::MatrixXd& p, const mesh::Grid& g, int k, Eigen::Index t) {
  return Unit(Tangents(p, g, k, t).first);
}

enum Phase { kStatic = 0, kConstantVelocity, kAcceleration, kDirectionChange, kNumPhases };
const char* kPhaseNames[kNumPhases] = {"static", "constant_velocity", "acceleration", "direction_change"};

// Phase of each frame from the driving corners' midpoint.
std::vector<int> Phases(const Eigen::MatrixXd& input, double dt) {
  const Eigen::MatrixXd mid = Mid(input);
  const Eigen::MatrixXd v = Velocity(mid, dt), a = Velocity(v, dt);
  const Eigen::Index T = mid.cols();
  const int k = std::max(1, static_cast<int>(std::lround(0.1 / dt)));
  constexpr double kStaticSpeed = 0.01, kStaticAccel = 0.2;  // m/s, m/s²: below the vision's noise
  std::vector<int> out(static_cast<size_t>(T), kConstantVelocity);
  for (Eigen::Index t = 0; t < T; ++t) {
    const double speed = v.col(t).norm(), accel = a.col(t).norm();
    const Eigen::Vector3d before = v.col(std::max<Eigen::Index>(0, t - k)), after = v.col(std::min(T - 1, t + k));
    const bool moving = std::max(before.norm(), after.norm()) >= kStaticSpeed;
    const bool turn = moving && before.norm() >= kStaticSpeed && after.norm() >= kStaticSpeed &&
                      before.dot(after) < std::cos(M_PI / 4) * before.norm() * after.norm();
    const bool reversal = moving && before.norm() >= kStaticSpeed && after.norm() >= kStaticSpeed && before.dot(after) < 0;
    if (speed < kStaticSpeed && accel < kStaticAccel) {
      out[static_cast<size_t>(t)] = kStatic;
    } else if (turn || reversal) {
      out[static_cast<size_t>(t)] = kDirectionChange;
    } else if (accel >= kStaticAccel) {
      out[static_cast<size_t>(t)] = kAcceleration;
    }
  }
  return out;
}

double Rms(double sum, double n) { return n > 0 ? std::sqrt(sum / n) : 0.0; }

// Rows of `m` (columns at times `from`) interpolated linearly at times `to`.
Eigen::MatrixXd Interpolate(const Eigen::MatrixXd& m, const std::vector<double>& from, const std::vector<double>& to) {
  recording::Track track;
  track.t_s = from;
  track.values = m.transpose();
  return runner::SampleTrack(track, to);
}

// Irregular frames brought to a uniform step (the median frame interval) for the features
// alone: velocities, phases, spectra and lags are defined on one. The scores and the decisions
// of name.cc use the frames as measured.
std::pair<Dataset, std::vector<runner::ReplayResult>> OnUniformGrid(const Dataset& data,
                                                                    const std::vector<runner::ReplayResult>& base) {
  Dataset uniform = data;
  std::vector<runner::ReplayResult> on_grid = base;
  const double dt = data.feature_step_s;
  for (size_t i = 0; i < base.size(); ++i) {
    const recording::Recording& r = data.recordings[i];
    uniform.recordings[i] = recording::Resample(r, dt, r.t_s.front(), r.t_s.back());
    const std::vector<double>& to = uniform.recordings[i].t_s;
    runner::ReplayResult& g = on_grid[i];
    g.real = Interpolate(base[i].real, base[i].t_s, to);
    g.model = Interpolate(base[i].model, base[i].t_s, to);
    g.input = Interpolate(base[i].input, base[i].t_s, to);
    g.t_s = to;
  }
  uniform.ts_s = dt;
  uniform.uniform_frames = true;
  return {std::move(uniform), std::move(on_grid)};
}

// The residual r = model - measured summed over the frames of every recording (the first frame
// of each is left out), with the velocity cross-correlations and the swing spectra.
struct ResidualSums {
  Eigen::VectorXd node_sq, row_sq;
  Eigen::Vector3d axis_sq = Eigen::Vector3d::Zero(), mean_r = Eigen::Vector3d::Zero();
  double total_sq = 0, normal_sq = 0, along_rows_sq = 0, upper_sq = 0;
  long frames = 0;
  double phase_sq[kNumPhases] = {0, 0, 0, 0};
  long phase_n[kNumPhases] = {0, 0, 0, 0};
  std::vector<double> rv_r, rv_v;
  int max_lag = 0;
  Eigen::VectorXd lag_sum, lag_ct_sum, lag_tm_sum;
  double amp_meas = 0, amp_model = 0;
};

ResidualSums StartSums(const mesh::Grid& g, double dt, Located& L) {
  ResidualSums s;
  s.node_sq = Eigen::VectorXd::Zero(g.num_nodes());
  s.row_sq = Eigen::VectorXd::Zero(g.n_rows);
  s.max_lag = std::max(2, static_cast<int>(std::lround(0.6 / dt)));  // lags up to 0.6 s (the real runs: 0.3 s and more)
  s.lag_sum = Eigen::VectorXd::Zero(2 * s.max_lag + 1);
  s.lag_ct_sum = s.lag_sum;
  s.lag_tm_sum = s.lag_sum;
  const double f_max = std::min(10.0, 0.45 / dt);
  const int nf = static_cast<int>(std::floor((f_max - 0.1) / 0.02)) + 1;
  L.frequencies_hz = Eigen::VectorXd::LinSpaced(nf, 0.1, 0.1 + 0.02 * (nf - 1));
  L.power_measured = L.power_model = L.power_residual = Eigen::VectorXd::Zero(nf);
  return s;
}

// Adds recording i (its base replay `rep`) to the sums; the first recording gives the heat map.
void AddRecording(const Dataset& data, size_t i, const runner::ReplayResult& rep, double dt, ResidualSums& s,
                  Located& L) {
  const mesh::Grid& g = data.grid;
  const int n = g.num_nodes();
  const Eigen::MatrixXd r = rep.model - rep.real;
  const Eigen::Index T = r.cols();
  const Eigen::MatrixXd v_real = Velocity(rep.real, dt), v_model = Velocity(rep.model, dt);
  const std::vector<int> phase = Phases(rep.input, dt);
  for (Eigen::Index t = 1; t < T; ++t) {
    double frame_sq = 0;
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d rk(r(k, t), r(n + k, t), r(2 * n + k, t));
      const double sq = rk.squaredNorm();
      s.node_sq[k] += sq;
      s.row_sq[k / g.n_cols] += sq;
      s.axis_sq += rk.cwiseAbs2();
      s.mean_r += rk;
      s.normal_sq += std::pow(rk.dot(Normal(rep.real, g, k, t)), 2);
      s.along_rows_sq += std::pow(rk.dot(RowDirection(rep.real, g, k, t)), 2);
      if (k == g.upper_left() || k == g.upper_right()) s.upper_sq += sq;
      frame_sq += sq;
      for (int a = 0; a < 3; ++a) {
        s.rv_r.push_back(rk[a]);
        s.rv_v.push_back(v_real(a * n + k, t));
      }
    }
    s.total_sq += frame_sq;
    s.phase_sq[phase[static_cast<size_t>(t)]] += frame_sq / n;
    ++s.phase_n[phase[static_cast<size_t>(t)]];
    ++s.frames;
  }
  s.lag_sum += CrossCorrelation(v_real, v_model, s.max_lag) * static_cast<double>(T);
  if (data.all_have_tcp && data.all_have_grasp) {
    const Eigen::MatrixXd cmd = runner::DrivingCorners(data.recordings[i], runner::Drive::kCommand);
    const Eigen::MatrixXd tcp = runner::DrivingCorners(data.recordings[i], runner::Drive::kTcp, data.tcp_offset_m);
    const Eigen::MatrixXd upper = runner::DrivingCorners(data.recordings[i], runner::Drive::kMesh);
    s.lag_ct_sum += CrossCorrelation(Velocity(tcp, dt), Velocity(cmd, dt), s.max_lag) * static_cast<double>(T);
    s.lag_tm_sum += CrossCorrelation(Velocity(upper, dt), Velocity(tcp, dt), s.max_lag) * static_cast<double>(T);
  }
  const Eigen::MatrixXd sw_real = Swing(rep.real, g), sw_model = Swing(rep.model, g);
  L.power_measured += PowerSpectrum(sw_real, dt, L.frequencies_hz);
  L.power_model += PowerSpectrum(sw_model, dt, L.frequencies_hz);
  L.power_residual += PowerSpectrum(r, dt, L.frequencies_hz) / n;
  s.amp_meas += (sw_real.colwise() - sw_real.rowwise().mean()).squaredNorm();
  s.amp_model += (sw_model.colwise() - sw_model.rowwise().mean()).squaredNorm();
  if (i == 0) {
    L.heatmap.resize(n, T);
    for (Eigen::Index t = 0; t < T; ++t) {
      for (int k = 0; k < n; ++k) L.heatmap(k, t) = Eigen::Vector3d(r(k, t), r(n + k, t), r(2 * n + k, t)).norm();
    }
    L.heatmap_t_s = rep.t_s;
  }
}

// What the features are decided on, from the sums (each also written into the summary).
struct Measures {
  double rmse = 0, upper_rmse = 0, vertical = 0, normal = 0, along_rows = 0, offset_share = 0;
  Eigen::Vector3d mean_r = Eigen::Vector3d::Zero();
  double spearman = 0, hem = 0;
  double phase_rmse[kNumPhases] = {0, 0, 0, 0};
  long phase_n[kNumPhases] = {0, 0, 0, 0};
  double moving_rmse = 0, turn_rmse = 0, vel_corr = 0, amp_ratio = 1;
  SpectralPeak measured, model;
};

// The residual's pattern: per axis, node and row, its direction, offset and growth with the
// distance from the grasp, per phase of the grasp's motion.
void SummarisePattern(const Dataset& data, ResidualSums& s, Located& L, Measures& m) {
  const mesh::Grid& g = data.grid;
  const int n = g.num_nodes();
  const long frames = s.frames;
  const double mse = frames > 0 ? s.total_sq / (static_cast<double>(frames) * n) : 0.0;
  m.rmse = std::sqrt(mse);
  json& j = L.summary;
  j["mesh_rmse_m"] = m.rmse;
  j["noise_sigma_m"] = data.noise_sigma_m;
  j["axis_rmse_m"] = {{"x", Rms(s.axis_sq[0], frames * n)}, {"y", Rms(s.axis_sq[1], frames * n)}, {"z", Rms(s.axis_sq[2], frames * n)}};
  std::vector<double> node_rmse(static_cast<size_t>(n)), row_rmse(static_cast<size_t>(g.n_rows));
  for (int k = 0; k < n; ++k) node_rmse[static_cast<size_t>(k)] = Rms(s.node_sq[k], frames);
  for (int r = 0; r < g.n_rows; ++r) row_rmse[static_cast<size_t>(r)] = Rms(s.row_sq[r], static_cast<double>(frames) * g.n_cols);
  j["node_rmse_m"] = node_rmse;
  j["row_rmse_m_bottom_to_top"] = row_rmse;
  m.upper_rmse = Rms(s.upper_sq, 2.0 * frames);
  j["upper_corner_rmse_m"] = m.upper_rmse;
  m.vertical = s.total_sq > 0 ? s.axis_sq[2] / s.total_sq : 0;
  m.normal = s.total_sq > 0 ? s.normal_sq / s.total_sq : 0;
  m.along_rows = s.total_sq > 0 ? s.along_rows_sq / s.total_sq : 0;
  j["vertical_share"] = m.vertical;
  j["normal_share"] = m.normal;
  j["along_rows_share"] = m.along_rows;
  s.mean_r /= std::max(1.0, static_cast<double>(frames) * n);
  m.mean_r = s.mean_r;
  m.offset_share = mse > 0 ? s.mean_r.squaredNorm() / mse : 0;
  j["mean_residual_m"] = {s.mean_r[0], s.mean_r[1], s.mean_r[2]};
  j["uniform_offset_share"] = m.offset_share;
  Eigen::VectorXd dist(g.n_rows), rr(g.n_rows);
  for (int r = 0; r < g.n_rows; ++r) dist[r] = g.n_rows - 1 - r, rr[r] = row_rmse[static_cast<size_t>(r)];
  m.spearman = SpearmanCorrelation(dist, rr);
  j["row_rmse_vs_distance_spearman"] = m.spearman;
  m.hem = g.n_rows >= 2 && row_rmse[1] > 0 ? row_rmse[0] / row_rmse[1] : 0;
  j["hem_ratio"] = m.hem;
  json ph = json::object();
  for (int p = 0; p < kNumPhases; ++p) {
    m.phase_rmse[p] = Rms(s.phase_sq[p], static_cast<double>(s.phase_n[p]));
    m.phase_n[p] = s.phase_n[p];
    ph[kPhaseNames[p]] = {{"rmse_m", m.phase_rmse[p]}, {"frames", s.phase_n[p]}};
  }
  j["phases"] = ph;
  m.moving_rmse = Rms(s.phase_sq[1] + s.phase_sq[2] + s.phase_sq[3], static_cast<double>(s.phase_n[1] + s.phase_n[2] + s.phase_n[3]));
  m.turn_rmse = Rms(s.phase_sq[2] + s.phase_sq[3], static_cast<double>(s.phase_n[2] + s.phase_n[3]));
}

// The residual in time: its correlation with the velocity, the lags, the swing's spectrum.
void SummariseDynamics(const Dataset& data, const ResidualSums& s, const std::vector<runner::ReplayResult>& base,
                       double dt, Located& L, Measures& m) {
  json& j = L.summary;
  const Eigen::VectorXd vr = Eigen::Map<const Eigen::VectorXd>(s.rv_r.data(), static_cast<Eigen::Index>(s.rv_r.size()));
  const Eigen::VectorXd vv = Eigen::Map<const Eigen::VectorXd>(s.rv_v.data(), static_cast<Eigen::Index>(s.rv_v.size()));
  m.vel_corr = Correlation(vr, vv);
  j["velocity_correlation"] = m.vel_corr;
  // Lag (> 0: the measurement trails the model).
  double total_T = 0;
  for (const auto& rep : base) total_T += static_cast<double>(rep.real.cols());
  const int max_lag = s.max_lag;
  L.lag_curve = s.lag_sum / total_T;
  L.lag_curve_s = Eigen::VectorXd::LinSpaced(2 * max_lag + 1, -max_lag * dt, max_lag * dt);
  L.lag_s = PeakLag(L.lag_curve, max_lag) * dt;
  j["lag_s"] = L.lag_s;
  j["lag_correlation_at_0"] = L.lag_curve[max_lag];
  j["lag_correlation_at_peak"] = L.lag_curve.maxCoeff();
  if (data.all_have_tcp && data.all_have_grasp) {
    L.has_tcp_lags = true;
    L.lag_command_to_tcp_s = PeakLag(s.lag_ct_sum / total_T, max_lag) * dt;
    L.lag_tcp_to_mesh_s = PeakLag(s.lag_tm_sum / total_T, max_lag) * dt;
    j["lag_command_to_tcp_s"] = L.lag_command_to_tcp_s;
    j["lag_tcp_to_mesh_s"] = L.lag_tcp_to_mesh_s;
  }
  m.measured = Peak(L.power_measured, L.frequencies_hz);
  m.model = Peak(L.power_model, L.frequencies_hz);
  m.amp_ratio = s.amp_model > 0 ? std::sqrt(s.amp_meas / s.amp_model) : 1.0;
  j["swing"] = {{"measured_frequency_hz", m.measured.frequency_hz}, {"model_frequency_hz", m.model.frequency_hz},
                {"measured_damping_ratio", m.measured.damping_ratio}, {"model_damping_ratio", m.model.damping_ratio},
                {"amplitude_ratio_measured_to_model", m.amp_ratio}};
}

// Each located feature (locate.h) against its threshold, with the numbers that decided it.
void FlagFeatures(const Dataset& data, const Measures& m, double dt, const FeatureThresholds& th, Located& L) {
  json& s = L.summary;
  auto flag = [&](const std::string& name, bool on, const std::string& why) {
    s["features"][name] = {{"present", on}, {"why", why}};
    if (on) L.present.insert(name);
  };
  const double rmse = m.rmse, upper_rmse = m.upper_rmse;
  const SpectralPeak& pm = m.measured;
  const SpectralPeak& pmod = m.model;
  char buf[256];
  const bool gap = rmse > 2 * data.noise_sigma_m;  // nothing to locate within the noise
  std::snprintf(buf, sizeof(buf), "peak of the velocity cross-correlation at %+.1f ms (threshold %.1f ms)", L.lag_s * 1e3,
                std::max(th.lag_min_s, dt / 2) * 1e3);
  // Only a measurement that trails the model is a delay or a latency; a lead is reported, not flagged.
  flag("lag", gap && L.lag_s >= std::max(th.lag_min_s, dt / 2), buf);
  std::snprintf(buf, sizeof(buf), "upper-corner RMSE %.2f mm = %.2f of the mesh RMSE", upper_rmse * 1e3, rmse > 0 ? upper_rmse / rmse : 0);
  flag("grasp_residual", gap && upper_rmse >= th.grasp_residual_ratio * rmse && upper_rmse > 2 * data.noise_sigma_m, buf);
  std::snprintf(buf, sizeof(buf), "corr(residual, velocity) = %.2f", m.vel_corr);
  flag("velocity_correlation", gap && std::abs(m.vel_corr) >= th.velocity_correlation, buf);
  const double df = pmod.frequency_hz > 0 ? (pm.frequency_hz - pmod.frequency_hz) / pmod.frequency_hz : 0;
  std::snprintf(buf, sizeof(buf), "swing at %.2f Hz measured vs %.2f Hz model (%+.0f %%)", pm.frequency_hz, pmod.frequency_hz, df * 100);
  flag("frequency", gap && std::abs(df) >= th.frequency_shift, buf);
  const double zmax = std::max(pm.damping_ratio, pmod.damping_ratio);
  const double dz = zmax > 0 ? (pm.damping_ratio - pmod.damping_ratio) / zmax : 0;
  std::snprintf(buf, sizeof(buf), "damping ratio %.3f measured vs %.3f model; swing amplitude ratio %.2f", pm.damping_ratio,
                pmod.damping_ratio, m.amp_ratio);
  flag("damping", gap && (std::abs(dz) >= th.damping_change || m.amp_ratio < 1 - th.damping_change / 2), buf);
  std::snprintf(buf, sizeof(buf), "%.0f %% of the residual energy is vertical", m.vertical * 100);
  flag("vertical", gap && m.vertical >= th.vertical_share, buf);
  std::snprintf(buf, sizeof(buf), "%.0f %% of the residual energy is along the cloth normal", m.normal * 100);
  flag("normal", gap && m.normal >= th.normal_share, buf);
  // Sideways in the cloth's plane: what its quads shearing (or not) changes when the grasp
  // moves along the rows; forces along the normal and loads along the columns do not.
  std::snprintf(buf, sizeof(buf), "%.0f %% of the residual energy is along the cloth's rows (sideways in its plane)", m.along_rows * 100);
  flag("along_rows", gap && m.along_rows >= th.along_rows_share, buf);
  std::snprintf(buf, sizeof(buf), "the mean residual (%.1f, %.1f, %.1f) mm carries %.0f %% of the energy", m.mean_r[0] * 1e3,
                m.mean_r[1] * 1e3, m.mean_r[2] * 1e3, m.offset_share * 100);
  flag("uniform_offset", gap && m.offset_share >= th.uniform_offset_share, buf);
  std::snprintf(buf, sizeof(buf), "static RMSE %.2f mm vs moving %.2f mm", m.phase_rmse[kStatic] * 1e3, m.moving_rmse * 1e3);
  flag("static_offset", gap && m.phase_n[kStatic] > 0 && m.moving_rmse > 0 && m.phase_rmse[kStatic] >= th.static_ratio * m.moving_rmse, buf);
  std::snprintf(buf, sizeof(buf), "Spearman(row distance from the grasp, row RMSE) = %.2f", m.spearman);
  flag("grows_with_distance", gap && m.spearman >= th.distance_spearman, buf);
  std::snprintf(buf, sizeof(buf), "bottom row RMSE / next row = %.2f", m.hem);
  flag("hem", gap && m.hem >= th.hem_ratio, buf);
  std::snprintf(buf, sizeof(buf), "acceleration + direction-change RMSE %.2f mm vs constant velocity %.2f mm", m.turn_rmse * 1e3,
                m.phase_rmse[kConstantVelocity] * 1e3);
  flag("acceleration_phase", gap && m.phase_n[kConstantVelocity] > 0 && m.turn_rmse >= th.acceleration_ratio * m.phase_rmse[kConstantVelocity], buf);
}

}  // namespace

Located Locate(const Dataset& data, const std::vector<runner::ReplayResult>& base, const FeatureThresholds& th) {
  if (!data.uniform_frames) {
    const auto [uniform, on_grid] = OnUniformGrid(data, base);
    return Locate(uniform, on_grid, th);
  }
  Located L;
  const double dt = data.ts_s;
  ResidualSums sums = StartSums(data.grid, dt, L);
  for (size_t i = 0; i < base.size(); ++i) AddRecording(data, i, base[i], dt, sums, L);
  Measures m;
  SummarisePattern(data, sums, L, m);
  SummariseDynamics(data, sums, base, dt, L, m);
  FlagFeatures(data, m, dt, th, L);
  return L;
}

void WriteLocateData(const std::filesystem::path& dir, const std::string& prefix, const Located& l) {
  std::ostringstream h;
  char buf[64];
  h << "t_s";
  for (Eigen::Index k = 0; k < l.heatmap.rows(); ++k) h << ",node" << k << "_m";
  h << "\n";
  for (Eigen::Index t = 0; t < l.heatmap.cols(); ++t) {
    std::snprintf(buf, sizeof(buf), "%.6f", l.heatmap_t_s[static_cast<size_t>(t)]);
    h << buf;
    for (Eigen::Index k = 0; k < l.heatmap.rows(); ++k) {
      std::snprintf(buf, sizeof(buf), ",%.6g", l.heatmap(k, t));
      h << buf;
    }
    h << "\n";
  }
  WriteFileAtomically(dir / (prefix + "heatmap.csv"), h.str());
  std::ostringstream sp;
  sp << "frequency_hz,measured_swing_power,model_swing_power,residual_power\n";
  for (Eigen::Index k = 0; k < l.frequencies_hz.size(); ++k) {
    std::snprintf(buf, sizeof(buf), "%.4f,", l.frequencies_hz[k]);
    sp << buf << l.power_measured[k] << "," << l.power_model[k] << "," << l.power_residual[k] << "\n";
  }
  WriteFileAtomically(dir / (prefix + "spectra.csv"), sp.str());
  std::ostringstream lg;
  lg << "lag_s,correlation\n";
  for (Eigen::Index k = 0; k < l.lag_curve.size(); ++k) lg << l.lag_curve_s[k] << "," << l.lag_curve[k] << "\n";
  WriteFileAtomically(dir / (prefix + "lag.csv"), lg.str());
}

std::string LocateText(const Located& l) {
  const nlohmann::json& s = l.summary;
  std::ostringstream o;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "  mesh RMSE %.2f mm (noise floor sigma %.2f mm per coordinate); per axis x %.2f y %.2f z %.2f mm\n",
                s["mesh_rmse_m"].get<double>() * 1e3, s["noise_sigma_m"].get<double>() * 1e3, s["axis_rmse_m"]["x"].get<double>() * 1e3,
                s["axis_rmse_m"]["y"].get<double>() * 1e3, s["axis_rmse_m"]["z"].get<double>() * 1e3);
  o << buf << "  rows bottom->top RMSE mm:";
  for (const auto& v : s["row_rmse_m_bottom_to_top"]) {
    std::snprintf(buf, sizeof(buf), " %.2f", v.get<double>() * 1e3);
    o << buf;
  }
  o << "\n  phases RMSE mm:";
  for (const char* p : kPhaseNames) {
    std::snprintf(buf, sizeof(buf), " %s %.2f (%ld frames)", p, s["phases"][p]["rmse_m"].get<double>() * 1e3,
                  s["phases"][p]["frames"].get<long>());
    o << buf;
  }
  const auto& sw = s["swing"];
  std::snprintf(buf, sizeof(buf), "\n  swing: measured %.2f Hz (zeta %.3f), model %.2f Hz (zeta %.3f), amplitude ratio %.2f; lag %+.1f ms",
                sw["measured_frequency_hz"].get<double>(), sw["measured_damping_ratio"].get<double>(),
                sw["model_frequency_hz"].get<double>(), sw["model_damping_ratio"].get<double>(),
                sw["amplitude_ratio_measured_to_model"].get<double>(), l.lag_s * 1e3);
  o << buf;
  if (l.has_tcp_lags) {
    std::snprintf(buf, sizeof(buf), " (command->TCP %+.1f ms, TCP->mesh %+.1f ms)", l.lag_command_to_tcp_s * 1e3, l.lag_tcp_to_mesh_s * 1e3);
    o << buf;
  }
  o << "\n  features present:";
  if (l.present.empty()) o << " none";
  for (const std::string& f : l.present) o << " " << f;
  o << "\n";
  return o.str();
}

}  // namespace clothmpc::diagnose
