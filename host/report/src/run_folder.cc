// Reading a run folder (run_folder.h): its settings and kpis.json as runner::ReadRunRecord reads
// them, log.csv by column name, the poses, the disturbance windows of the run.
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
#include "clothmpc/runner/run_record.h"

namespace clothmpc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* kCol[6] = {"xL", "xR", "yL", "yR", "zL", "zR"};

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

// The list `key` of a component entry (the sensor's occluders, the robot's pushes), empty when
// the entry has none.
json EntryList(const json& entry, const std::string& key, const std::string& ptr, const fs::path& file) {
  if (!entry.is_object() || !entry.contains(key) || entry[key].is_null()) return json::array();
  const json& v = entry[key];
  if (v.is_array()) return v;
  throw InputError(file.string() + ": " + ptr + " is " + std::string(v.type_name()) + "; expected an array of windows");
}

// The disturbance windows (Sec. V-E). Camera blocking: /disturbances/camera_block and the
// sensor's occluders [{t_start_s, t_end_s}] (the host appends the first to the second; the
// union is taken, duplicates once). Pushes: /disturbances/push and the robot's pushes
// [{t_start_s, duration_s}]. Wind: /disturbances/wind, a window only when it blows (non-zero
// velocity).
std::vector<Window> RunWindows(const runner::RunRecord& run) {
  const runner::ExperimentSpec& spec = run.spec;
  const fs::path& file = run.config_file;
  std::vector<Window> windows;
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
  // Each list with the key of its windows' end: t_end_s, or duration_s after t_start_s.
  struct Source {
    const char* kind;
    std::string pointer;
    json list;
    const char* end_key;
  };
  const Source sources[] = {
      {"camera_block", "/disturbances/camera_block", spec.disturbances.camera_block, "t_end_s"},
      {"camera_block", "/sensor/occluders", EntryList(spec.components.sensor, "occluders", "/sensor/occluders", file), "t_end_s"},
      {"push", "/disturbances/push", spec.disturbances.push, "duration_s"},
      {"push", "/robot/pushes", EntryList(spec.components.robot, "pushes", "/robot/pushes", file), "duration_s"}};
  for (const Source& source : sources) {
    const bool relative_end = std::string(source.end_key) == "duration_s";
    for (size_t i = 0; i < source.list.size(); ++i) {
      const std::string at = source.pointer + "/" + std::to_string(i);
      const double t0 = WindowNumber(source.list[i], "t_start_s", at, file);
      const double end = WindowNumber(source.list[i], source.end_key, at, file);
      add({source.kind, t0, relative_end ? t0 + end : end});
    }
  }
  const runner::WindSpec& wind = spec.disturbances.wind;
  if ((wind.velocity_m_per_s.array() != 0.0).any()) add({"wind", wind.t_start_s, wind.t_end_s});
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
  const runner::RunRecord run = runner::ReadRunRecord(dir);
  RunSignals s;
  s.kpis = run.kpis;
  const Log log(run.log_file);
  s.dh = run.spec.controller.tcp_offset_m;
  s.all_windows = RunWindows(run);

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
