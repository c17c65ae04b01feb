// `clothmpc sim-vs-real RUN... | --all`: for each of the authors' real closed-loop runs, the
// simulated scheme (configs/default.json: a SOM as the cloth, the simulated WAM and RGB-D
// camera, the vision chain, EMA + B-SOM, the MPC with the linear COM) with that run's
// trajectory, Ts, Hp and W_V, the authors' LUT row for its Ts and the cloth of --cloth, on the
// deterministic clock; then the tracking error of both, the vision's lower corners against the
// reference, computed by the same code on the same kind of signal, and `clothmpc report`'s
// decomposition of both (docs/recordings.md "Simulated against real").
#include "commands.h"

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
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/config/config.h"
#include "clothmpc/reference/trajectory.h"
#include "clothmpc/runner/experiment.h"
#include "child_process.h"
#include "closed_loop_index.h"
#include "learn_util.h"
#include "report_command.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;
using Vec6 = Eigen::Matrix<double, 6, 1>;  ///< interleaved [xL xR yL yR zL zR]
using Vec7 = Eigen::Matrix<double, 7, 1>;  ///< x, y, z, qx, qy, qz, qw

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// update_som publishes the vision state at 20 Hz, the latest mesh's (the pack's
// som_state_4x4.csv: 20 Hz, its content changing at the mesh rate); the naive KPI1 of the pack
// samples the vision there, so the simulated run's vision is sampled at the same rate.
constexpr double kStatePeriodS = 0.05;
// The question asked of the simulation: the same tracking error to within 1 cm.
constexpr double kBandM = 0.01;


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

// One row of the comparison's log: the signals of both runs at one vision state.
struct Sample {
  double t_s = 0;
  Vec6 ref = Vec6::Constant(kNaN), y = Vec6::Constant(kNaN), vis = Vec6::Constant(kNaN);
  Vec7 des = Vec7::Constant(kNaN), act = Vec7::Constant(kNaN);
};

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

const char* kCorner[6] = {"xL", "xR", "yL", "yR", "zL", "zR"};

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

// The mean over the two corners of one statistic of a difference of report.json (KPI1 averages
// the corners so); NaN when the difference is not available.
double CornerMean(const json& report, const char* key, const char* stat) {
  const json& d = report["differences"][key];
  if (d.contains("unavailable")) return kNaN;
  double sum = 0;
  for (const char* c : {"left", "right"}) {
    const json& v = d[c]["all"][stat];
    if (v.is_null()) return kNaN;
    sum += v.get<double>();
  }
  return 0.5 * sum;
}

// The norm of the mean of a difference (its constant part), averaged over the corners.
double CornerBias(const json& report, const char* key) {
  const json& d = report["differences"][key];
  if (d.contains("unavailable")) return kNaN;
  double sum = 0;
  for (const char* c : {"left", "right"}) {
    const json& m = d[c]["all"]["mean_m"];
    if (m.is_null()) return kNaN;
    sum += Eigen::Vector3d(m["x"].get<double>(), m["y"].get<double>(), m["z"].get<double>()).norm();
  }
  return 0.5 * sum;
}

struct Parts {
  double error = kNaN, a = kNaN, b = kNaN, c = kNaN, d_bias = kNaN, e = kNaN, f = kNaN;
  int rows = 0;
};

Parts FromReport(const json& report) {
  Parts p;
  // eq. (KPI1) on the vision: 1/2 (||RMSE(ref - vis)_L|| + ||RMSE(ref - vis)_R||); the norm of
  // the per-axis RMSE is the RMSE of the error's norm, the report's rmse_norm_m.
  p.error = CornerMean(report, "d_total", "rmse_norm_m");
  p.a = CornerMean(report, "a_mpc", "rmse_norm_m");
  p.b = CornerMean(report, "b_robot", "rmse_norm_m");
  p.c = CornerMean(report, "c_cloth_vision", "rmse_norm_m");
  p.d_bias = CornerBias(report, "d_total");
  p.e = CornerMean(report, "e_tracking", "rmse_norm_m");
  p.f = CornerMean(report, "f_vision", "rmse_norm_m");
  p.rows = report["differences"]["d_total"]["left"]["all"]["rows_used"].get<int>();
  return p;
}

json PartsJson(const Parts& p) {
  auto n = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"tracking_error_m", n(p.error)}, {"a_mpc_m", n(p.a)}, {"b_robot_m", n(p.b)}, {"c_cloth_vision_m", n(p.c)},
          {"d_total_bias_m", n(p.d_bias)}, {"e_tracking_m", n(p.e)}, {"f_vision_m", n(p.f)}, {"vision_states", p.rows}};
}

// One real run and its simulated twin.
struct Job {
  ClosedLoopIndexRow row;
  fs::path pack_dir;   ///< DATA/closed_loop/<session>/<experiment>
  fs::path dir;        ///< OUT/<experiment>
  std::vector<std::string> sets;  ///< the simulated run's overrides (child `clothmpc run --set`)
  json resolved;       ///< its resolved config
  reference::Trajectory reference;
  double tcp_offset_m = 0.09;
  std::vector<Sample> real;
  bool simulated_before = false;
  std::string error;   ///< the simulated run failed: why
  double sim_wall_s = 0;
};

std::string Name(const ClosedLoopIndexRow& r) { return r.session + "/" + r.experiment; }

std::string ReadSmallFile(const fs::path& p) { return ReadInputFile(p, kMaxJsonFileBytes, "a JSON file"); }

// A simulation of the same config finished in the folder before (kpis.json is written last; an
// interrupted run says so in it).
bool SimulatedBefore(const Job& j) {
  std::error_code ec;
  const fs::path run = j.dir / "run";
  if (!fs::is_regular_file(run / "kpis.json", ec) || !fs::is_regular_file(run / "log.csv", ec)) return false;
  try {
    const json k = json::parse(ReadSmallFile(run / "kpis.json"));
    if (!k.is_object() || k.value("interrupted", false)) return false;
    return json::parse(ReadSmallFile(run / "config.resolved.json")) == j.resolved;
  } catch (const std::exception&) {
    return false;
  }
}

std::string TailOf(const fs::path& file, size_t max_bytes) {
  std::ifstream in(file, std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (s.size() > max_bytes) s = s.substr(s.size() - max_bytes);
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

// The simulations not done before, N at a time, each `clothmpc run` in a child process (which
// dies with this one, so that a resume never meets a stray run writing into its folder).
void Simulate(std::vector<Job>& jobs, const fs::path& config, int threads, bool quiet) {
  struct Running {
    size_t job;
    pid_t pid;
    Clock::time_point started;
  };
  std::vector<Running> running;
  size_t next = 0;
  int todo = 0, started = 0;
  for (const Job& j : jobs) todo += j.simulated_before ? 0 : 1;
  for (;;) {
    while (static_cast<int>(running.size()) < threads && next < jobs.size()) {
      Job& j = jobs[next++];
      if (j.simulated_before) continue;
      const fs::path run = j.dir / "run";
      std::error_code ec;
      fs::remove_all(run, ec);
      fs::create_directories(j.dir, ec);
      if (ec) throw RuntimeError(j.dir.string() + ": cannot create folder: " + ec.message());
      std::vector<std::string> args = {"clothmpc", "run", config.string()};
      for (const std::string& s : j.sets) {
        args.push_back("--set");
        args.push_back(s);
      }
      for (const std::string& a : {std::string("--out"), run.string(), std::string("--quiet")}) args.push_back(a);
      ++started;
      if (!quiet) {
        std::fprintf(stderr, "sim-vs-real: [%d/%d] %s: simulating (trajectory %d, Ts %s ms, Hp %d, W_V %s) -> %s\n", started, todo,
                     j.row.experiment.c_str(), j.row.traj, Fmt(1e3 * j.row.ts_s, "%g").c_str(), j.row.hp,
                     Fmt(j.row.w_v, "%.2f").c_str(), run.c_str());
      }
      running.push_back({next - 1, SpawnSelf(args, j.dir / "run.stderr"), Clock::now()});
    }
    if (running.empty()) break;
    int status = 0;
    const pid_t w = ::waitpid(-1, &status, 0);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw RuntimeError(std::string("waitpid: ") + std::strerror(errno));
    }
    const auto it = std::find_if(running.begin(), running.end(), [&](const Running& r) { return r.pid == w; });
    if (it == running.end()) continue;
    Job& j = jobs[it->job];
    j.sim_wall_s = std::chrono::duration<double>(Clock::now() - it->started).count();
    std::error_code ec;
    if (WIFSIGNALED(status)) {
      j.error = "killed by signal " + std::to_string(WTERMSIG(status)) + ": " + TailOf(j.dir / "run.stderr", 300);
    } else if (WEXITSTATUS(status) != 0) {
      j.error = "exit status " + std::to_string(WEXITSTATUS(status)) + ": " + TailOf(j.dir / "run.stderr", 300);
    } else if (!fs::is_regular_file(j.dir / "run" / "kpis.json", ec)) {
      j.error = "exited 0 without writing kpis.json";
    }
    if (!quiet) {
      if (j.error.empty()) {
        std::fprintf(stderr, "sim-vs-real: %s: simulated in %.1f s\n", j.row.experiment.c_str(), j.sim_wall_s);
      } else {
        std::fprintf(stderr, "sim-vs-real: %s: the simulated run failed (%s)\n", j.row.experiment.c_str(), j.error.c_str());
      }
    }
    running.erase(it);
  }
}

// The comparison of one run (its simulation done): both in the report's form, both reports.
json Compare(const Job& j) {
  const fs::path run = j.dir / "run";
  const std::vector<Sample> sim = SimSamples(run / "log.csv", j.reference, j.row.ts_s, j.real.back().t_s);
  const json real_config = {
      {"description", "The authors' real closed-loop run " + Name(j.row) + " in the form of clothmpc sim-vs-real: at each "
                      "vision state (som_state_4x4.csv, nodes 0 and 3) from the first command to the end of the reference, "
                      "the reference row round(t / Ts), the latest u_TCP and the measured TCP (tcp.csv) interpolated."},
      {"source", j.pack_dir.string()},
      {"reference", {{"trajectory", j.row.traj}}},
      {"controller", {{"ts_s", j.row.ts_s}, {"horizon_steps", j.row.hp}, {"tcp_offset_m", j.tcp_offset_m}}},
      {"observer", {{"vision_weight", j.row.w_v}}}};
  const json real_kpis = {{"naive_kpi1_m_in_index", std::isfinite(j.row.naive_kpi1_m) ? json(j.row.naive_kpi1_m) : json(nullptr)}};
  const json sim_config = json::parse(ReadSmallFile(run / "config.resolved.json"));
  const json sim_kpis = json::parse(ReadSmallFile(run / "kpis.json"));
  WriteReportFolder(j.dir / "real", j.real, false, real_config, real_kpis);
  WriteReportFolder(j.dir / "sim", sim, true, sim_config, sim_kpis);
  const Parts r = FromReport(WriteRunReport(j.dir / "real"));
  const Parts s = FromReport(WriteRunReport(j.dir / "sim"));
  const double diff = s.error - r.error;
  const json out = {{"run", Name(j.row)}, {"trajectory", j.row.traj}, {"ts_s", j.row.ts_s}, {"horizon_steps", j.row.hp},
                    {"vision_weight", j.row.w_v},
                    {"naive_kpi1_m_in_index", std::isfinite(j.row.naive_kpi1_m) ? json(j.row.naive_kpi1_m) : json(nullptr)},
                    {"window_s", {j.real.front().t_s, j.real.back().t_s}},
                    {"real", PartsJson(r)}, {"sim", PartsJson(s)},
                    {"sim_kpi1_m", sim_kpis.value("kpi1_m", json(nullptr))},
                    {"difference_m", std::isfinite(diff) ? json(diff) : json(nullptr)},
                    {"within_1cm", std::isfinite(diff) && std::abs(diff) <= kBandM},
                    {"cloth", sim_config.value("som", json(nullptr))}};
  WriteFileAtomically(j.dir / "comparison.json", out.dump(2) + "\n");
  return out;
}

double Get(const json& j, const char* a, const char* b = nullptr) {
  const json& v = b ? j[a][b] : j[a];
  return v.is_number() ? v.get<double>() : kNaN;
}

void WriteTables(const fs::path& out, const std::vector<json>& rows, const std::string& cloth_label, bool quiet) {
  std::ostringstream md, csv;
  md << "# Does the simulated scheme predict the real one? (clothmpc sim-vs-real)\n\n"
     << "Cloth: " << cloth_label << ". Error = eq. (KPI1) on the vision, 1/2 (RMSE||ref - vis||_L + RMSE||ref - vis||_R), "
     << "over the vision states at 20 Hz from the first command to the end of the reference (and of the shorter run), "
     << "in mm; the real one is the pack's naive KPI1. (a) MPC, (b) robot, (c) cloth + vision: clothmpc report's "
     << "decomposition (RMSE of the norm, mean of the corners); (d) bias: the norm of the mean of ref - vis (its constant "
     << "part); (e) ref - y and (f) vis - y: the simulated cloth's true corners.\n\n"
     << "| run | traj | Ts ms | Hp | W_V | real mm | sim mm | sim - real mm | within 1 cm | real (a) | real (b) | real (c) | "
        "real (d) bias | sim (a) | sim (b) | sim (c) | sim (d) bias | sim (e) | sim (f) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  csv << "run,trajectory,ts_s,horizon_steps,vision_weight,real_error_m,sim_error_m,difference_m,within_1cm,"
         "real_a_mpc_m,real_b_robot_m,real_c_cloth_vision_m,real_d_bias_m,sim_a_mpc_m,sim_b_robot_m,sim_c_cloth_vision_m,"
         "sim_d_bias_m,sim_e_tracking_m,sim_f_vision_m,naive_kpi1_m_in_index,real_vision_states,sim_vision_states,window_end_s\n";
  auto mm = [](double v) { return Fmt(1e3 * v, "%.1f"); };
  for (const json& c : rows) {
    const json& r = c["real"];
    const json& s = c["sim"];
    const bool within = c["within_1cm"].get<bool>();
    md << "| " << c["run"].get<std::string>() << " | " << c["trajectory"] << " | " << Fmt(1e3 * Get(c, "ts_s"), "%.0f") << " | "
       << c["horizon_steps"] << " | " << Fmt(Get(c, "vision_weight"), "%.2f") << " | " << mm(Get(r, "tracking_error_m")) << " | "
       << mm(Get(s, "tracking_error_m")) << " | " << Fmt(1e3 * Get(c, "difference_m"), "%+.1f") << " | " << (within ? "yes" : "no")
       << " | " << mm(Get(r, "a_mpc_m")) << " | " << mm(Get(r, "b_robot_m")) << " | " << mm(Get(r, "c_cloth_vision_m")) << " | "
       << mm(Get(r, "d_total_bias_m")) << " | " << mm(Get(s, "a_mpc_m")) << " | " << mm(Get(s, "b_robot_m")) << " | "
       << mm(Get(s, "c_cloth_vision_m")) << " | " << mm(Get(s, "d_total_bias_m")) << " | " << mm(Get(s, "e_tracking_m")) << " | "
       << mm(Get(s, "f_vision_m")) << " |\n";
    auto e = [](double v) { return std::isfinite(v) ? Exact(v) : std::string(); };
    csv << c["run"].get<std::string>() << "," << c["trajectory"] << "," << Exact(Get(c, "ts_s")) << "," << c["horizon_steps"] << ","
        << Exact(Get(c, "vision_weight")) << "," << e(Get(r, "tracking_error_m")) << "," << e(Get(s, "tracking_error_m")) << ","
        << e(Get(c, "difference_m")) << "," << (within ? "yes" : "no") << "," << e(Get(r, "a_mpc_m")) << "," << e(Get(r, "b_robot_m"))
        << "," << e(Get(r, "c_cloth_vision_m")) << "," << e(Get(r, "d_total_bias_m")) << "," << e(Get(s, "a_mpc_m")) << ","
        << e(Get(s, "b_robot_m")) << "," << e(Get(s, "c_cloth_vision_m")) << "," << e(Get(s, "d_total_bias_m")) << ","
        << e(Get(s, "e_tracking_m")) << "," << e(Get(s, "f_vision_m")) << "," << e(Get(c, "naive_kpi1_m_in_index")) << ","
        << r["vision_states"] << "," << s["vision_states"] << "," << e(c["window_s"][1].get<double>()) << "\n";
  }
  WriteFileAtomically(out / "report.md", md.str());
  WriteFileAtomically(out / "report.csv", csv.str());
  if (!quiet) std::cerr << md.str();
}

// RUN as named: an experiment of the index, session/experiment, or the run's folder in the pack.
const ClosedLoopIndexRow& FindRun(const std::string& named, const std::vector<ClosedLoopIndexRow>& index, const fs::path& data) {
  std::error_code ec;
  for (const ClosedLoopIndexRow& r : index) {
    if (named == r.experiment || named == Name(r)) return r;
    const fs::path folder = data / "closed_loop" / r.session / r.experiment;
    if (fs::exists(named, ec) && fs::equivalent(named, folder, ec)) return r;
  }
  std::string all;
  for (const ClosedLoopIndexRow& r : index) all += (all.empty() ? "" : ", ") + r.experiment;
  throw InputError(named + ": not a run of " + (data / "closed_loop" / "index.csv").string() + "; expected one of " + all +
                   " (or SESSION/EXPERIMENT, its folder, or --all)");
}

}  // namespace

const CommandSpec& SimVsRealSpec() {
  static const CommandSpec spec = {
      "sim-vs-real",
      "the simulated scheme run as each real closed-loop run, both errors the same way",
      {{"RUN... | --all"}},
      "Does the simulated scheme predict the real one? For each real closed-loop run of the data\n"
      "pack (closed_loop/index.csv; RUN is its experiment name, session/experiment, or its folder)\n"
      "the simulated scheme of CONFIG (default configs/default.json: a SOM as the cloth, the\n"
      "simulated WAM and RGB-D camera, the vision chain, EMA + B-SOM, the MPC with the linear COM)\n"
      "runs with the run's trajectory (the pack's ref_<k>), Ts, Hp and W_V, the COM and B-SOM n 4\n"
      "with the authors' LUT row for that Ts, and the cloth = /som of the --cloth config (default\n"
      "configs/validation/bullet_som_n10.json), on the deterministic clock; --set overrides\n"
      "anything of the simulated run. Both runs are then put in the same form: at each vision\n"
      "state as update_som published it (20 Hz, the latest sample; the simulated run's log\n"
      "sampled at 20 Hz), the reference row of that time, the commanded and the measured TCP.\n"
      "The tracking error of each is KPI1's formula on the vision, 1/2 (RMSE||ref - vis||_L +\n"
      "RMSE||ref - vis||_R), over the vision states from t = 0 (the first command) to the end of\n"
      "the reference (and of the shorter of the two runs): on a real run, the pack's naive_KPI1_m.\n"
      "Beside it, clothmpc report's decomposition of each: (a) MPC, (b) robot, (c) cloth + vision,\n"
      "(d) total, and for the simulated run (e) tracking and (f) vision error.\n"
      "DIR (default runs/sim_vs_real) receives per run DIR/<experiment>/run (the simulated run),\n"
      "real/ and sim/ (the two in the same form, with clothmpc report's report.json and\n"
      "report.md) and comparison.json, and for all DIR/report.md, report.csv and report.png\n"
      "(tools/plot/sim_vs_real_plot.py; --no-plot skips it). A simulated run already in DIR with\n"
      "the same resolved config is not run again. -j N runs N simulations at a time (default 1).\n",
      {{"--all", "", "every run of the data pack's closed_loop/index.csv"},
       {"--cloth", "CONFIG", "the cloth: /som of CONFIG (default configs/validation/bullet_som_n10.json)"},
       {"--config", "CONFIG", "the simulated scheme (default configs/default.json)"},
       kSetFlag,
       {"--out", "DIR", "the output folder (default runs/sim_vs_real)"},
       {"-j", "N", "N simulations at a time (default 1)", false, {"--jobs"}},
       {"--no-plot", "", "no report.png"},
       {"--quiet", "", "print nothing", false, {"-q"}}},
      ""};
  return spec;
}

int SimVsRealCommand(const ParsedArgs& args) {
  const std::vector<std::string>& positional = args.positional();
  const std::vector<std::string> user_sets = args.All("--set");
  const fs::path cloth = args.Get("--cloth", (ProjectDir() / "configs" / "validation" / "bullet_som_n10.json").string());
  const fs::path config = args.Get("--config", (ProjectDir() / "configs" / "default.json").string());
  const fs::path out = args.Get("--out", (fs::path("runs") / "sim_vs_real").string());
  const bool all = args.Has("--all"), quiet = args.Has("--quiet"), plot = !args.Has("--no-plot");
  int threads = 1;
  if (args.Has("-j")) {
    const std::string v = args.Get("-j");
    char* end = nullptr;
    const long n = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || n < 1 || n > 256) throw InputError("-j " + v + ": expected an integer in [1, 256]");
    threads = static_cast<int>(n);
  }
  if (all && !positional.empty()) throw InputError("clothmpc sim-vs-real: --all takes no RUN; see --help");
  if (!all && positional.empty()) throw InputError("clothmpc sim-vs-real takes RUN... or --all; see --help");
  const Clock::time_point t_start = Clock::now();

  // --- Everything is read and checked first: bad input stops the command before anything is written.
  // The cloth: /som of the --cloth config (its /extends followed).
  const config::Document cloth_doc = config::Load(cloth);
  const json::json_pointer som_ptr("/som");
  if (!cloth_doc.value.contains(som_ptr) || !cloth_doc.value[som_ptr].is_object() || !cloth_doc.value[som_ptr].contains("plugin")) {
    throw InputError(cloth.string() + ": /som " + (cloth_doc.value.contains(som_ptr) ? "= " + config::ValueText(cloth_doc.value[som_ptr]) : "missing") +
                     "; expected the simulated cloth, a model entry {\"plugin\": \"model/...\", ...} (e.g. "
                     "configs/validation/bullet_som_n10.json)");
  }
  const json cloth_entry = cloth_doc.value[som_ptr];
  const fs::path data = DataDir();
  if (data.empty()) throw InputError("clothmpc sim-vs-real: the authors' data pack is not found ($CLOTHMPC_DATA, else ../shared/data)");
  const fs::path index_file = data / "closed_loop" / "index.csv";
  const std::vector<ClosedLoopIndexRow> index = ReadClosedLoopIndex(index_file);
  std::vector<ClosedLoopIndexRow> selected;
  if (all) {
    selected = index;
  } else {
    for (const std::string& named : positional) {
      const ClosedLoopIndexRow& r = FindRun(named, index, data);
      if (std::none_of(selected.begin(), selected.end(), [&](const ClosedLoopIndexRow& x) { return x.line == r.line; })) selected.push_back(r);
    }
  }
  std::vector<Job> jobs;
  const std::string model_lut = R"({"plugin": "model/linear_com", "n_rows": 4})";
  for (const ClosedLoopIndexRow& row : selected) {
    Job j;
    j.row = row;
    j.pack_dir = data / "closed_loop" / row.session / row.experiment;
    j.dir = out / row.experiment;
    // The run's settings each from its index line, so that a bad one is reported there.
    const std::string at = index_file.string() + ":" + std::to_string(row.line);
    std::vector<config::Override> o = {
        {"/reference/trajectory=" + std::to_string(row.traj), at},
        {"/reference/source=\"data_pack\"", "clothmpc sim-vs-real (the real node read the pack's ref_<k>{L,R}.csv)"},
        {"/controller/ts_s=" + Fmt(row.ts_s, "%.17g"), at},
        {"/controller/horizon_steps=" + std::to_string(row.hp), at},
        {"/observer/vision_weight=" + Fmt(row.w_v, "%.17g"), at},
        // The authors' LUT row for the run's Ts, as their node loaded it (data pack).
        {"/com=" + model_lut, "clothmpc sim-vs-real (the authors' LUT row)"},
        {"/bsom=" + model_lut, "clothmpc sim-vs-real (the authors' LUT row)"},
        {"/som=" + cloth_entry.dump(), cloth.string()}};
    for (const std::string& s : user_sets) o.push_back({s, "--set"});
    std::unique_ptr<runner::Experiment> ex = runner::Build(runner::LoadAndValidateOverrides(config, o));
    for (const config::Override& x : o) j.sets.push_back(x.assignment);
    j.resolved = ex->cfg.doc.value;
    j.reference = ex->trajectory;
    j.tcp_offset_m = j.resolved["controller"]["tcp_offset_m"].get<double>();
    j.real = RealSamples(j.pack_dir, j.reference, row.ts_s);
    jobs.push_back(std::move(j));
  }
  for (Job& j : jobs) {
    j.simulated_before = SimulatedBefore(j);
    if (j.simulated_before && !quiet) {
      std::fprintf(stderr, "sim-vs-real: %s: simulated before (%s), not run again\n", j.row.experiment.c_str(), (j.dir / "run").c_str());
    }
  }

  // --- The simulations, then the comparisons (cheap: recomputed every time).
  Simulate(jobs, config, threads, quiet);
  std::vector<json> rows;
  int failed = 0;
  for (const Job& j : jobs) {
    if (!j.error.empty()) {
      ++failed;
      continue;
    }
    const json c = Compare(j);
    if (!quiet) {
      std::fprintf(stderr, "sim-vs-real: %s: real %s mm, simulated %s mm (%s mm) -> %s\n", j.row.experiment.c_str(),
                   Fmt(1e3 * Get(c, "real", "tracking_error_m"), "%.1f").c_str(), Fmt(1e3 * Get(c, "sim", "tracking_error_m"), "%.1f").c_str(),
                   Fmt(1e3 * Get(c, "difference_m"), "%+.1f").c_str(), (j.dir / "comparison.json").c_str());
    }
    rows.push_back(c);
  }
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw RuntimeError(out.string() + ": cannot create folder: " + ec.message());
  WriteTables(out, rows, cloth.string() + " (/som: " + cloth_entry.dump() + ")", quiet);
  if (plot && !rows.empty()) {
    const std::string why = RunPythonScript(ProjectDir() / "tools" / "plot" / "sim_vs_real_plot.py", {out.string()});
    if (!why.empty()) std::fprintf(stderr, "clothmpc sim-vs-real: warning: plot skipped: %s\n", why.c_str());
  }
  if (!quiet) {
    std::fprintf(stderr, "sim-vs-real: %zu runs compared in %.0f s -> %s/report.{md,csv%s}\n", rows.size(),
                 std::chrono::duration<double>(Clock::now() - t_start).count(), out.c_str(), plot ? ",png" : "");
  }
  for (const Job& j : jobs) {
    if (!j.error.empty()) std::fprintf(stderr, "clothmpc sim-vs-real: %s: the simulated run failed (%s)\n", j.row.experiment.c_str(), j.error.c_str());
  }
  return failed > 0 ? 1 : 0;
}

}  // namespace clothmpc::app
