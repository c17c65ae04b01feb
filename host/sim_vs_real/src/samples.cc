// The real run's and the simulated run's signals in one form (samples.h).
#include "samples.h"

#include <sys/types.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/recording/pack_import.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/config/config.h"
#include "clothmpc/reference/trajectory.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/report/error_decomposition.h"
#include "clothmpc/runner/child_process.h"
#include "clothmpc/sim_vs_real/closed_loop_index.h"
#include "clothmpc/report/error_decomposition.h"

namespace clothmpc::sim_vs_real {
namespace {

// A numeric CSV with a header, by column name.
class Table {
 public:
  Table(const fs::path& file, const std::string& what) : file_(file), what_(what) {
    CsvOptions o;
    o.has_header = true;
    o.allow_nan = true;
    t_ = ReadNumericCsv(file, o);
    if (t_.rows.empty()) throw InputError(file.string() + ":2: no rows; expected " + what);
  }
  size_t Col(const std::string& name) const {
    const auto it = std::find(t_.header.begin(), t_.header.end(), name);
    if (it == t_.header.end()) throw InputError(file_.string() + ":1: no column \"" + name + "\"; expected " + what_);
    return static_cast<size_t>(it - t_.header.begin());
  }
  size_t rows() const { return t_.rows.size(); }
  double At(size_t r, size_t c) const { return t_.rows[r][c]; }
  const fs::path& file() const { return file_; }

 private:
  fs::path file_;
  std::string what_;
  NumericTable t_;
};

// A timed pose signal (commands or measured TCP), times relative to the run's t = 0.
struct PoseSignal {
  std::vector<double> t;
  std::vector<Vec7> pose;

  /// The latest pose at or before t (a command holds until the next); NaN before the first.
  Vec7 Latest(double at) const {
    const auto it = std::upper_bound(t.begin(), t.end(), at + 1e-9);
    if (it == t.begin()) return Vec7::Constant(kNaN);
    return pose[static_cast<size_t>(it - t.begin()) - 1];
  }
  /// Linear in time between the samples around t (slerp for the orientation); NaN outside.
  Vec7 Interpolated(double at) const {
    if (t.empty() || at < t.front() - 1e-9 || at > t.back() + 1e-9) return Vec7::Constant(kNaN);
    size_t i = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), at) - t.begin());
    if (i == 0) return pose.front();
    if (i == t.size()) return pose.back();
    const double span = t[i] - t[i - 1];
    const double w = span > 0 ? (at - t[i - 1]) / span : 0.0;
    const Vec7& a = pose[i - 1];
    const Vec7& b = pose[i];
    Vec7 out;
    out.head<3>() = (1 - w) * a.head<3>() + w * b.head<3>();
    const Eigen::Quaterniond qa(a[6], a[3], a[4], a[5]), qb(b[6], b[3], b[4], b[5]);
    if (!qa.coeffs().allFinite() || !qb.coeffs().allFinite()) {
      out.tail<4>().setConstant(kNaN);
      return out;
    }
    const Eigen::Quaterniond q = qa.normalized().slerp(w, qb.normalized());
    out.tail<4>() << q.x(), q.y(), q.z(), q.w();
    return out;
  }
};

PoseSignal ReadPoses(const Table& table, const char* time_col, double t0_ns, const char* const cols[7]) {
  const size_t ct = table.Col(time_col);
  size_t c[7];
  for (int i = 0; i < 7; ++i) c[i] = table.Col(cols[i]);
  PoseSignal s;
  for (size_t r = 0; r < table.rows(); ++r) {
    const double t = (table.At(r, ct) - t0_ns) * 1e-9;
    if (!s.t.empty() && t < s.t.back()) {
      throw InputError(table.file().string() + ":" + std::to_string(r + 2) + ": " + time_col + " goes back in time; expected increasing stamps");
    }
    Vec7 p;
    for (int i = 0; i < 7; ++i) p[i] = table.At(r, c[i]);
    s.t.push_back(t);
    s.pose.push_back(p);
  }
  return s;
}


// Vision states count from t = 0 (the first command) to the end of the reference: the state at
// t compared with reference row round(t / Ts) (mpc_rt_node: step k targets row k at t0 + k Ts).
// This is the window of the pack's naive_KPI1_m; with it the 8 runs' values come back to the
// index's printed digits (a test checks), with every state before t0 or after the reference
// clamped to the first or last row they do not.
bool InWindow(double t, double ts_s, int reference_rows, long* row) {
  *row = std::lround(t / ts_s);
  return t >= 0 && *row <= reference_rows - 1;
}

const char* const kPoseCols[7] = {"px", "py", "pz", "qx", "qy", "qz", "qw"};


const char* kCorner[6] = {"xL", "xR", "yL", "yR", "zL", "zR"};

}  // namespace

std::string Fmt(double v, const char* fmt) {
  if (!std::isfinite(v)) return "–";
  char b[48];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

// Shortest text that reads back to the same double; "nan" for NaN (ReadNumericCsv's spelling).
std::string Exact(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  for (int p = 15; p <= 17; ++p) {
    std::snprintf(buf, sizeof(buf), "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

// A real run of the pack: every state_SOM in the window, with the reference row, the latest
// u_TCP (the commanded TCP) and the measured TCP interpolated at its stamp.
std::vector<Sample> RealSamples(const fs::path& run, const reference::Trajectory& reference, double ts_s) {
  const Table u(run / "u_tcp.csv", "the MPC's commands (rec_ns, stamp_ns, seq, px..qw)");
  const Table tcp(run / "tcp.csv", "the measured TCP (rec_ns, stamp_ns, seq, px..qw)");
  const Table st(run / "som_state_4x4.csv", "the vision states (rec_ns, stamp_ns, seq, n_full, x0..x15, y.., z.., v..)");
  // t = 0 at the first command's stamp, as the pack's README times a run (and replay-closed-loop).
  const double t0 = u.At(0, u.Col("stamp_ns"));
  const PoseSignal commands = ReadPoses(u, "stamp_ns", t0, kPoseCols);
  const PoseSignal measured = ReadPoses(tcp, "stamp_ns", t0, kPoseCols);
  // The lower corners of the 4 x 4 state: nodes 0 (left) and 3 (right), interleaved.
  const size_t cs = st.Col("stamp_ns");
  size_t c[6];
  const char* names[6] = {"x0", "x3", "y0", "y3", "z0", "z3"};
  for (int i = 0; i < 6; ++i) c[i] = st.Col(names[i]);
  std::vector<Sample> out;
  for (size_t r = 0; r < st.rows(); ++r) {
    Sample s;
    s.t_s = (st.At(r, cs) - t0) * 1e-9;
    long row = 0;
    if (!InWindow(s.t_s, ts_s, reference.size(), &row)) continue;
    s.ref = reference.rows[static_cast<size_t>(row)];
    for (int i = 0; i < 6; ++i) s.vis[i] = st.At(r, c[i]);
    s.des = commands.Latest(s.t_s);
    s.act = measured.Interpolated(s.t_s);
    out.push_back(s);
  }
  if (out.empty()) throw InputError((run / "som_state_4x4.csv").string() + ": no vision state between the first command and the end of the reference");
  std::stable_sort(out.begin(), out.end(), [](const Sample& a, const Sample& b) { return a.t_s < b.t_s; });
  return out;
}

// The simulated run's log sampled as update_som would have published its vision: every 50 ms
// from the first row, the latest logged vision sample (what the controller had), the reference
// row of that time, the command in force (step k's, sent at k Ts) and the actual TCP and true
// corners interpolated between the rows; up to t_end_s (the real run's last state).
std::vector<Sample> SimSamples(const fs::path& log_file, const reference::Trajectory& reference, double ts_s, double t_end_s) {
  const Table log(log_file, "a clothmpc run's log.csv");
  const size_t n = log.rows();
  const size_t ct = log.Col("t_s"), cstep = log.Col("step");
  size_t cy[6], cv[6];
  for (int i = 0; i < 6; ++i) {
    cy[i] = log.Col(std::string("y_") + kCorner[i] + "_m");
    cv[i] = log.Col(std::string("vis_") + kCorner[i] + "_m");
  }
  const char* pose[7] = {"x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"};
  size_t cd[7], ca[7];
  for (int i = 0; i < 7; ++i) {
    cd[i] = log.Col(std::string("tcp_des_") + pose[i]);
    ca[i] = log.Col(std::string("tcp_act_") + pose[i]);
  }
  PoseSignal act, corners_lo, corners_hi;
  std::vector<double> t(n), step_t(n);
  std::vector<Vec6> y(n), vis(n);
  std::vector<Vec7> des(n);
  for (size_t r = 0; r < n; ++r) {
    t[r] = log.At(r, ct);
    step_t[r] = log.At(r, cstep) * ts_s;
    Vec7 a, d;
    for (int i = 0; i < 7; ++i) {
      d[i] = log.At(r, cd[i]);
      a[i] = log.At(r, ca[i]);
    }
    des[r] = d;
    act.t.push_back(t[r]);
    act.pose.push_back(a);
    for (int i = 0; i < 6; ++i) {
      y[r][i] = log.At(r, cy[i]);
      vis[r][i] = log.At(r, cv[i]);
    }
  }
  // The true corners, as two "poses" of three coordinates each, to share the interpolation.
  for (size_t r = 0; r < n; ++r) {
    Vec7 lo = Vec7::Zero(), hi = Vec7::Zero();
    lo.head<3>() = y[r].head<3>();
    hi.head<3>() = y[r].tail<3>();
    lo[6] = hi[6] = 1;
    corners_lo.t.push_back(t[r]);
    corners_lo.pose.push_back(lo);
    corners_hi.t.push_back(t[r]);
    corners_hi.pose.push_back(hi);
  }
  std::vector<Sample> out;
  const double t_last = std::min(t.back(), t_end_s);
  for (int m = 0;; ++m) {
    Sample s;
    s.t_s = t.front() + m * kStatePeriodS;
    if (s.t_s > t_last + 1e-9) break;
    long row = 0;
    if (!InWindow(s.t_s, ts_s, reference.size(), &row)) continue;
    s.ref = reference.rows[static_cast<size_t>(row)];
    const size_t r_vis = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), s.t_s + 1e-9) - t.begin());
    if (r_vis > 0) s.vis = vis[r_vis - 1];
    const size_t r_cmd = static_cast<size_t>(std::upper_bound(step_t.begin(), step_t.end(), s.t_s + 1e-9) - step_t.begin());
    if (r_cmd > 0) s.des = des[r_cmd - 1];
    s.act = act.Interpolated(s.t_s);
    s.y.head<3>() = corners_lo.Interpolated(s.t_s).head<3>();
    s.y.tail<3>() = corners_hi.Interpolated(s.t_s).head<3>();
    out.push_back(s);
  }
  return out;
}

// The samples' vectors are interleaved [xL xR yL yR zL zR]; an offset is [left xyz; right xyz].
Vec6 SeenOffset(const std::vector<Sample>& samples) {
  for (const Sample& s : samples) {
    if (!s.vis.allFinite() || !s.act.head<3>().allFinite()) continue;
    Vec6 o;
    for (int c = 0; c < 2; ++c) {
      for (int a = 0; a < 3; ++a) o[3 * c + a] = s.vis[2 * a + c] - s.act[a];
    }
    return o;
  }
  throw RuntimeError("no vision state with a measured TCP: the seen offset (lower corner - TCP) needs both");
}

std::vector<Sample> VisionMoved(std::vector<Sample> samples, const Vec6& by) {
  for (Sample& s : samples) {
    for (int c = 0; c < 2; ++c) {
      for (int a = 0; a < 3; ++a) s.vis[2 * a + c] += by[3 * c + a];
    }
  }
  return samples;
}

// The index of the least finite value of `v` refined by a parabola through it and its two
// neighbours (a fractional index); NaN when no value is finite.
double RefinedArgmin(const std::vector<double>& v) {
  const int last = static_cast<int>(v.size()) - 1;
  int best = -1;
  for (int k = 0; k <= last; ++k) {
    if (std::isfinite(v[k]) && (best < 0 || v[k] < v[best])) best = k;
  }
  if (best < 0) return kNaN;
  double at = best;
  if (best > 0 && best < last && std::isfinite(v[best - 1]) && std::isfinite(v[best + 1])) {
    const double a = v[best - 1], b = v[best], c = v[best + 1], curvature = a - 2 * b + c;
    if (curvature > 0) at += 0.5 * (a - c) / curvature;
  }
  return at;
}

bool RecordedCameraPose(const fs::path& run, Eigen::Isometry3d* X_WC) {
  const fs::path file = run / "camera_pose.csv";
  std::error_code ec;
  if (!fs::exists(file, ec)) return false;
  *X_WC = recording::ReadCameraPose(file);
  return true;
}

namespace {

// The grasp as the mesh shows it (the midpoint of its two upper corners, world frame, at each
// frame with the four corners seen) and as the measured TCP places it (0.09 m along the TCP's
// z, as u_TCP is defined: the pack's README), both on times from the mesh's first stamp.
struct GraspTracks {
  std::vector<double> frame_t, tcp_t;
  std::vector<Eigen::Vector3d> frame_mid, tcp_mid;

  bool TcpAt(double t, Eigen::Vector3d* p) const {
    if (tcp_t.empty() || t < tcp_t.front() || t > tcp_t.back()) return false;
    const size_t i = static_cast<size_t>(std::upper_bound(tcp_t.begin(), tcp_t.end(), t) - tcp_t.begin());
    if (i == tcp_t.size()) {
      *p = tcp_mid.back();
      return true;
    }
    const double a = (t - tcp_t[i - 1]) / (tcp_t[i] - tcp_t[i - 1]);
    *p = (1 - a) * tcp_mid[i - 1] + a * tcp_mid[i];
    return true;
  }
  /// mesh midpoint(t) - TCP midpoint(t - age) at every frame both cover, its mean removed;
  /// `times` gets the frames' times.
  std::vector<Eigen::Vector3d> Residuals(double age, std::vector<double>* times = nullptr) const {
    std::vector<Eigen::Vector3d> e;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < frame_t.size(); ++k) {
      Eigen::Vector3d p;
      if (!TcpAt(frame_t[k] - age, &p)) continue;
      e.push_back(frame_mid[k] - p);
      sum += e.back();
      if (times != nullptr) times->push_back(frame_t[k]);
    }
    if (!e.empty()) {
      const Eigen::Vector3d mean = sum / static_cast<double>(e.size());
      for (Eigen::Vector3d& d : e) d -= mean;
    }
    return e;
  }
};

GraspTracks ReadGraspTracks(const fs::path& mesh_csv, const fs::path& tcp_csv, const Eigen::Isometry3d& X_WC) {
  const Table mesh(mesh_csv, "a raw vision mesh (rec_ns, stamp_ns, seq, n, x0.., y.., z..)");
  const Table tcp(tcp_csv, "the measured TCP (rec_ns, stamp_ns, seq, px..qw)");
  const size_t ms = mesh.Col("stamp_ns"), ts = tcp.Col("stamp_ns");
  const size_t px = tcp.Col("px"), py = tcp.Col("py"), pz = tcp.Col("pz");
  const size_t qx = tcp.Col("qx"), qy = tcp.Col("qy"), qz = tcp.Col("qz"), qw = tcp.Col("qw");
  const double t0 = mesh.At(0, ms);
  GraspTracks g;
  // Rows whose stamp does not advance are skipped (the WAM's driver repeats one now and then).
  for (size_t r = 0; r < tcp.rows(); ++r) {
    const double t = (tcp.At(r, ts) - t0) * 1e-9;
    if (!g.tcp_t.empty() && !(t > g.tcp_t.back())) continue;
    const Eigen::Quaterniond q(tcp.At(r, qw), tcp.At(r, qx), tcp.At(r, qy), tcp.At(r, qz));
    const Eigen::Vector3d p(tcp.At(r, px), tcp.At(r, py), tcp.At(r, pz));
    if (!p.allFinite() || !q.coeffs().allFinite() || q.norm() < 0.5) continue;
    g.tcp_t.push_back(t);
    g.tcp_mid.push_back(p + 0.09 * q.normalized().toRotationMatrix().col(2));
  }
  const int n = static_cast<int>(mesh.At(0, mesh.Col("n")));
  const size_t x0 = mesh.Col("x0"), y0 = mesh.Col("y0"), z0 = mesh.Col("z0");
  const int corner[4] = {0, n - 1, n * (n - 1), n * n - 1};
  for (size_t r = 0; r < mesh.rows(); ++r) {
    Eigen::Vector3d c[4];
    bool seen = true;
    for (int k = 0; k < 4; ++k) {
      const size_t i = static_cast<size_t>(corner[k]);
      c[k] = X_WC * Eigen::Vector3d(mesh.At(r, x0 + i), mesh.At(r, y0 + i), mesh.At(r, z0 + i));
      seen = seen && c[k].allFinite();
    }
    if (!seen) continue;
    std::sort(c, c + 4, [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a.z() > b.z(); });
    g.frame_t.push_back((mesh.At(r, ms) - t0) * 1e-9);
    g.frame_mid.push_back(0.5 * (c[0] + c[1]));
  }
  return g;
}

}  // namespace

namespace {

double AgeOf(const GraspTracks& g, double max_s) {
  // The spread of the residual about its mean, over the frames both cover.
  auto spread = [&](double tau) {
    const std::vector<Eigen::Vector3d> e = g.Residuals(tau);
    if (e.size() < 20) return kNaN;
    double sq = 0;
    for (const Eigen::Vector3d& d : e) sq += d.squaredNorm();
    return sq / static_cast<double>(e.size());
  };
  const double step = 0.005;
  const int steps = static_cast<int>(std::floor(max_s / step + 1e-9));
  std::vector<double> v;
  for (int k = 0; k <= steps; ++k) v.push_back(spread(k * step));
  return RefinedArgmin(v) * step;
}

VisionWander WanderOf(const GraspTracks& g, const Eigen::Isometry3d& X_WC, double age_s) {
  std::vector<double> t;
  const std::vector<Eigen::Vector3d> world = g.Residuals(age_s, &t);
  VisionWander w;
  if (world.size() < 20) return w;
  // In the camera frame (x right, y down, z depth), where the segmentation errs.
  std::vector<Eigen::Vector3d> e;
  for (const Eigen::Vector3d& d : world) e.push_back(X_WC.linear().transpose() * d);
  std::vector<double> dt;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero(), lag = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < e.size(); ++k) {
    sq += e[k].cwiseAbs2();
    if (k > 0) {
      lag += e[k].cwiseProduct(e[k - 1]);
      dt.push_back(t[k] - t[k - 1]);
    }
  }
  w.sigma_m = (sq / static_cast<double>(e.size())).cwiseSqrt();
  std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
  const double step = dt[dt.size() / 2];
  // The correlation from one frame to the next, over the three axes, as exp(-step / tau).
  const double rho = lag.sum() / sq.sum();
  w.correlation_s = rho > 0 && rho < 1 ? -step / std::log(rho) : 0.0;
  return w;
}

}  // namespace

double VisionAgeS(const fs::path& mesh_csv, const fs::path& tcp_csv, const Eigen::Isometry3d& X_WC, double max_s) {
  return AgeOf(ReadGraspTracks(mesh_csv, tcp_csv, X_WC), max_s);
}

VisionWander VisionWanderAt(const fs::path& mesh_csv, const fs::path& tcp_csv, const Eigen::Isometry3d& X_WC, double age_s) {
  return WanderOf(ReadGraspTracks(mesh_csv, tcp_csv, X_WC), X_WC, age_s);
}

VisionTiming VisionAgeAndWander(const fs::path& mesh_csv, const fs::path& tcp_csv, const Eigen::Isometry3d& X_WC) {
  const GraspTracks g = ReadGraspTracks(mesh_csv, tcp_csv, X_WC);
  VisionTiming v;
  v.age_s = AgeOf(g, 0.8);
  if (std::isfinite(v.age_s)) v.wander = WanderOf(g, X_WC, v.age_s);
  return v;
}

double SeenBandPx(const recording::Recording& raw, double cloth_width_m, double fx_px, int frames) {
  const int n = raw.grid.n_rows, N = raw.grid.num_nodes();
  // The corners of the raw order, whatever the image orientation: nodes 0, n-1, n(n-1), n²-1.
  const int corner[4] = {0, n - 1, n * (n - 1), n * n - 1};
  double side_sum = 0, depth_sum = 0;
  int used = 0;
  for (int t = 0; t < raw.num_frames() && used < frames; ++t) {
    Eigen::Vector3d c[4];
    bool seen = true;
    for (int k = 0; k < 4; ++k) {
      const int i = corner[k];
      c[k] = Eigen::Vector3d(raw.positions(i, t), raw.positions(N + i, t), raw.positions(2 * N + i, t));
      seen = seen && c[k].allFinite();
    }
    if (!seen) continue;
    side_sum += ((c[0] - c[1]).norm() + (c[2] - c[3]).norm() + (c[0] - c[2]).norm() + (c[1] - c[3]).norm()) / 4;
    depth_sum += (c[0].z() + c[1].z() + c[2].z() + c[3].z()) / 4;
    ++used;
  }
  if (used == 0) return kNaN;
  return fx_px * (cloth_width_m - side_sum / used) / 2 / (depth_sum / used);
}

double SeenLowerWidthM(const std::vector<Sample>& samples, int count) {
  double sum = 0;
  int used = 0;
  for (const Sample& s : samples) {
    if (used == count) break;
    const Eigen::Vector3d l(s.vis[0], s.vis[2], s.vis[4]), r(s.vis[1], s.vis[3], s.vis[5]);
    if (!l.allFinite() || !r.allFinite()) continue;
    sum += (l - r).norm();
    ++used;
  }
  return used > 0 ? sum / used : kNaN;
}

double CommandLagS(const std::vector<Sample>& samples, double max_lag_s) {
  if (samples.size() < 2) return kNaN;
  const double dt = samples[1].t_s - samples[0].t_s;
  const int max_shift = static_cast<int>(std::floor(max_lag_s / dt + 1e-9));
  // Mean square horizontal distance at a shift of `shift` samples, NaN with too few pairs.
  auto mean_square = [&](int shift) {
    double sum = 0;
    int pairs = 0;
    for (size_t i = static_cast<size_t>(shift); i < samples.size(); ++i) {
      const Sample& now = samples[i];
      const Sample& then = samples[i - static_cast<size_t>(shift)];
      const double mx = 0.5 * (then.ref[0] + then.ref[1]), my = 0.5 * (then.ref[2] + then.ref[3]);
      const double ex = now.des[0] - mx, ey = now.des[1] - my;
      if (!std::isfinite(ex) || !std::isfinite(ey)) continue;
      sum += ex * ex + ey * ey;
      ++pairs;
    }
    return pairs >= 10 ? sum / pairs : kNaN;
  };
  std::vector<double> ms;
  for (int k = 0; k <= max_shift; ++k) ms.push_back(mean_square(k));
  return RefinedArgmin(ms) * dt;
}

std::vector<Sample> ReferenceLate(std::vector<Sample> samples, const reference::Trajectory& reference, double ts_s,
                                  double late_s) {
  const long last = static_cast<long>(reference.size()) - 1;
  for (Sample& s : samples) {
    const long row = std::clamp(std::lround((s.t_s - late_s) / ts_s), 0L, last);
    s.ref = reference.rows[static_cast<size_t>(row)];
  }
  return samples;
}

// A run folder `clothmpc report` reads: config.resolved.json, log.csv, kpis.json (last).
void WriteReportFolder(const fs::path& dir, const std::vector<Sample>& samples, bool with_y, const json& config, const json& kpis) {
  std::ostringstream csv;
  csv << "t_s";
  for (const char* c : kCorner) csv << ",ref_" << c << "_m";
  if (with_y) {
    for (const char* c : kCorner) csv << ",y_" << c << "_m";
  }
  for (const char* prefix : {"tcp_des_", "tcp_act_"}) {
    for (const char* c : {"x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"}) csv << "," << prefix << c;
  }
  for (const char* c : kCorner) csv << ",vis_" << c << "_m";
  csv << "\n";
  for (const Sample& s : samples) {
    csv << Exact(s.t_s);
    for (int i = 0; i < 6; ++i) csv << "," << Exact(s.ref[i]);
    if (with_y) {
      for (int i = 0; i < 6; ++i) csv << "," << Exact(s.y[i]);
    }
    for (int i = 0; i < 7; ++i) csv << "," << Exact(s.des[i]);
    for (int i = 0; i < 7; ++i) csv << "," << Exact(s.act[i]);
    for (int i = 0; i < 6; ++i) csv << "," << Exact(s.vis[i]);
    csv << "\n";
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeError(dir.string() + ": cannot create folder: " + ec.message());
  WriteFileAtomically(dir / "config.resolved.json", config.dump(2) + "\n");
  WriteFileAtomically(dir / "log.csv", csv.str());
  WriteFileAtomically(dir / "kpis.json", kpis.dump(2) + "\n");
}

}  // namespace clothmpc::sim_vs_real
