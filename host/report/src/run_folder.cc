// Reading a run folder (run_folder.h): the JSON files, log.csv by column name, the poses, the
// disturbance windows of the config.
#include "run_folder.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"

namespace clothmpc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* kCol[6] = {"xL", "xR", "yL", "yR", "zL", "zR"};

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

double WindowNumber(const json& w, const std::string& key, const std::string& ptr, const fs::path& file) {
  if (!w.is_object() || !w.contains(key) || !w[key].is_number()) {
    throw InputError(file.string() + ": " + ptr + "/" + key + " missing or not a number; " + "expected a time in s");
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
    throw InputError(file.string() + ": " + ptr + " is " + std::string(v.type_name()) + "; expected an array of windows");
  };
  auto add = [&](const Window& w) {
    if (!(w.t_end_s >= w.t_start_s)) {
      throw InputError(file.string() + ": a " + w.kind + " window ends before it starts (" + std::to_string(w.t_start_s) +
                       " .. " + std::to_string(w.t_end_s) + " s)");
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

// log.csv holds the latest sample on every row, delivered a latency later and held until the
// next: comparing that with the other signals of the same row would count the latency and
// the hold as vision error. The vision signal is therefore put back at its capture time:
// each sample once, on the row whose time is its capture time (the paper plots the vision
// data against its own timestamps); other rows have no vision value. Without capture times
// the held signal is used as logged.
std::vector<Vec6> VisionAtCaptureTimes(const RunSignals& s, const std::vector<Vec6>& vis_held) {
  const size_t n = s.n;
  if (!s.has_vis || !s.has_capture || n <= 1) return vis_held;
  std::vector<Vec6> vis(n, Vec6::Constant(kNaN));
  const double dt = (s.t[n - 1] - s.t[0]) / static_cast<double>(n - 1);
  for (size_t r = 0; r < n; ++r) {
    if (!std::isfinite(s.capture[r]) || (r > 0 && s.capture[r] == s.capture[r - 1])) continue;
    const long j = std::lround((s.capture[r] - s.t[0]) / dt);
    if (j >= 0 && static_cast<size_t>(j) < n && std::abs(s.t[j] - s.capture[r]) <= 0.5 * dt) vis[j] = vis_held[r];
  }
  return vis;
}

}  // namespace

// Reads everything first: a bad input stops the report before anything is written.
RunSignals ReadRun(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": not a run folder (no such directory)");
  RunSignals s;
  const json cfg = ReadJsonFile(dir / "config.resolved.json", "a run folder holds config.resolved.json, log.csv, kpis.json");
  s.kpis = ReadJsonFile(dir / "kpis.json", "the run did not finish (kpis.json is written last)");
  const Log log(dir / "log.csv");
  const fs::path cfg_file = dir / "config.resolved.json";
  if (!cfg.is_object()) throw InputError(cfg_file.string() + ": is " + std::string(cfg.type_name()) + "; expected a JSON object");
  if (!s.kpis.is_object()) {
    throw InputError((dir / "kpis.json").string() + ": is " + std::string(s.kpis.type_name()) + "; expected a JSON object");
  }
  const json::json_pointer tcp_ptr("/controller/tcp_offset_m");
  if (!cfg.contains(tcp_ptr) || !cfg[tcp_ptr].is_number()) {
    throw InputError(cfg_file.string() + ": /controller/tcp_offset_m missing or not a number; expected Δh in m");
  }
  s.dh = cfg[tcp_ptr].get<double>();
  s.all_windows = ParseWindows(cfg, cfg_file);

  s.log_file = log.file();
  s.n = log.rows();
  const size_t n = s.n;
  s.t = log.Column("t_s");
  s.ref = log.Corners("ref_");
  // A real run's log has no y: the cloth's true corners are not measured, only seen.
  s.has_y = log.HasCorners("y_");
  s.has_vis = log.HasCorners("vis_");
  if (!s.has_y && !s.has_vis) {
    throw InputError(log.file().string() + ":1: no y_*_m and no vis_*_m columns; clothmpc report needs the lower corners, "
                     "true (y_*) or seen (vis_*)");
  }
  s.y = s.has_y ? log.Corners("y_") : std::vector<Vec6>(n, Vec6::Constant(kNaN));
  s.des = Poses(log, "tcp_des_");
  s.act = Poses(log, "tcp_act_");
  s.has_est = log.HasCorners("est_");
  const std::vector<Vec6> vis_held = s.has_vis ? log.Corners("vis_") : std::vector<Vec6>(n, Vec6::Constant(kNaN));
  s.est = s.has_est ? log.Corners("est_") : std::vector<Vec6>();
  s.has_capture = log.Has("vis_capture_s");
  s.capture = s.has_capture ? log.Column("vis_capture_s") : std::vector<double>(n, kNaN);
  s.vis = VisionAtCaptureTimes(s, vis_held);
  s.has_outcome = log.Has("vis_outcome");
  s.outcome = s.has_outcome ? log.Column("vis_outcome") : std::vector<double>();
  if (log.Has("robot_clipped_total")) s.robot_clipped_total = log.Column("robot_clipped_total").back();
  return s;
}

}  // namespace clothmpc::report
