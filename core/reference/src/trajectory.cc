#include "clothmpc/reference/trajectory.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"

namespace clothmpc::reference {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kPi = 3.14159265358979323846;

class SegmentReader {
 public:
  SegmentReader(std::string file, const json& j, std::string pointer)
      : file_(std::move(file)), j_(j), ptr_(std::move(pointer)) {}

  [[noreturn]] void Fail(const std::string& key, const json& value,
                         const std::string& allowed) const {
    const std::string p = key.empty() ? ptr_ : ptr_ + "/" + key;
    throw InputError(file_ + ": " + p + " = " + value.dump() + "; " + allowed);
  }
  int Steps(const std::string& key) const {
    if (!j_.contains(key)) Fail(key, nullptr, "expected an integer >= 1");
    const json& v = j_[key];
    if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 10000000) {
      Fail(key, v, "expected an integer >= 1");
    }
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

void AppendSegment(const std::string& file, const json& seg, const std::string& ptr,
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
      const int start = ramps[i].value("start", 0);
      if (start < 0) r.Fail("start", ramps[i]["start"], "expected an integer >= 0");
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
    const std::string plane = seg["arc"].value("plane", "");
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
    const std::string about = seg.value("about", "centre");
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

json ReadJson(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path.string() + ": is a directory, expected a trajectory file");
  std::ifstream in(path);
  if (!in) throw InputError(path.string() + ": cannot open trajectory file");
  std::stringstream text;
  text << in.rdbuf();
  try {
    return json::parse(text.str());
  } catch (const json::parse_error& e) {
    throw InputError(path.string() + ": invalid JSON: " + e.what());
  }
}

}  // namespace

Trajectory LoadTrajectoryFile(const fs::path& path) {
  const json j = ReadJson(path);
  const std::string file = path.string();
  if (!j.is_object() || j.value("format", "") != "clothmpc-trajectory/1") {
    throw InputError(file + ": /format = " + (j.is_object() && j.contains("format") ? j["format"].dump() : "(missing)") +
                     "; expected \"clothmpc-trajectory/1\"");
  }
  Trajectory t;
  t.name = j.value("name", path.stem().string());
  t.source = file;
  if (j.contains("decimate")) {
    SegmentReader d(file, j["decimate"], "/decimate");
    const std::string of = j["decimate"].value("file", "");
    const Trajectory full = LoadTrajectoryFile(path.parent_path() / of);
    const int factor = d.Steps("factor");
    const double round = j["decimate"].value("round_m", 0.0);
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
  for (size_t i = 0; i < j["segments"].size(); ++i) {
    AppendSegment(file, j["segments"][i], "/segments/" + std::to_string(i), t.rows);
  }
  return t;
}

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
