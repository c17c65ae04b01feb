#include "report_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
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
#include "clothmpc/mesh/frames.h"
#include "commands.h"
#include "python_script.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;
constexpr const char* kFormat = "clothmpc-report/1";

const char* kCol[6] = {"xL", "xR", "yL", "yR", "zL", "zR"};
const char* kCornerName[2] = {"left", "right"};
const char* kAxis[3] = {"x", "y", "z"};
const char* kOutcomeName[6] = {"none", "passed", "accepted", "late", "far", "invalid"};

enum class PlotMode { kAuto, kOff, kOn };

struct Options {
  fs::path run_dir;
  std::string corner = "both";
  PlotMode plot = PlotMode::kAuto;
  bool json = false;
};

Options ReadOptions(const ParsedArgs& p) {
  Options o;
  o.corner = p.Get("--corner", o.corner);
  if (o.corner != "left" && o.corner != "right" && o.corner != "both") {
    throw InputError("--corner " + o.corner + ": expected left, right or both");
  }
  const bool plot_on = p.Has("--plot"), plot_off = p.Has("--no-plot");
  if (plot_on && plot_off) throw InputError("--plot and --no-plot exclude each other");
  o.plot = plot_on ? PlotMode::kOn : plot_off ? PlotMode::kOff : PlotMode::kAuto;
  o.json = p.Has("--json");
  if (p.positional().size() != 1) throw InputError("clothmpc report takes exactly one RUN_DIR; see --help");
  o.run_dir = p.positional()[0];
  return o;
}

json ReadJsonFile(const fs::path& p, const char* what) {
  std::string s;
  try {
    s = ReadInputFile(p, kMaxJsonFileBytes, "a JSON file");
  } catch (const InputError& e) {
    throw InputError(e.issues().front() + "; " + what);
  }
  try {
    return json::parse(s);
  } catch (const json::parse_error& e) {
    // nlohmann reports a byte offset; turn it into a line for the one-line error.
    const std::string& text = s;
    const size_t at = std::min<size_t>(e.byte, text.size());
    const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
    throw InputError(p.string() + ":" + std::to_string(line) + ": not valid JSON");
  }
}

// log.csv by column name.
class Log {
 public:
  explicit Log(const fs::path& file) : file_(file) {
    CsvOptions o;
    o.has_header = true;
    o.allow_nan = true;
    table_ = ReadNumericCsv(file, o);
    for (size_t c = 0; c < table_.header.size(); ++c) {
      if (!index_.emplace(table_.header[c], c).second) {
        throw InputError(file.string() + ":1: column \"" + table_.header[c] + "\" appears twice");
      }
    }
  }
  size_t rows() const { return table_.rows.size(); }
  bool Has(const std::string& name) const { return index_.count(name) > 0; }
  size_t Col(const std::string& name) const {
    const auto it = index_.find(name);
    if (it == index_.end()) {
      throw InputError(file_.string() + ":1: no column \"" + name +
                       "\"; clothmpc report needs t_s, ref_*, tcp_des_*, tcp_act_*, and y_* or vis_*");
    }
    return it->second;
  }
  double At(size_t row, size_t col) const { return table_.rows[row][col]; }
  /// The six interleaved corner columns <prefix><xL..zR>_m.
  std::vector<Vec6> Corners(const std::string& prefix) const {
    size_t col[6];
    for (int i = 0; i < 6; ++i) col[i] = Col(prefix + kCol[i] + "_m");
    std::vector<Vec6> v(rows());
    for (size_t r = 0; r < rows(); ++r) {
      for (int i = 0; i < 6; ++i) v[r][i] = At(r, col[i]);
    }
    return v;
  }
  /// Whether any of the six corner columns of `prefix` is present (then all must be).
  bool HasCorners(const std::string& prefix) const {
    for (int i = 0; i < 6; ++i) {
      if (Has(prefix + kCol[i] + "_m")) return true;
    }
    return false;
  }
  std::vector<double> Column(const std::string& name) const {
    const size_t c = Col(name);
    std::vector<double> v(rows());
    for (size_t r = 0; r < rows(); ++r) v[r] = At(r, c);
    return v;
  }
  const fs::path& file() const { return file_; }

 private:
  fs::path file_;
  NumericTable table_;
  std::map<std::string, size_t> index_;
};

struct Pose {
  Vec3 p = Vec3::Constant(kNaN);
  Eigen::Matrix3d R = Eigen::Matrix3d::Constant(kNaN);
  bool valid() const { return p.allFinite() && R.allFinite(); }
};

std::vector<Pose> Poses(const Log& log, const std::string& prefix) {
  size_t c[7];
  const char* names[7] = {"x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"};
  for (int i = 0; i < 7; ++i) c[i] = log.Col(prefix + names[i]);
  std::vector<Pose> poses(log.rows());
  for (size_t r = 0; r < log.rows(); ++r) {
    Pose& pose = poses[r];
    pose.p = Vec3(log.At(r, c[0]), log.At(r, c[1]), log.At(r, c[2]));
    const Eigen::Quaterniond q(log.At(r, c[6]), log.At(r, c[3]), log.At(r, c[4]), log.At(r, c[5]));
    // A quaternion far from unit length is not a rotation; leave the row out.
    if (q.coeffs().allFinite() && std::abs(q.norm() - 1.0) < 1e-3) {
      pose.R = q.normalized().toRotationMatrix();
    }
  }
  return poses;
}

Vec3 Corner(const Vec6& v, int c) { return Vec3(v[c], v[2 + c], v[4 + c]); }

struct Window {
  std::string kind;  // camera_block, push, wind
  double t_start_s = 0, t_end_s = 0;
};

double WindowNumber(const json& w, const std::string& key, const std::string& ptr,
                    const fs::path& file) {
  if (!w.is_object() || !w.contains(key) || !w[key].is_number()) {
    throw InputError(file.string() + ": " + ptr + "/" + key + " missing or not a number; " +
                     "expected a time in s");
  }
  return w[key].get<double>();
}

// The disturbance windows (Sec. V-E). Camera blocking: /disturbances/camera_block and
// /sensor/occluders [{t_start_s, t_end_s}] (the host appends the first to the second; the
// union is taken, duplicates once). Pushes: /disturbances/push and /robot/pushes
// [{t_start_s, duration_s}]. Wind: /disturbances/wind {velocity_m_per_s, t_start_s, t_end_s},
// a window only when it blows (non-zero velocity).
std::vector<Window> ParseWindows(const json& cfg, const fs::path& file) {
  std::vector<Window> windows;
  if (!cfg.is_object()) return windows;
  auto list = [&](const std::string& ptr) {
    const json::json_pointer p(ptr);
    if (!cfg.contains(p) || cfg[p].is_null()) return json::array();
    const json& v = cfg[p];
    if (v.is_array()) return v;
    throw InputError(file.string() + ": " + ptr + " is " + std::string(v.type_name()) +
                     "; expected an array of windows");
  };
  auto add = [&](const Window& w) {
    if (!(w.t_end_s >= w.t_start_s)) {
      throw InputError(file.string() + ": a " + w.kind + " window ends before it starts (" +
                       std::to_string(w.t_start_s) + " .. " + std::to_string(w.t_end_s) + " s)");
    }
    for (const Window& o : windows) {
      if (o.kind == w.kind && o.t_start_s == w.t_start_s && o.t_end_s == w.t_end_s) return;
    }
    windows.push_back(w);
  };
  for (const char* ptr : {"/disturbances/camera_block", "/sensor/occluders"}) {
    const json blocks = list(ptr);
    for (size_t i = 0; i < blocks.size(); ++i) {
      const std::string at = std::string(ptr) + "/" + std::to_string(i);
      add({"camera_block", WindowNumber(blocks[i], "t_start_s", at, file), WindowNumber(blocks[i], "t_end_s", at, file)});
    }
  }
  for (const char* ptr : {"/disturbances/push", "/robot/pushes"}) {
    const json pushes = list(ptr);
    for (size_t i = 0; i < pushes.size(); ++i) {
      const std::string at = std::string(ptr) + "/" + std::to_string(i);
      const double t0 = WindowNumber(pushes[i], "t_start_s", at, file);
      add({"push", t0, t0 + WindowNumber(pushes[i], "duration_s", at, file)});
    }
  }
  const json::json_pointer wind_ptr("/disturbances/wind");
  if (cfg.contains(wind_ptr) && cfg[wind_ptr].is_object()) {
    const json& w = cfg[wind_ptr];
    bool blows = false;
    if (w.contains("velocity_m_per_s") && w["velocity_m_per_s"].is_array()) {
      for (const json& c : w["velocity_m_per_s"]) blows = blows || (c.is_number() && c.get<double>() != 0.0);
    }
    if (blows) {
      const double t0 = w.contains("t_start_s") ? WindowNumber(w, "t_start_s", "/disturbances/wind", file) : 0.0;
      const double t1 = w.contains("t_end_s") ? WindowNumber(w, "t_end_s", "/disturbances/wind", file)
                                              : std::numeric_limits<double>::infinity();
      add({"wind", t0, t1});
    }
  }
  return windows;
}

// One difference of Sec. V-F: per row an error vector per corner (or one for the TCP), NaN
// where an operand is NaN.
struct Difference {
  std::string key, label, definition;
  bool tcp_level = false;           // orientation: one vector for the TCP
  std::vector<Vec3> e[2];           // [corner] (tcp_level: e[0] only)
  std::vector<double> angle_rad;    // orientation differences only
  std::string unavailable;          // non-empty: not computed, why
};

struct Subset {
  std::string key, description;
  std::vector<char> in;
};

json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json Xyz(const Vec3& v) { return {{"x", Num(v.x())}, {"y", Num(v.y())}, {"z", Num(v.z())}}; }

json Stats(const std::vector<Vec3>& e, const std::vector<double>& t, const std::vector<char>& in) {
  int used = 0, nan_rows = 0;
  Vec3 sum = Vec3::Zero(), sumsq = Vec3::Zero(), maxabs = Vec3::Zero();
  double max_norm = -1, t_max = kNaN;
  for (size_t r = 0; r < e.size(); ++r) {
    if (!in[r]) continue;
    if (!e[r].allFinite()) {
      ++nan_rows;
      continue;
    }
    ++used;
    sum += e[r];
    sumsq += e[r].cwiseAbs2();
    maxabs = maxabs.cwiseMax(e[r].cwiseAbs());
    if (e[r].norm() > max_norm) {
      max_norm = e[r].norm();
      t_max = t[r];
    }
  }
  json j = {{"rows_used", used}, {"rows_excluded_nan", nan_rows}};
  if (used == 0) {
    for (const char* k : {"rmse_m", "max_abs_m", "mean_m", "rmse_norm_m", "max_norm_m", "t_max_norm_s"}) j[k] = nullptr;
    return j;
  }
  const Vec3 rmse = (sumsq / used).cwiseSqrt();
  j["rmse_m"] = Xyz(rmse);
  j["max_abs_m"] = Xyz(maxabs);
  j["mean_m"] = Xyz(sum / used);
  j["rmse_norm_m"] = Num(std::sqrt(sumsq.sum() / used));
  j["max_norm_m"] = Num(max_norm);
  j["t_max_norm_s"] = Num(t_max);
  return j;
}

json ScalarStats(const std::vector<double>& v, const std::vector<char>& in) {
  int used = 0;
  double sumsq = 0, mx = 0;
  for (size_t r = 0; r < v.size(); ++r) {
    if (!in[r] || !std::isfinite(v[r])) continue;
    ++used;
    sumsq += v[r] * v[r];
    mx = std::max(mx, std::abs(v[r]));
  }
  if (used == 0) return {{"rows_used", 0}, {"rmse_rad", nullptr}, {"max_rad", nullptr}};
  return {{"rows_used", used}, {"rmse_rad", std::sqrt(sumsq / used)}, {"max_rad", mx}};
}

// A table rendered as markdown or as aligned text.
struct Table {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
  std::string Markdown() const {
    std::ostringstream o;
    auto line = [&](const std::vector<std::string>& cells) {
      o << "|";
      for (const std::string& c : cells) o << " " << c << " |";
      o << "\n";
    };
    line(head);
    o << "|";
    for (size_t i = 0; i < head.size(); ++i) o << (i == 0 ? "---|" : "---:|");
    o << "\n";
    for (auto r : rows) {
      r.resize(head.size());
      line(r);
    }
    return o.str();
  }
  std::string Text(const std::string& indent) const {
    std::vector<size_t> w(head.size(), 0);
    for (size_t i = 0; i < head.size(); ++i) w[i] = Utf8Width(head[i]);
    for (const auto& r : rows) {
      if (r.size() == 1) continue;  // a note row: printed as it is
      for (size_t i = 0; i < r.size(); ++i) w[i] = std::max(w[i], Utf8Width(r[i]));
    }
    std::ostringstream o;
    auto line = [&](const std::vector<std::string>& cells) {
      o << indent;
      if (cells.size() == 1) {
        o << cells[0] << "\n";
        return;
      }
      for (size_t i = 0; i < cells.size(); ++i) {
        const std::string pad(w[i] - Utf8Width(cells[i]), ' ');
        o << (i == 0 ? cells[i] + pad : pad + cells[i]) << (i + 1 < cells.size() ? "  " : "");
      }
      o << "\n";
    };
    line(head);
    for (const auto& r : rows) line(r);
    return o.str();
  }
  static size_t Utf8Width(const std::string& s) {
    size_t n = 0;
    for (unsigned char ch : s) n += (ch & 0xC0) != 0x80;
    return n;
  }
};

std::string Mm(const json& v) {
  if (v.is_null()) return "–";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3f", v.get<double>() * 1e3);
  return buf;
}

std::vector<std::string> StatsRow(const std::string& label, const json& s) {
  std::vector<std::string> row = {label};
  for (const char* a : kAxis) row.push_back(s["rmse_m"].is_null() ? "–" : Mm(s["rmse_m"][a]));
  for (const char* a : kAxis) row.push_back(s["max_abs_m"].is_null() ? "–" : Mm(s["max_abs_m"][a]));
  row.push_back(Mm(s["rmse_norm_m"]));
  row.push_back(Mm(s["max_norm_m"]));
  const int nan_rows = s["rows_excluded_nan"].get<int>();
  row.push_back(std::to_string(s["rows_used"].get<int>()) + (nan_rows ? " (" + std::to_string(nan_rows) + " NaN)" : ""));
  return row;
}

const std::vector<std::string> kStatsHead = {"difference", "RMSE x", "RMSE y", "RMSE z", "max x", "max y",
                                             "max z", "RMSE ‖e‖", "max ‖e‖", "rows"};

// Runs tools/plot/run_report.py. Returns "" on success, else the one-line reason.
std::string Plot(const fs::path& run_dir, const std::string& corner) {
  const fs::path script = ProjectDir() / "tools" / "plot" / "run_report.py";
  const ScriptRun r = RunPlotScript(script, {run_dir.string(), "--corner", corner});
  switch (r.outcome) {
    case ScriptRun::Outcome::kOk:
      return "";
    case ScriptRun::Outcome::kScriptMissing:
      return "plot skipped: " + script.string() + " not found (set CLOTHMPC_PROJECT_DIR to the project)";
    case ScriptRun::Outcome::kNoInterpreter:
      if (!r.spawn_error.empty()) {
        return "plot skipped: no Python interpreter " + r.python + " (" + r.spawn_error +
               "); set $CLOTHMPC_PYTHON or install python3-matplotlib";
      }
      return "plot skipped: no Python interpreter " + r.python + "; set $CLOTHMPC_PYTHON";
    case ScriptRun::Outcome::kExited:
      if (r.status == kScriptMissingModule) {
        return "plot skipped: " + r.python + " lacks numpy or matplotlib (install python3-matplotlib, or set $CLOTHMPC_PYTHON)";
      }
      return "plot failed: " + r.python + " " + script.string() + " exited with status " + std::to_string(r.status);
    case ScriptRun::Outcome::kSignalled:
      break;
  }
  return "plot failed: " + r.python + " " + script.string() + " exited with status (signal)";
}

// Reads the run folder, writes report.json and report.md (atomically) and returns report.json;
// `text` receives the tables as printed (the corners of `corner`).
json MakeReport(const fs::path& dir, const std::string& corner, std::string& text_out) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": not a run folder (no such directory)");

  // --- Read everything first: a bad input stops the report before anything is written.
  const json cfg = ReadJsonFile(dir / "config.resolved.json", "a run folder holds config.resolved.json, log.csv, kpis.json");
  const json kpis = ReadJsonFile(dir / "kpis.json", "the run did not finish (kpis.json is written last)");
  const Log log(dir / "log.csv");
  const fs::path cfg_file = dir / "config.resolved.json";
  if (!cfg.is_object()) throw InputError(cfg_file.string() + ": is " + std::string(cfg.type_name()) + "; expected a JSON object");
  if (!kpis.is_object()) {
    throw InputError((dir / "kpis.json").string() + ": is " + std::string(kpis.type_name()) + "; expected a JSON object");
  }
  const json::json_pointer tcp_ptr("/controller/tcp_offset_m");
  if (!cfg.contains(tcp_ptr) || !cfg[tcp_ptr].is_number()) {
    throw InputError(cfg_file.string() + ": /controller/tcp_offset_m missing or not a number; expected Δh in m");
  }
  const double dh = cfg[tcp_ptr].get<double>();
  const std::vector<Window> all_windows = ParseWindows(cfg, cfg_file);

  const size_t n = log.rows();
  const std::vector<double> t = log.Column("t_s");
  const std::vector<Vec6> ref = log.Corners("ref_");
  // A real run's log has no y: the cloth's true corners are not measured, only seen.
  const bool has_y = log.HasCorners("y_");
  const bool has_vis = log.HasCorners("vis_");
  if (!has_y && !has_vis) {
    throw InputError(log.file().string() + ":1: no y_*_m and no vis_*_m columns; clothmpc report needs the lower corners, "
                     "true (y_*) or seen (vis_*)");
  }
  const std::vector<Vec6> y = has_y ? log.Corners("y_") : std::vector<Vec6>(n, Vec6::Constant(kNaN));
  const std::vector<Pose> des = Poses(log, "tcp_des_");
  const std::vector<Pose> act = Poses(log, "tcp_act_");
  const bool has_est = log.HasCorners("est_");
  const std::vector<Vec6> vis_held = has_vis ? log.Corners("vis_") : std::vector<Vec6>(n, Vec6::Constant(kNaN));
  const std::vector<Vec6> est = has_est ? log.Corners("est_") : std::vector<Vec6>();
  const std::vector<double> capture = log.Has("vis_capture_s") ? log.Column("vis_capture_s") : std::vector<double>(n, kNaN);
  // log.csv holds the latest sample on every row, delivered a latency later and held until the
  // next: comparing that with the other signals of the same row would count the latency and
  // the hold as vision error. The vision signal is therefore put back at its capture time:
  // each sample once, on the row whose time is its capture time (the paper plots the vision
  // data against its own timestamps); other rows have no vision value. Without capture times
  // the held signal is used as logged.
  std::vector<Vec6> vis = vis_held;
  if (has_vis && log.Has("vis_capture_s") && n > 1) {
    vis.assign(n, Vec6::Constant(kNaN));
    const double dt = (t[n - 1] - t[0]) / static_cast<double>(n - 1);
    for (size_t r = 0; r < n; ++r) {
      if (!std::isfinite(capture[r]) || (r > 0 && capture[r] == capture[r - 1])) continue;
      const long j = std::lround((capture[r] - t[0]) / dt);
      if (j >= 0 && static_cast<size_t>(j) < n && std::abs(t[j] - capture[r]) <= 0.5 * dt) vis[j] = vis_held[r];
    }
  }
  const std::vector<double> outcome = log.Has("vis_outcome") ? log.Column("vis_outcome") : std::vector<double>();
  // A window that covers the whole run (a wind from start to end) leaves nothing outside it:
  // it is reported, not used to leave rows out.
  std::vector<std::string> notes;
  std::vector<Window> windows;
  for (const Window& w : all_windows) {
    if (w.t_start_s <= t.front() && w.t_end_s >= t.back()) {
      char line[160];
      std::snprintf(line, sizeof(line), "%s %.3f .. %.3g s covers the whole run; no rows are left out for it",
                    w.kind.c_str(), w.t_start_s, w.t_end_s);
      notes.push_back(line);
    } else {
      windows.push_back(w);
    }
  }

  // The fixed offset of Sec. V-F ("the initial distance between them"): per corner, the lower
  // corner minus the actual TCP position at the first row. The same offset goes onto the
  // desired and the actual TCP, so (a) + (b) + (c) = (d) row by row.
  // Without y (a real run) the seen corners stand in for the true ones: the first row with a
  // vision sample and an actual TCP.
  Vec3 offset[2];
  size_t offset_row = 0;
  if (has_y) {
    for (int c = 0; c < 2; ++c) {
      offset[c] = Corner(y[0], c) - act[0].p;
      if (!offset[c].allFinite()) {
        throw InputError(log.file().string() + ":2: y_*_m or tcp_act_{x,y,z}_m is NaN in the first row; "
                         "the fixed offset (lower corner - TCP) needs both");
      }
    }
  } else {
    while (offset_row < n && !(vis[offset_row].allFinite() && act[offset_row].p.allFinite())) ++offset_row;
    if (offset_row == n) {
      throw InputError(log.file().string() + ": no row has both vis_*_m and tcp_act_{x,y,z}_m; the fixed offset "
                       "(seen lower corner - TCP, the log has no y_*_m) needs both");
    }
    for (int c = 0; c < 2; ++c) offset[c] = Corner(vis[offset_row], c) - act[offset_row].p;
  }
  const std::string offset_source = has_y ? "y" : "vis";

  // --- The differences of Sec. V-F.
  std::vector<Difference> diffs;
  auto corner_diff = [&](const std::string& key, const std::string& label, const std::string& definition,
                         auto&& fn) {
    Difference d;
    d.key = key, d.label = label, d.definition = definition;
    for (int c = 0; c < 2; ++c) {
      d.e[c].resize(n);
      for (size_t r = 0; r < n; ++r) d.e[c][r] = fn(r, c);
    }
    diffs.push_back(std::move(d));
  };
  corner_diff("a_mpc", "(a) MPC", "ref - (tcp_des + offset)",
              [&](size_t r, int c) -> Vec3 { return Corner(ref[r], c) - (des[r].p + offset[c]); });
  corner_diff("b_robot", "(b) Cartesian ctrl + robot", "tcp_des - tcp_act (position)",
              [&](size_t r, int c) -> Vec3 { return des[r].p - act[r].p; });
  corner_diff("c_cloth_vision", "(c) cloth + vision", "(tcp_act + offset) - vis",
              [&](size_t r, int c) -> Vec3 { return act[r].p + offset[c] - Corner(vis[r], c); });
  corner_diff("d_total", "(d) total", "ref - vis",
              [&](size_t r, int c) -> Vec3 { return Corner(ref[r], c) - Corner(vis[r], c); });
  corner_diff("e_tracking", "(e) tracking (KPI1)", "ref - y",
              [&](size_t r, int c) -> Vec3 { return Corner(ref[r], c) - Corner(y[r], c); });
  corner_diff("f_vision", "(f) vision error", "vis - y",
              [&](size_t r, int c) -> Vec3 { return Corner(vis[r], c) - Corner(y[r], c); });
  if (has_est) {
    corner_diff("g_estimate", "(g) observer estimate", "est - y",
                [&](size_t r, int c) -> Vec3 { return Corner(est[r], c) - Corner(y[r], c); });
  }
  if (!has_vis) {
    for (Difference& d : diffs) {
      if (d.definition.find("vis") != std::string::npos) d.unavailable = "log.csv has no vis_*_m columns";
    }
  }
  if (!has_y) {
    for (Difference& d : diffs) {
      if (d.key == "e_tracking" || d.key == "f_vision" || d.key == "g_estimate") {
        d.unavailable = "log.csv has no y_*_m columns (the cloth's true corners; a real run has none)";
      }
    }
  }
  // Orientation errors as positions over the rigid piece (Sec. V-F): the corner-line midpoint
  // sits at p_TCP + Δh z_T (z_T = -Z_L, eq. 2_localoffset), so an orientation error moves it by
  // Δh (z_T,a - z_T,b). The reference orientation is the TCP pose eq. (2_localoffset) gives
  // for the reference corner pair (straight down for a horizontal corner line).
  auto orientation_diff = [&](const std::string& key, const std::string& label, const std::string& definition,
                              auto&& other) {
    Difference d;
    d.key = key, d.label = label, d.definition = definition;
    d.tcp_level = true;
    d.e[0].assign(n, Vec3::Constant(kNaN));
    d.angle_rad.assign(n, kNaN);
    for (size_t r = 0; r < n; ++r) {
      const Eigen::Matrix3d Rb = other(r);
      if (!des[r].R.allFinite() || !Rb.allFinite()) continue;
      d.e[0][r] = dh * (des[r].R.col(2) - Rb.col(2));
      d.angle_rad[r] = Eigen::AngleAxisd(des[r].R.transpose() * Rb).angle();
    }
    diffs.push_back(std::move(d));
  };
  orientation_diff("a_orientation", "(a) MPC vs reference",
                   "tcp_offset_m * (z_T(tcp_des) - z_T(reference corners))", [&](size_t r) -> Eigen::Matrix3d {
                     if (!ref[r].allFinite()) return Eigen::Matrix3d::Constant(kNaN);
                     try {
                       return mesh::TcpFromCorners(mesh::Deinterleave(ref[r]), dh).linear();
                     } catch (const RuntimeError&) {  // a vertical corner line: no TCP orientation
                       return Eigen::Matrix3d::Constant(kNaN);
                     }
                   });
  orientation_diff("b_orientation", "(b) desired vs actual TCP",
                   "tcp_offset_m * (z_T(tcp_des) - z_T(tcp_act))", [&](size_t r) { return act[r].R; });

  // --- Subsets: every row, outside the camera blocks (the paper's 5.5/5.6 cm), outside every
  // window. A row is inside a window when its time or the capture time of the vision sample it
  // holds lies in it (a sample captured while the camera was blocked is stale data after it).
  auto inside = [&](size_t r, bool camera_only) {
    for (const Window& w : windows) {
      if (camera_only && w.kind != "camera_block") continue;
      const bool t_in = t[r] >= w.t_start_s && t[r] <= w.t_end_s;
      const bool c_in = std::isfinite(capture[r]) && capture[r] >= w.t_start_s && capture[r] <= w.t_end_s;
      if (t_in || c_in) return true;
    }
    return false;
  };
  std::vector<Subset> subsets = {{"all", "every row", std::vector<char>(n, 1)},
                                 {"outside_camera_block", "rows outside the camera_block windows", std::vector<char>(n)},
                                 {"outside_disturbances", "rows outside every disturbance window", std::vector<char>(n)}};
  for (size_t r = 0; r < n; ++r) {
    subsets[1].in[r] = !inside(r, true);
    subsets[2].in[r] = !inside(r, false);
  }

  // --- report.json
  json report;
  report["format"] = kFormat;
  report["run_dir"] = dir.string();
  report["rows"] = n;
  report["t_first_s"] = Num(t.front());
  report["t_last_s"] = Num(t.back());
  report["tcp_offset_m"] = dh;
  report["offset_definition"] = has_y ? "per corner: y - tcp_act position at the first row (t = t_first_s)"
                                      : "per corner: vis - tcp_act position at the first row with both (t = offset_t_s; the log has no y)";
  report["offset_t_s"] = Num(t[offset_row]);
  report["offset_m"] = {{"left", Xyz(offset[0])}, {"right", Xyz(offset[1])}};
  report["columns"] = {{"true_corners", has_y}, {"vision", has_vis}, {"estimate", has_est}, {"vis_capture_s", log.Has("vis_capture_s")},
                       {"vis_outcome", log.Has("vis_outcome")}};
  json jw = json::array();
  for (const Window& w : windows) jw.push_back({{"kind", w.kind}, {"t_start_s", w.t_start_s}, {"t_end_s", Num(w.t_end_s)}});
  report["windows"] = jw;
  json js = json::object();
  for (const Subset& s : subsets) {
    int k = 0;
    for (char c : s.in) k += c != 0;
    js[s.key] = {{"description", s.description}, {"rows", k}};
  }
  report["subsets"] = js;
  json jd = json::object();
  for (const Difference& d : diffs) {
    json j = {{"label", d.label}, {"definition", d.definition}};
    if (!d.unavailable.empty()) {
      j["unavailable"] = d.unavailable;
      jd[d.key] = j;
      continue;
    }
    for (const Subset& s : subsets) {
      if (d.tcp_level) {
        json st = Stats(d.e[0], t, s.in);
        st["angle"] = ScalarStats(d.angle_rad, s.in);
        j["tcp"][s.key] = st;
      } else {
        for (int c = 0; c < 2; ++c) j[kCornerName[c]][s.key] = Stats(d.e[c], t, s.in);
      }
    }
    jd[d.key] = j;
  }
  report["differences"] = jd;
  // KPI1 (eq. KPI1) from (e) over the logged rows; kpis.json's includes the t = 0 sample too.
  const json& e_all = jd["e_tracking"];
  double kpi1_log = e_all.contains("unavailable") ? kNaN : 0;
  for (int c = 0; c < 2 && !std::isnan(kpi1_log); ++c) {
    const json& r = e_all[kCornerName[c]]["all"]["rmse_m"];
    if (r.is_null()) {
      kpi1_log = kNaN;
      break;
    }
    kpi1_log += 0.5 * Vec3(r["x"].get<double>(), r["y"].get<double>(), r["z"].get<double>()).norm();
  }
  report["kpi1_from_log_m"] = Num(kpi1_log);
  report["kpi1_note"] = "kpi1_from_log_m: eq. (KPI1) over the logged rows; kpis.kpi1_m also counts the t = 0 sample";
  report["kpis"] = kpis;
  if (!outcome.empty()) {
    json counts = json::object();
    int rejected = 0;
    for (const char* name : kOutcomeName) counts[name] = 0;
    for (double v : outcome) {
      const int k = std::isfinite(v) ? static_cast<int>(std::lround(v)) : -1;
      if (k >= -1 && k <= 4) counts[kOutcomeName[k + 1]] = counts[kOutcomeName[k + 1]].get<int>() + 1;
      rejected += k >= 2 && k <= 4;
    }
    report["vision_outcome_rows"] = counts;
    report["vision_rejected_rows"] = rejected;
  }
  if (log.Has("robot_clipped_total")) {
    const std::vector<double> clipped = log.Column("robot_clipped_total");
    report["robot_clipped_total"] = Num(clipped.back());
  }
  report["notes"] = notes;

  // --- Tables (report.md, stdout), for the corners asked for.
  std::vector<int> corners;
  if (corner != "right") corners.push_back(0);
  if (corner != "left") corners.push_back(1);
  std::ostringstream md, text;
  md << "# Error decomposition: " << dir.string() << "\n\n"
     << "The differences of the paper's Sec. V-F (Error Analysis), per corner and axis, in mm. "
     << "offset = " << offset_source << " - actual TCP position at the first row" << (has_y ? "" : " with both") << " (t = "
     << t[offset_row] << " s); "
     << "(a) + (b) + (c) = (d) row by row. Rows with NaN in an operand are left out (\"NaN\").\n\n";
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%zu rows, t %.3f .. %.3f s, Δh %.3f m", n, t.front(), t.back(), dh);
  text << "clothmpc report " << dir.string() << "\n  " << buf << "\n";
  for (int c : corners) {
    Table tab{kStatsHead, {}};
    for (const Difference& d : diffs) {
      if (d.tcp_level) continue;
      if (!d.unavailable.empty()) {
        tab.rows.push_back({d.label + ": n/a, " + d.unavailable});
        continue;
      }
      tab.rows.push_back(StatsRow(d.label, jd[d.key][kCornerName[c]]["all"]));
    }
    std::snprintf(buf, sizeof(buf), "offset [%.1f, %.1f, %.1f] mm", offset[c].x() * 1e3, offset[c].y() * 1e3,
                  offset[c].z() * 1e3);
    md << "## " << kCornerName[c] << " lower corner (" << buf << ")\n\n" << tab.Markdown() << "\n";
    text << "\n  " << kCornerName[c] << " lower corner [mm], " << buf << "\n" << tab.Text("  ");
  }
  {
    Table tab{kStatsHead, {}};
    tab.head.push_back("max angle");
    for (const Difference& d : diffs) {
      if (!d.tcp_level) continue;
      std::vector<std::string> row = StatsRow(d.label, jd[d.key]["tcp"]["all"]);
      const json& a = jd[d.key]["tcp"]["all"]["angle"]["max_rad"];
      std::snprintf(buf, sizeof(buf), "%.4f°", a.is_null() ? kNaN : a.get<double>() * 180 / kPi);
      row.push_back(buf);
      tab.rows.push_back(row);
    }
    md << "## Orientation errors as positions over the rigid piece (Δh = " << dh * 1e3 << " mm; TCP, both corners)\n\n"
       << tab.Markdown() << "\n";
    text << "\n  orientation errors over the rigid piece [mm] (Δh " << dh * 1e3 << " mm)\n" << tab.Text("  ");
  }
  {
    md << "Definitions (per row; offset o = " << offset_source << " - tcp_act at the first row" << (has_y ? "" : " with both")
       << "; z_T = the TCP's z axis):\n\n";
    text << "  where ";
    bool first_def = true;
    for (const Difference& d : diffs) {
      md << "- " << d.label << ": " << d.definition << "\n";
      text << (first_def ? "" : ";\n        ") << d.label << " = " << d.definition;
      first_def = false;
    }
    md << "\n";
    text << "\n";
  }
  if (!windows.empty()) {
    md << "## Outside the disturbance windows\n\n";
    text << "\n  outside the disturbance windows [mm]\n";
    for (const Window& w : windows) {
      std::snprintf(buf, sizeof(buf), "- %s %.3f .. %.3f s\n", w.kind.c_str(), w.t_start_s, w.t_end_s);
      md << buf;
    }
    md << "\n";
    Table tab{kStatsHead, {}};
    for (int c : corners) {
      for (const char* key : {"d_total", "e_tracking", "f_vision"}) {
        const json& d = jd[key];
        if (d.contains("unavailable")) continue;
        for (const char* sub : {"outside_camera_block", "outside_disturbances"}) {
          tab.rows.push_back(StatsRow(std::string(kCornerName[c]) + " " + d["label"].get<std::string>() + ", " +
                                          (std::string(sub) == "outside_camera_block" ? "no camera block" : "no disturbance"),
                                      d[kCornerName[c]][sub]));
        }
      }
    }
    md << tab.Markdown() << "\n";
    text << tab.Text("  ");
  }
  {
    std::ostringstream k;
    k << "KPI1 " << Mm(kpis.value("kpi1_m", json(nullptr))) << " mm (kpis.json, with t = 0), "
      << Mm(Num(kpi1_log)) << " mm from (e) over the logged rows";
    if (report.contains("vision_outcome_rows")) {
      const json& oc = report["vision_outcome_rows"];
      k << "; vision outcomes per row: passed " << oc["passed"] << ", accepted " << oc["accepted"] << ", late "
        << oc["late"] << ", far " << oc["far"] << ", invalid " << oc["invalid"];
    }
    if (report.contains("robot_clipped_total")) k << "; robot clipped " << report["robot_clipped_total"];
    md << k.str() << ".\n";
    text << "\n  " << k.str() << "\n";
    for (const std::string& note : notes) {
      md << "\nNote: " << note << ".\n";
      text << "  note: " << note << "\n";
    }
  }

  // --- Write (atomically), then plot.
  WriteFileAtomically(dir / "report.json", report.dump(2) + "\n");
  WriteFileAtomically(dir / "report.md", md.str());
  text_out = text.str();
  return report;
}

}  // namespace

json WriteRunReport(const fs::path& dir) {
  std::string text;
  return MakeReport(dir, "both", text);
}

const CommandSpec& ReportSpec() {
  static const CommandSpec spec = {
      "report",
      "the error decomposition of one run (paper Sec. V-F)",
      {{"RUN_DIR"}},
      "The error decomposition of the paper's Sec. V-F over one run folder (config.resolved.json,\n"
      "log.csv, kpis.json), per corner and axis (RMSE, max |e|, mean):\n"
      "  (a) MPC            ref - (desired TCP + offset); orientation: MPC output vs the reference\n"
      "  (b) robot          desired TCP - actual TCP; orientation: desired vs actual\n"
      "                     (orientation errors as positions over the rigid piece, tcp_offset_m)\n"
      "  (c) cloth+vision   (actual TCP + offset) - vision\n"
      "  (d) total          ref - vision               (a) + (b) + (c) = (d) row by row\n"
      "  (e) tracking       ref - y (KPI1's error)     (f) vision error  vision - y\n"
      "offset per corner = y - actual TCP position at the first row (a log without y_*, a real\n"
      "run's: the first vision sample instead, and no (e), (f)). Rows with NaN in an operand\n"
      "are left out of that difference and counted; (d), (e), (f) are also given outside the\n"
      "camera-blocking windows and outside every disturbance window of /disturbances.\n"
      "Writes RUN_DIR/report.json and report.md (atomically) and, unless --no-plot, report.png and\n"
      "report.pdf with tools/plot/run_report.py (python: $CLOTHMPC_PYTHON, else /usr/bin/python3,\n"
      "else python3 on PATH; needs numpy and matplotlib). Without python or matplotlib the plot is\n"
      "skipped with a warning (exit 0); with --plot that is a failure (exit 1).\n",
      {{"--corner", "C", "left, right or both (default): the corners printed, written to report.md\nand plotted (report.json: both)"},
       {"--no-plot", "", "write no report.png / report.pdf"},
       {"--plot", "", "the plot is required: without python or matplotlib exit 1"},
       {"--json", "", "print report.json instead of the tables"}},
      ""};
  return spec;
}

int ReportCommand(const ParsedArgs& args) {
  const Options opt = ReadOptions(args);
  const fs::path dir = opt.run_dir;
  std::string text;
  const json report = MakeReport(dir, opt.corner, text);
  if (opt.json) {
    std::cout << report.dump(2) << "\n";
  } else {
    std::cout << text;
  }
  std::string plot_error;
  if (opt.plot != PlotMode::kOff) plot_error = Plot(dir, opt.corner);
  std::ostream& info = opt.json ? std::cerr : std::cout;
  if (!plot_error.empty()) {
    std::cerr << (opt.plot == PlotMode::kOn ? "clothmpc report: " : "clothmpc report: warning: ") << plot_error << "\n";
  }
  if (!opt.json) {
    info << "  wrote " << dir.string() << "/{report.json, report.md"
         << (opt.plot != PlotMode::kOff && plot_error.empty() ? ", report.png, report.pdf" : "") << "}\n";
  }
  return !plot_error.empty() && opt.plot == PlotMode::kOn ? 1 : 0;
}

}  // namespace clothmpc::app
