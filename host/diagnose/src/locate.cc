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

}  // namespace

Located Locate(const Dataset& data, const std::vector<runner::ReplayResult>& base, const FeatureThresholds& th) {
  if (!data.uniform_frames) {
    // The features (velocities, phases, spectra, lags) are defined on a uniform step: irregular
    // frames are brought to one (the median frame interval) for them alone. The scores and the
    // decisions of name.cc use the frames as measured.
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
    return Locate(uniform, on_grid, th);
  }
  Located L;
  const mesh::Grid& g = data.grid;
  const int n = g.num_nodes();
  const double dt = data.ts_s;
  Eigen::VectorXd node_sq = Eigen::VectorXd::Zero(n), row_sq = Eigen::VectorXd::Zero(g.n_rows);
  Eigen::Vector3d axis_sq = Eigen::Vector3d::Zero(), mean_r = Eigen::Vector3d::Zero();
  double total_sq = 0, normal_sq = 0, along_rows_sq = 0, upper_sq = 0;
  long frames = 0;
  double phase_sq[kNumPhases] = {0, 0, 0, 0};
  long phase_n[kNumPhases] = {0, 0, 0, 0};
  Eigen::VectorXd all_r, all_v;
  std::vector<double> rv_r, rv_v;
  const int max_lag = std::max(2, static_cast<int>(std::lround(0.6 / dt)));  // lags up to 0.6 s (the real runs: 0.3 s and more)
  Eigen::VectorXd lag_sum = Eigen::VectorXd::Zero(2 * max_lag + 1), lag_ct_sum = lag_sum, lag_tm_sum = lag_sum;
  const double f_max = std::min(10.0, 0.45 / dt);
  const int nf = static_cast<int>(std::floor((f_max - 0.1) / 0.02)) + 1;
  L.frequencies_hz = Eigen::VectorXd::LinSpaced(nf, 0.1, 0.1 + 0.02 * (nf - 1));
  L.power_measured = L.power_model = L.power_residual = Eigen::VectorXd::Zero(nf);
  double amp_meas = 0, amp_model = 0;
  for (size_t i = 0; i < base.size(); ++i) {
    const runner::ReplayResult& rep = base[i];
    const Eigen::MatrixXd r = rep.model - rep.real;
    const Eigen::Index T = r.cols();
    const Eigen::MatrixXd v_real = Velocity(rep.real, dt), v_model = Velocity(rep.model, dt);
    const std::vector<int> phase = Phases(rep.input, dt);
    for (Eigen::Index t = 1; t < T; ++t) {
      double frame_sq = 0;
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d rk(r(k, t), r(n + k, t), r(2 * n + k, t));
        const double s = rk.squaredNorm();
        node_sq[k] += s;
        row_sq[k / g.n_cols] += s;
        axis_sq += rk.cwiseAbs2();
        mean_r += rk;
        normal_sq += std::pow(rk.dot(Normal(rep.real, g, k, t)), 2);
        along_rows_sq += std::pow(rk.dot(RowDirection(rep.real, g, k, t)), 2);
        if (k == g.upper_left() || k == g.upper_right()) upper_sq += s;
        frame_sq += s;
        for (int a = 0; a < 3; ++a) {
          rv_r.push_back(rk[a]);
          rv_v.push_back(v_real(a * n + k, t));
        }
      }
      total_sq += frame_sq;
      phase_sq[phase[static_cast<size_t>(t)]] += frame_sq / n;
      ++phase_n[phase[static_cast<size_t>(t)]];
      ++frames;
    }
    lag_sum += CrossCorrelation(v_real, v_model, max_lag) * static_cast<double>(T);
    if (data.all_have_tcp) {
      const Eigen::MatrixXd cmd = runner::DrivingCorners(data.recordings[i], runner::Drive::kCommand);
      const Eigen::MatrixXd tcp = runner::DrivingCorners(data.recordings[i], runner::Drive::kTcp, data.tcp_offset_m);
      const Eigen::MatrixXd upper = runner::DrivingCorners(data.recordings[i], runner::Drive::kMesh);
      lag_ct_sum += CrossCorrelation(Velocity(tcp, dt), Velocity(cmd, dt), max_lag) * static_cast<double>(T);
      lag_tm_sum += CrossCorrelation(Velocity(upper, dt), Velocity(tcp, dt), max_lag) * static_cast<double>(T);
    }
    const Eigen::MatrixXd sw_real = Swing(rep.real, g), sw_model = Swing(rep.model, g);
    L.power_measured += PowerSpectrum(sw_real, dt, L.frequencies_hz);
    L.power_model += PowerSpectrum(sw_model, dt, L.frequencies_hz);
    L.power_residual += PowerSpectrum(r, dt, L.frequencies_hz) / n;
    amp_meas += (sw_real.colwise() - sw_real.rowwise().mean()).squaredNorm();
    amp_model += (sw_model.colwise() - sw_model.rowwise().mean()).squaredNorm();
    if (i == 0) {
      L.heatmap.resize(n, T);
      for (Eigen::Index t = 0; t < T; ++t) {
        for (int k = 0; k < n; ++k) L.heatmap(k, t) = Eigen::Vector3d(r(k, t), r(n + k, t), r(2 * n + k, t)).norm();
      }
      L.heatmap_t_s = rep.t_s;
    }
  }
  const double mse = frames > 0 ? total_sq / (static_cast<double>(frames) * n) : 0.0;
  const double rmse = std::sqrt(mse);
  json& s = L.summary;
  s["mesh_rmse_m"] = rmse;
  s["noise_sigma_m"] = data.noise_sigma_m;
  // Per axis and node pattern.
  s["axis_rmse_m"] = {{"x", Rms(axis_sq[0], frames * n)}, {"y", Rms(axis_sq[1], frames * n)}, {"z", Rms(axis_sq[2], frames * n)}};
  std::vector<double> node_rmse(static_cast<size_t>(n)), row_rmse(static_cast<size_t>(g.n_rows));
  for (int k = 0; k < n; ++k) node_rmse[static_cast<size_t>(k)] = Rms(node_sq[k], frames);
  for (int r = 0; r < g.n_rows; ++r) row_rmse[static_cast<size_t>(r)] = Rms(row_sq[r], static_cast<double>(frames) * g.n_cols);
  s["node_rmse_m"] = node_rmse;
  s["row_rmse_m_bottom_to_top"] = row_rmse;
  const double upper_rmse = Rms(upper_sq, 2.0 * frames);
  s["upper_corner_rmse_m"] = upper_rmse;
  const double vertical = total_sq > 0 ? axis_sq[2] / total_sq : 0, normal = total_sq > 0 ? normal_sq / total_sq : 0;
  const double along_rows = total_sq > 0 ? along_rows_sq / total_sq : 0;
  s["vertical_share"] = vertical;
  s["normal_share"] = normal;
  s["along_rows_share"] = along_rows;
  mean_r /= std::max(1.0, static_cast<double>(frames) * n);
  const double offset_share = mse > 0 ? mean_r.squaredNorm() / mse : 0;
  s["mean_residual_m"] = {mean_r[0], mean_r[1], mean_r[2]};
  s["uniform_offset_share"] = offset_share;
  Eigen::VectorXd dist(g.n_rows), rr(g.n_rows);
  for (int r = 0; r < g.n_rows; ++r) dist[r] = g.n_rows - 1 - r, rr[r] = row_rmse[static_cast<size_t>(r)];
  const double spearman = SpearmanCorrelation(dist, rr);
  s["row_rmse_vs_distance_spearman"] = spearman;
  const double hem = g.n_rows >= 2 && row_rmse[1] > 0 ? row_rmse[0] / row_rmse[1] : 0;
  s["hem_ratio"] = hem;
  // Phases.
  json ph = json::object();
  double phase_rmse[kNumPhases];
  for (int p = 0; p < kNumPhases; ++p) {
    phase_rmse[p] = Rms(phase_sq[p], static_cast<double>(phase_n[p]));
    ph[kPhaseNames[p]] = {{"rmse_m", phase_rmse[p]}, {"frames", phase_n[p]}};
  }
  s["phases"] = ph;
  const double moving_rmse = Rms(phase_sq[1] + phase_sq[2] + phase_sq[3], static_cast<double>(phase_n[1] + phase_n[2] + phase_n[3]));
  const double turn_rmse = Rms(phase_sq[2] + phase_sq[3], static_cast<double>(phase_n[2] + phase_n[3]));
  // Velocity correlation.
  const Eigen::VectorXd vr = Eigen::Map<const Eigen::VectorXd>(rv_r.data(), static_cast<Eigen::Index>(rv_r.size()));
  const Eigen::VectorXd vv = Eigen::Map<const Eigen::VectorXd>(rv_v.data(), static_cast<Eigen::Index>(rv_v.size()));
  const double vel_corr = Correlation(vr, vv);
  s["velocity_correlation"] = vel_corr;
  // Lag (> 0: the measurement trails the model).
  double total_T = 0;
  for (const auto& rep : base) total_T += static_cast<double>(rep.real.cols());
  L.lag_curve = lag_sum / total_T;
  L.lag_curve_s = Eigen::VectorXd::LinSpaced(2 * max_lag + 1, -max_lag * dt, max_lag * dt);
  L.lag_s = PeakLag(L.lag_curve, max_lag) * dt;
  s["lag_s"] = L.lag_s;
  s["lag_correlation_at_0"] = L.lag_curve[max_lag];
  s["lag_correlation_at_peak"] = L.lag_curve.maxCoeff();
  if (data.all_have_tcp) {
    L.has_tcp_lags = true;
    L.lag_command_to_tcp_s = PeakLag(lag_ct_sum / total_T, max_lag) * dt;
    L.lag_tcp_to_mesh_s = PeakLag(lag_tm_sum / total_T, max_lag) * dt;
    s["lag_command_to_tcp_s"] = L.lag_command_to_tcp_s;
    s["lag_tcp_to_mesh_s"] = L.lag_tcp_to_mesh_s;
  }
  // Spectrum of the swing.
  const SpectralPeak pm = Peak(L.power_measured, L.frequencies_hz), pmod = Peak(L.power_model, L.frequencies_hz);
  const double amp_ratio = amp_model > 0 ? std::sqrt(amp_meas / amp_model) : 1.0;
  s["swing"] = {{"measured_frequency_hz", pm.frequency_hz}, {"model_frequency_hz", pmod.frequency_hz},
                {"measured_damping_ratio", pm.damping_ratio}, {"model_damping_ratio", pmod.damping_ratio},
                {"amplitude_ratio_measured_to_model", amp_ratio}};
  // The features.
  auto flag = [&](const std::string& name, bool on, const std::string& why) {
    s["features"][name] = {{"present", on}, {"why", why}};
    if (on) L.present.insert(name);
  };
  char buf[256];
  const bool gap = rmse > 2 * data.noise_sigma_m;  // nothing to locate within the noise
  std::snprintf(buf, sizeof(buf), "peak of the velocity cross-correlation at %+.1f ms (threshold %.1f ms)", L.lag_s * 1e3,
                std::max(th.lag_min_s, dt / 2) * 1e3);
  // Only a measurement that trails the model is a delay or a latency; a lead is reported, not flagged.
  flag("lag", gap && L.lag_s >= std::max(th.lag_min_s, dt / 2), buf);
  std::snprintf(buf, sizeof(buf), "upper-corner RMSE %.2f mm = %.2f of the mesh RMSE", upper_rmse * 1e3, rmse > 0 ? upper_rmse / rmse : 0);
  flag("grasp_residual", gap && upper_rmse >= th.grasp_residual_ratio * rmse && upper_rmse > 2 * data.noise_sigma_m, buf);
  std::snprintf(buf, sizeof(buf), "corr(residual, velocity) = %.2f", vel_corr);
  flag("velocity_correlation", gap && std::abs(vel_corr) >= th.velocity_correlation, buf);
  const double df = pmod.frequency_hz > 0 ? (pm.frequency_hz - pmod.frequency_hz) / pmod.frequency_hz : 0;
  std::snprintf(buf, sizeof(buf), "swing at %.2f Hz measured vs %.2f Hz model (%+.0f %%)", pm.frequency_hz, pmod.frequency_hz, df * 100);
  flag("frequency", gap && std::abs(df) >= th.frequency_shift, buf);
  const double zmax = std::max(pm.damping_ratio, pmod.damping_ratio);
  const double dz = zmax > 0 ? (pm.damping_ratio - pmod.damping_ratio) / zmax : 0;
  std::snprintf(buf, sizeof(buf), "damping ratio %.3f measured vs %.3f model; swing amplitude ratio %.2f", pm.damping_ratio,
                pmod.damping_ratio, amp_ratio);
  flag("damping", gap && (std::abs(dz) >= th.damping_change || amp_ratio < 1 - th.damping_change / 2), buf);
  std::snprintf(buf, sizeof(buf), "%.0f %% of the residual energy is vertical", vertical * 100);
  flag("vertical", gap && vertical >= th.vertical_share, buf);
  std::snprintf(buf, sizeof(buf), "%.0f %% of the residual energy is along the cloth normal", normal * 100);
  flag("normal", gap && normal >= th.normal_share, buf);
  // Sideways in the cloth's plane: what its quads shearing (or not) changes when the grasp
  // moves along the rows; forces along the normal and loads along the columns do not.
  std::snprintf(buf, sizeof(buf), "%.0f %% of the residual energy is along the cloth's rows (sideways in its plane)", along_rows * 100);
  flag("along_rows", gap && along_rows >= th.along_rows_share, buf);
  std::snprintf(buf, sizeof(buf), "the mean residual (%.1f, %.1f, %.1f) mm carries %.0f %% of the energy", mean_r[0] * 1e3,
                mean_r[1] * 1e3, mean_r[2] * 1e3, offset_share * 100);
  flag("uniform_offset", gap && offset_share >= th.uniform_offset_share, buf);
  std::snprintf(buf, sizeof(buf), "static RMSE %.2f mm vs moving %.2f mm", phase_rmse[kStatic] * 1e3, moving_rmse * 1e3);
  flag("static_offset", gap && phase_n[kStatic] > 0 && moving_rmse > 0 && phase_rmse[kStatic] >= th.static_ratio * moving_rmse, buf);
  std::snprintf(buf, sizeof(buf), "Spearman(row distance from the grasp, row RMSE) = %.2f", spearman);
  flag("grows_with_distance", gap && spearman >= th.distance_spearman, buf);
  std::snprintf(buf, sizeof(buf), "bottom row RMSE / next row = %.2f", hem);
  flag("hem", gap && hem >= th.hem_ratio, buf);
  std::snprintf(buf, sizeof(buf), "acceleration + direction-change RMSE %.2f mm vs constant velocity %.2f mm", turn_rmse * 1e3,
                phase_rmse[kConstantVelocity] * 1e3);
  flag("acceleration_phase", gap && phase_n[kConstantVelocity] > 0 && turn_rmse >= th.acceleration_ratio * phase_rmse[kConstantVelocity], buf);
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
