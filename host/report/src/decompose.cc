// DecomposeRun: the run folder's signals (run_folder.h), the fixed offset, the differences of the
// paper's Sec. V-F and their statistics per subset.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/report/error_decomposition.h"
#include "run_folder.h"

namespace clothmpc::report {
namespace {

namespace fs = std::filesystem;

// A window that covers the whole run (a wind from start to end) leaves nothing outside it:
// it is reported in `notes`, not used to leave rows out.
std::vector<Window> WindowsLeavingRowsOut(const RunSignals& s, std::vector<std::string>& notes) {
  std::vector<Window> windows;
  for (const Window& w : s.all_windows) {
    if (w.t_start_s <= s.t.front() && w.t_end_s >= s.t.back()) {
      char line[160];
      std::snprintf(line, sizeof(line), "%s %.3f .. %.3g s covers the whole run; no rows are left out for it", w.kind.c_str(),
                    w.t_start_s, w.t_end_s);
      notes.push_back(line);
    } else {
      windows.push_back(w);
    }
  }
  return windows;
}

// The fixed offset of Sec. V-F ("the initial distance between them"): per corner, the lower
// corner minus the actual TCP position at the first row. The same offset goes onto the
// desired and the actual TCP, so (a) + (b) + (c) = (d) row by row.
// Without y (a real run) the seen corners stand in for the true ones: the first row with a
// vision sample and an actual TCP. Returns that row.
size_t FixedOffset(const RunSignals& s, std::array<Vec3, 2>& offset) {
  if (s.has_y) {
    for (int c = 0; c < 2; ++c) {
      offset[c] = Corner(s.y[0], c) - s.act[0].p;
      if (!offset[c].allFinite()) {
        throw InputError(s.log_file.string() + ":2: y_*_m or tcp_act_{x,y,z}_m is NaN in the first row; "
                         "the fixed offset (lower corner - TCP) needs both");
      }
    }
    return 0;
  }
  size_t row = 0;
  while (row < s.n && !(s.vis[row].allFinite() && s.act[row].p.allFinite())) ++row;
  if (row == s.n) {
    throw InputError(s.log_file.string() + ": no row has both vis_*_m and tcp_act_{x,y,z}_m; the fixed offset "
                     "(seen lower corner - TCP, the log has no y_*_m) needs both");
  }
  for (int c = 0; c < 2; ++c) offset[c] = Corner(s.vis[row], c) - s.act[row].p;
  return row;
}

// One difference per row: an error vector per corner (or one for the TCP), NaN where an
// operand is NaN.
struct RowErrors {
  std::string key, label, definition;
  bool tcp_level = false;
  std::vector<Vec3> e[2];
  std::vector<double> angle_rad;  // orientation differences only
  std::string unavailable;
};

// The position differences (a) .. (g) of Sec. V-F.
std::vector<RowErrors> CornerDifferences(const RunSignals& s, const std::array<Vec3, 2>& offset) {
  std::vector<RowErrors> diffs;
  const size_t n = s.n;
  auto corner_diff = [&](const std::string& key, const std::string& label, const std::string& definition, auto&& fn) {
    RowErrors d;
    d.key = key, d.label = label, d.definition = definition;
    for (int c = 0; c < 2; ++c) {
      d.e[c].resize(n);
      for (size_t r = 0; r < n; ++r) d.e[c][r] = fn(r, c);
    }
    diffs.push_back(std::move(d));
  };
  const auto &ref = s.ref, &y = s.y, &vis = s.vis, &est = s.est;
  const auto &des = s.des, &act = s.act;
  corner_diff("a_mpc", "(a) MPC", "ref - (tcp_des + offset)",
              [&](size_t r, int c) -> Vec3 { return Corner(ref[r], c) - (des[r].p + offset[c]); });
  corner_diff("b_robot", "(b) Cartesian ctrl + robot", "tcp_des - tcp_act (position)",
              [&](size_t r, int) -> Vec3 { return des[r].p - act[r].p; });
  corner_diff("c_cloth_vision", "(c) cloth + vision", "(tcp_act + offset) - vis",
              [&](size_t r, int c) -> Vec3 { return act[r].p + offset[c] - Corner(vis[r], c); });
  corner_diff("d_total", "(d) total", "ref - vis", [&](size_t r, int c) -> Vec3 { return Corner(ref[r], c) - Corner(vis[r], c); });
  corner_diff("e_tracking", "(e) tracking (KPI1)", "ref - y",
              [&](size_t r, int c) -> Vec3 { return Corner(ref[r], c) - Corner(y[r], c); });
  corner_diff("f_vision", "(f) vision error", "vis - y", [&](size_t r, int c) -> Vec3 { return Corner(vis[r], c) - Corner(y[r], c); });
  if (s.has_est) {
    corner_diff("g_estimate", "(g) observer estimate", "est - y",
                [&](size_t r, int c) -> Vec3 { return Corner(est[r], c) - Corner(y[r], c); });
  }
  if (!s.has_vis) {
    for (RowErrors& d : diffs) {
      if (d.definition.find("vis") != std::string::npos) d.unavailable = "log.csv has no vis_*_m columns";
    }
  }
  if (!s.has_y) {
    for (RowErrors& d : diffs) {
      if (d.key == "e_tracking" || d.key == "f_vision" || d.key == "g_estimate") {
        d.unavailable = "log.csv has no y_*_m columns (the cloth's true corners; a real run has none)";
      }
    }
  }
  return diffs;
}

// Orientation errors as positions over the rigid piece (Sec. V-F): the corner-line midpoint
// sits at p_TCP + Δh z_T (z_T = -Z_L, eq. 2_localoffset), so an orientation error moves it by
// Δh (z_T,a - z_T,b). The reference orientation is the TCP pose eq. (2_localoffset) gives
// for the reference corner pair (straight down for a horizontal corner line).
void AddOrientationDifferences(const RunSignals& s, std::vector<RowErrors>& diffs) {
  const size_t n = s.n;
  const double dh = s.dh;
  auto orientation_diff = [&](const std::string& key, const std::string& label, const std::string& definition, auto&& other) {
    RowErrors d;
    d.key = key, d.label = label, d.definition = definition;
    d.tcp_level = true;
    d.e[0].assign(n, Vec3::Constant(kNaN));
    d.angle_rad.assign(n, kNaN);
    for (size_t r = 0; r < n; ++r) {
      const Eigen::Matrix3d Rb = other(r);
      if (!s.des[r].R.allFinite() || !Rb.allFinite()) continue;
      d.e[0][r] = dh * (s.des[r].R.col(2) - Rb.col(2));
      d.angle_rad[r] = Eigen::AngleAxisd(s.des[r].R.transpose() * Rb).angle();
    }
    diffs.push_back(std::move(d));
  };
  orientation_diff("a_orientation", "(a) MPC vs reference", "tcp_offset_m * (z_T(tcp_des) - z_T(reference corners))",
                   [&](size_t r) -> Eigen::Matrix3d {
                     if (!s.ref[r].allFinite()) return Eigen::Matrix3d::Constant(kNaN);
                     try {
                       return mesh::TcpFromCorners(mesh::Deinterleave(s.ref[r]), dh).linear();
                     } catch (const RuntimeError&) {  // a vertical corner line: no TCP orientation
                       return Eigen::Matrix3d::Constant(kNaN);
                     }
                   });
  orientation_diff("b_orientation", "(b) desired vs actual TCP", "tcp_offset_m * (z_T(tcp_des) - z_T(tcp_act))",
                   [&](size_t r) { return s.act[r].R; });
}

// Subsets: every row, outside the camera blocks (the paper's 5.5/5.6 cm), outside every
// window. A row is inside a window when its time or the capture time of the vision sample it
// holds lies in it (a sample captured while the camera was blocked is stale data after it).
std::array<std::vector<char>, kSubsetCount> SubsetRows(const RunSignals& s, const std::vector<Window>& windows) {
  auto inside = [&](size_t r, bool camera_only) {
    for (const Window& w : windows) {
      if (camera_only && w.kind != "camera_block") continue;
      const bool t_in = s.t[r] >= w.t_start_s && s.t[r] <= w.t_end_s;
      const bool c_in = std::isfinite(s.capture[r]) && s.capture[r] >= w.t_start_s && s.capture[r] <= w.t_end_s;
      if (t_in || c_in) return true;
    }
    return false;
  };
  std::array<std::vector<char>, kSubsetCount> in = {std::vector<char>(s.n, 1), std::vector<char>(s.n), std::vector<char>(s.n)};
  for (size_t r = 0; r < s.n; ++r) {
    in[kOutsideCameraBlock][r] = !inside(r, true);
    in[kOutsideDisturbances][r] = !inside(r, false);
  }
  return in;
}

ErrorStats Stats(const std::vector<Vec3>& e, const std::vector<double>& t, const std::vector<char>& in) {
  ErrorStats st;
  Vec3 sum = Vec3::Zero(), sumsq = Vec3::Zero(), maxabs = Vec3::Zero();
  double max_norm = -1, t_max = kNaN;
  for (size_t r = 0; r < e.size(); ++r) {
    if (!in[r]) continue;
    if (!e[r].allFinite()) {
      ++st.rows_excluded_nan;
      continue;
    }
    ++st.rows_used;
    sum += e[r];
    sumsq += e[r].cwiseAbs2();
    maxabs = maxabs.cwiseMax(e[r].cwiseAbs());
    if (e[r].norm() > max_norm) {
      max_norm = e[r].norm();
      t_max = t[r];
    }
  }
  if (st.rows_used == 0) return st;
  const int used = st.rows_used;
  st.rmse_m = (sumsq / used).cwiseSqrt();
  st.max_abs_m = maxabs;
  st.mean_m = sum / used;
  st.rmse_norm_m = std::sqrt(sumsq.sum() / used);
  st.max_norm_m = max_norm;
  st.t_max_norm_s = t_max;
  return st;
}

AngleStats ScalarStats(const std::vector<double>& v, const std::vector<char>& in) {
  AngleStats st;
  double sumsq = 0, mx = 0;
  for (size_t r = 0; r < v.size(); ++r) {
    if (!in[r] || !std::isfinite(v[r])) continue;
    ++st.rows_used;
    sumsq += v[r] * v[r];
    mx = std::max(mx, std::abs(v[r]));
  }
  if (st.rows_used == 0) return st;
  st.rmse_rad = std::sqrt(sumsq / st.rows_used);
  st.max_rad = mx;
  return st;
}

Difference Summarize(const RowErrors& r, const std::vector<double>& t, const std::array<std::vector<char>, kSubsetCount>& in) {
  Difference d;
  d.key = r.key, d.label = r.label, d.definition = r.definition;
  d.tcp_level = r.tcp_level;
  d.unavailable = r.unavailable;
  if (!d.unavailable.empty()) return d;
  for (int s = 0; s < kSubsetCount; ++s) {
    for (int c = 0; c < (d.tcp_level ? 1 : 2); ++c) d.corner[c][s] = Stats(r.e[c], t, in[s]);
    if (d.tcp_level) d.angle[s] = ScalarStats(r.angle_rad, in[s]);
  }
  return d;
}

// KPI1 (eq. KPI1) from (e) over the logged rows; kpis.json's includes the t = 0 sample too.
double Kpi1FromLog(const ErrorDecomposition& d) {
  const Difference* e = d.Find("e_tracking");
  if (e == nullptr || !e->unavailable.empty()) return kNaN;
  double kpi1 = 0;
  for (int c = 0; c < 2; ++c) {
    const ErrorStats& st = e->corner[c][kAllRows];
    if (st.rows_used == 0) return kNaN;
    kpi1 += 0.5 * st.rmse_m.norm();
  }
  return kpi1;
}

VisionOutcomes CountOutcomes(const std::vector<double>& outcome) {
  VisionOutcomes o;
  for (double v : outcome) {
    const int k = std::isfinite(v) ? static_cast<int>(std::lround(v)) : -1;
    if (k >= -1 && k <= 4) ++o.rows[k + 1];
    o.rejected += k >= 2 && k <= 4;
  }
  return o;
}

}  // namespace

const Difference* ErrorDecomposition::Find(const std::string& key) const {
  for (const Difference& d : differences) {
    if (d.key == key) return &d;
  }
  return nullptr;
}

Corners ParseCorners(const std::string& word) {
  if (word == "left") return Corners::kLeft;
  if (word == "right") return Corners::kRight;
  if (word == "both") return Corners::kBoth;
  throw InputError("--corner " + word + ": expected left, right or both");
}

ErrorDecomposition DecomposeRun(const fs::path& dir) {
  const RunSignals s = ReadRun(dir);
  ErrorDecomposition d;
  d.run_dir = dir.string();
  d.rows = s.n;
  d.t_first_s = s.t.front();
  d.t_last_s = s.t.back();
  d.tcp_offset_m = s.dh;
  d.has_true_corners = s.has_y, d.has_vision = s.has_vis, d.has_estimate = s.has_est;
  d.has_capture_times = s.has_capture, d.has_outcomes = s.has_outcome;
  d.windows = WindowsLeavingRowsOut(s, d.notes);
  d.offset_t_s = s.t[FixedOffset(s, d.offset_m)];

  std::vector<RowErrors> rows = CornerDifferences(s, d.offset_m);
  AddOrientationDifferences(s, rows);
  const std::array<std::vector<char>, kSubsetCount> in = SubsetRows(s, d.windows);
  const char* keys[kSubsetCount] = {"all", "outside_camera_block", "outside_disturbances"};
  const char* descriptions[kSubsetCount] = {"every row", "rows outside the camera_block windows",
                                            "rows outside every disturbance window"};
  for (int k = 0; k < kSubsetCount; ++k) {
    d.subsets[k] = {keys[k], descriptions[k], static_cast<int>(std::count(in[k].begin(), in[k].end(), 1))};
  }
  for (const RowErrors& r : rows) d.differences.push_back(Summarize(r, s.t, in));

  d.kpi1_from_log_m = Kpi1FromLog(d);
  d.kpis = s.kpis;
  if (!s.outcome.empty()) d.vision_outcomes = CountOutcomes(s.outcome);
  d.robot_clipped_total = s.robot_clipped_total;
  return d;
}

}  // namespace clothmpc::report
