#include "clothmpc/reference/trajectory.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/common/json_limits.h"

namespace clothmpc::reference {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kPi = 3.14159265358979323846;
// At most this many rows in all (5.5 h at the shortest Ts, 10 ms): a hostile file of huge
// step counts must be rejected, not exhaust the memory.
constexpr long long kMaxRows = 2000000;
// "decimate" may name a file that decimates another; deeper than this is a cycle.
constexpr int kMaxDecimateDepth = 8;

class SegmentReader {
 public:
  SegmentReader(std::string file, const json& j, std::string pointer)
      : file_(std::move(file)), j_(j), ptr_(std::move(pointer)) {}

  [[noreturn]] void Fail(const std::string& key, const json& value,
                         const std::string& allowed) const {
    const std::string p = key.empty() ? ptr_ : ptr_ + "/" + key;
    std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
    if (text.size() > 60) text = text.substr(0, 57) + "...";
    throw InputError(file_ + ": " + p + " = " + text + "; " + allowed);
  }
  int Steps(const std::string& key) const {
    if (!j_.contains(key)) Fail(key, nullptr, "expected an integer >= 1");
    const json& v = j_[key];
    if (!v.is_number_integer() || v.get<long long>() < 1) Fail(key, v, "expected an integer >= 1");
    if (v.get<long long>() > kMaxRows) Fail(key, v, "expected an integer in [1, " + std::to_string(kMaxRows) + "] (rows)");
    return v.get<int>();
  }
  double Number(const json& v, const std::string& key) const {
    if (!v.is_number() || !std::isfinite(v.get<double>())) Fail(key, v, "expected a number");
    return v.get<double>();
  }
  double Number(const std::string& key) const {
    if (!j_.contains(key)) Fail(key, nullptr, "expected a number");
    return Number(j_[key], key);
  }
  Eigen::Vector3d Vec3(const json& v, const std::string& key) const {
    if (!v.is_array() || v.size() != 3) Fail(key, v, "expected an array of 3 numbers [m]");
    return {Number(v[0], key), Number(v[1], key), Number(v[2], key)};
  }
  Eigen::Vector3d Vec3(const std::string& key) const {
    if (!j_.contains(key)) Fail(key, nullptr, "expected an array of 3 numbers [m]");
    return Vec3(j_[key], key);
  }
  int Axis(const json& v, const std::string& key) const {
    if (v == "x") return 0;
    if (v == "y") return 1;
    if (v == "z") return 2;
    Fail(key, v, "expected one of \"x\", \"y\", \"z\"");
  }
  const json& j() const { return j_; }
  const std::string& ptr() const { return ptr_; }

 private:
  std::string file_;
  const json& j_;
  std::string ptr_;
};

struct Corners {
  Eigen::Vector3d left, right;
};

Row ToRow(const Corners& c) {
  Row r;
  r << c.left.x(), c.right.x(), c.left.y(), c.right.y(), c.left.z(), c.right.z();
  return r;
}

Corners FromRow(const Row& r) { return {{r[0], r[2], r[4]}, {r[1], r[3], r[5]}}; }

void AppendSegmentRows(const std::string& file, const json& seg, const std::string& ptr,
                       std::vector<Row>& rows);

// One segment, within the row budget: each segment's count is checked before its rows are made.
void AppendSegment(const std::string& file, const json& seg, const std::string& ptr,
                   std::vector<Row>& rows) {
  if (seg.is_object()) {
    long long n = 0;
    if (seg.contains("hold") && seg["hold"].is_number_integer()) n = seg["hold"].get<long long>();
    if (seg.contains("steps") && seg["steps"].is_number_integer()) n = std::max(n, seg["steps"].get<long long>());
    if (n > 0 && static_cast<long long>(rows.size()) + n > kMaxRows) {
      SegmentReader(file, seg, ptr).Fail(seg.contains("hold") ? "hold" : "steps", seg.contains("hold") ? seg["hold"] : seg["steps"],
                                         "the trajectory would exceed " + std::to_string(kMaxRows) + " rows");
    }
  }
  AppendSegmentRows(file, seg, ptr, rows);
}

void AppendSegmentRows(const std::string& file, const json& seg, const std::string& ptr,
                       std::vector<Row>& rows) {
  SegmentReader in(file, seg, ptr);
  if (!seg.is_object()) in.Fail("", seg, "expected a segment object (hold, move_m, ramps, arc, yaw_deg, sine)");
  const Corners base = FromRow(rows.back());
  auto push_offset = [&](const Eigen::Vector3d& off) {
    rows.push_back(ToRow({base.left + off, base.right + off}));
  };
  if (seg.contains("hold")) {
    const int n = in.Steps("hold");
    for (int i = 0; i < n; ++i) rows.push_back(rows.back());
    return;
  }
  if (seg.contains("ramps")) {
    const int m = in.Steps("steps");
    const json& ramps = seg["ramps"];
    if (!ramps.is_array() || ramps.empty()) in.Fail("ramps", ramps, "expected a list of ramps");
    struct Ramp {
      int axis, start, steps;
      double delta;
    };
    std::vector<Ramp> list;
    for (size_t i = 0; i < ramps.size(); ++i) {
      SegmentReader r(file, ramps[i], ptr + "/ramps/" + std::to_string(i));
      if (!ramps[i].is_object()) r.Fail("", ramps[i], "expected a ramp {\"axis\", \"start\", \"steps\", \"delta_m\"}");
      const json start_v = ramps[i].value("start", json(0));
      if (!start_v.is_number_integer() || start_v.get<long long>() < 0 || start_v.get<long long>() > kMaxRows) {
        r.Fail("start", start_v, "expected an integer >= 0");
      }
      const int start = start_v.get<int>();
      list.push_back({r.Axis(ramps[i].value("axis", json()), "axis"), start, r.Steps("steps"),
                      r.Number("delta_m")});
    }
    for (int row = 1; row <= m; ++row) {
      Eigen::Vector3d off = Eigen::Vector3d::Zero();
      for (const Ramp& r : list) {
        off[r.axis] += r.delta * std::clamp(static_cast<double>(row - r.start) / r.steps, 0.0, 1.0);
      }
      push_offset(off);
    }
    return;
  }
  if (seg.contains("arc")) {
    const int m = in.Steps("steps");
    SegmentReader a(file, seg["arc"], ptr + "/arc");
    if (!seg["arc"].is_object()) a.Fail("", seg["arc"], "expected {\"plane\", \"radius_m\", \"from_deg\", \"to_deg\"}");
    const json plane_v = seg["arc"].value("plane", json(""));
    const std::string plane = plane_v.is_string() ? plane_v.get<std::string>() : "";
    if (plane.size() != 2) a.Fail("plane", seg["arc"].value("plane", json()), "expected \"xy\", \"xz\" or \"yz\"");
    const int ax0 = a.Axis(std::string(1, plane[0]), "plane");
    const int ax1 = a.Axis(std::string(1, plane[1]), "plane");
    const double r = a.Number("radius_m");
    const double th0 = a.Number("from_deg") * kPi / 180, th1 = a.Number("to_deg") * kPi / 180;
    for (int i = 1; i <= m; ++i) {
      const double th = th0 + (th1 - th0) * i / m;
      Eigen::Vector3d off = Eigen::Vector3d::Zero();
      off[ax0] = r * (std::cos(th0) - std::cos(th));
      off[ax1] = r * (std::sin(th) - std::sin(th0));
      push_offset(off);
    }
    return;
  }
  if (seg.contains("yaw_deg")) {
    const int m = in.Steps("steps");
    const double psi = in.Number("yaw_deg") * kPi / 180;
    const json about_v = seg.value("about", json("centre"));
    const std::string about = about_v.is_string() ? about_v.get<std::string>() : "";
    Eigen::Vector3d pivot;
    if (about == "centre") {
      pivot = 0.5 * (base.left + base.right);
    } else if (about == "left") {
      pivot = base.left;
    } else if (about == "right") {
      pivot = base.right;
    } else {
      in.Fail("about", seg["about"], "expected one of \"centre\", \"left\", \"right\"");
    }
    for (int i = 1; i <= m; ++i) {
      const Eigen::Matrix3d R = Eigen::AngleAxisd(psi * i / m, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      rows.push_back(ToRow({pivot + R * (base.left - pivot), pivot + R * (base.right - pivot)}));
    }
    return;
  }
  if (seg.contains("sine")) {
    const int m = in.Steps("steps");
    SegmentReader s(file, seg["sine"], ptr + "/sine");
    if (!seg["sine"].is_object()) s.Fail("", seg["sine"], "expected {\"axis\", \"amplitude_m\", \"periods\"}");
    const int axis = s.Axis(seg["sine"].value("axis", json()), "axis");
    const double amp = s.Number("amplitude_m"), periods = s.Number("periods");
    const Eigen::Vector3d move = seg.contains("move_m") ? in.Vec3("move_m") : Eigen::Vector3d::Zero();
    for (int i = 1; i <= m; ++i) {
      Eigen::Vector3d off = move * static_cast<double>(i) / m;
      off[axis] += amp * std::sin(2 * kPi * periods * i / m);
      push_offset(off);
    }
    return;
  }
  if (seg.contains("move_m")) {
    const int m = in.Steps("steps");
    const Eigen::Vector3d total = in.Vec3("move_m");
    const Eigen::Vector3d first = seg.contains("first_offset_m") ? in.Vec3("first_offset_m")
                                                                 : Eigen::Vector3d(total / m);
    for (int i = 1; i <= m; ++i) {
      // linspace(first, total, m) per axis: the authors' CreateRef ramps.
      const double t = m == 1 ? 1.0 : static_cast<double>(i - 1) / (m - 1);
      push_offset(first + t * (total - first));
    }
    return;
  }
  in.Fail("", seg, "unknown segment; expected one of hold, move_m, ramps, arc, yaw_deg, sine");
}

// Rows from `first` on must be positions a robot can be sent to: finite and within
// kMaxCoordinateM of the base (a huge radius or offset overflows, or is a unit error).
constexpr double kMaxCoordinateM = 10.0;
void CheckRows(const std::string& file, const std::string& ptr, const std::vector<Row>& rows, size_t first) {
  for (size_t i = first; i < rows.size(); ++i) {
    if (!rows[i].allFinite() || rows[i].cwiseAbs().maxCoeff() > kMaxCoordinateM) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "row %zu = [%g, %g, %g, %g, %g, %g]", i, rows[i][0], rows[i][1], rows[i][2],
                    rows[i][3], rows[i][4], rows[i][5]);
      throw InputError(file + ": " + ptr + " makes " + buf + "; expected finite positions within " +
                       std::to_string(static_cast<int>(kMaxCoordinateM)) + " m of the base [m]");
    }
  }
}

json ReadJson(const fs::path& path) {
  const std::string text = ReadInputFile(path, kMaxJsonFileBytes, "a trajectory file");
  try {
    return ParseJsonBounded(text, path.string());
  } catch (const json::exception& e) {  // bad JSON, or a number beyond range (1e999)
    throw InputError(path.string() + ": invalid JSON: " + e.what());
  }
}

Trajectory LoadTrajectoryJson(const fs::path& path, int depth);

Trajectory LoadTrajectoryFileAt(const fs::path& path, int depth) {
  try {
    return LoadTrajectoryJson(path, depth);
  } catch (const json::exception& e) {
    // A backstop for a value of the wrong JSON type that no check above names.
    throw InputError(path.string() + ": not a valid clothmpc-trajectory/1 file: " + e.what());
  }
}

Trajectory LoadTrajectoryJson(const fs::path& path, int depth) {
  const json j = ReadJson(path);
  const std::string file = path.string();
  if (!j.is_object() || !j.contains("format") || j["format"] != "clothmpc-trajectory/1") {
    throw InputError(file + ": /format = " + (j.is_object() && j.contains("format") ? j["format"].dump(-1, ' ', false, json::error_handler_t::replace).substr(0, 60) : "(missing)") +
                     "; expected \"clothmpc-trajectory/1\"");
  }
  Trajectory t;
  if (j.contains("name") && !j["name"].is_string()) {
    SegmentReader(file, j, "").Fail("name", j["name"], "expected a string");
  }
  t.name = j.value("name", path.stem().string());
  t.source = file;
  if (j.contains("decimate")) {
    SegmentReader d(file, j["decimate"], "/decimate");
    const json& dj = j["decimate"];
    if (!dj.is_object() || !dj.contains("file") || !dj["file"].is_string() || dj["file"].get<std::string>().empty()) {
      d.Fail("file", dj.is_object() ? dj.value("file", json()) : dj, "expected the path of another trajectory file (a string)");
    }
    if (depth >= kMaxDecimateDepth) {
      d.Fail("file", dj["file"], "decimate chain deeper than " + std::to_string(kMaxDecimateDepth) + " files (cyclic?)");
    }
    const int factor = d.Steps("factor");
    const double round = dj.contains("round_m") ? d.Number(dj["round_m"], "round_m") : 0.0;
    const Trajectory full = LoadTrajectoryFileAt(path.parent_path() / dj["file"].get<std::string>(), depth + 1);
    for (int i = 0; i < full.size(); i += factor) {
      Row r = full.rows[i];
      if (round > 0) {
        for (int c = 0; c < 6; ++c) r[c] = std::round(r[c] / round) * round;
      }
      t.rows.push_back(r);
    }
    return t;
  }
  SegmentReader top(file, j, "");
  if (!j.contains("start") || !j["start"].is_object()) top.Fail("start", j.value("start", json()), "expected {\"left_m\": [x,y,z], \"right_m\": [x,y,z]}");
  SegmentReader start(file, j["start"], "/start");
  t.rows.push_back(ToRow({start.Vec3("left_m"), start.Vec3("right_m")}));
  if (!j.contains("segments") || !j["segments"].is_array()) top.Fail("segments", j.value("segments", json()), "expected a list of segments");
  CheckRows(file, "/start", t.rows, 0);
  for (size_t i = 0; i < j["segments"].size(); ++i) {
    const size_t before = t.rows.size();
    const std::string ptr = "/segments/" + std::to_string(i);
    AppendSegment(file, j["segments"][i], ptr, t.rows);
    CheckRows(file, ptr, t.rows, before);
  }
  return t;
}

}  // namespace

Trajectory LoadTrajectoryFile(const fs::path& path) { return LoadTrajectoryFileAt(path, 0); }

Trajectory LoadCsvPair(const fs::path& left_csv, const fs::path& right_csv) {
  CsvOptions opt;
  opt.expected_cols = 3;
  const NumericTable l = ReadNumericCsv(left_csv, opt), r = ReadNumericCsv(right_csv, opt);
  if (l.rows.size() != r.rows.size()) {
    throw InputError(right_csv.string() + ": " + std::to_string(r.rows.size()) + " rows, but " +
                     left_csv.string() + " has " + std::to_string(l.rows.size()));
  }
  Trajectory t;
  t.name = left_csv.stem().string();
  t.source = left_csv.string() + " + " + right_csv.string();
  for (size_t i = 0; i < l.rows.size(); ++i) {
    Row row;
    row << l.rows[i][0], r.rows[i][0], l.rows[i][1], r.rows[i][1], l.rows[i][2], r.rows[i][2];
    t.rows.push_back(row);
  }
  CheckRows(t.source, "the files", t.rows, 0);
  return t;
}

Trajectory ResolveNumbered(int k, const std::string& source, const fs::path& project_dir,
                           const fs::path& data_dir) {
  const fs::path own = project_dir / "configs" / "trajectories" / ("traj" + std::to_string(k) + ".json");
  const fs::path left = data_dir / "trajectories" / ("ref_" + std::to_string(k) + "L.csv");
  const fs::path right = data_dir / "trajectories" / ("ref_" + std::to_string(k) + "R.csv");
  std::error_code ec;
  const bool have_own = fs::exists(own, ec);
  const bool have_pack = !data_dir.empty() && fs::exists(left, ec) && fs::exists(right, ec);
  if ((source == "project" || source == "auto") && have_own) return LoadTrajectoryFile(own);
  if ((source == "data_pack" || source == "auto") && have_pack) return LoadCsvPair(left, right);
  std::string looked;
  if (source != "data_pack") looked += own.string();
  if (source != "project") {
    looked += (looked.empty() ? "" : ", ") +
              (data_dir.empty() ? std::string("the data pack (absent: set CLOTHMPC_DATA)") : left.string());
  }
  throw InputError("trajectory " + std::to_string(k) + " not found (source \"" + source +
                   "\"); looked at " + looked);
}

std::vector<Row> Window(const Trajectory& t, int k, int count) {
  std::vector<Row> w;
  w.reserve(count);
  for (int i = 0; i < count; ++i) w.push_back(t.rows[std::min(k + i, t.size() - 1)]);
  return w;
}

}  // namespace clothmpc::reference
