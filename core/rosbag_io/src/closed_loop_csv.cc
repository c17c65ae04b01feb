#include "clothmpc/rosbag_io/closed_loop_csv.h"

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/ros_msgs/topics.h"

namespace clothmpc::rosbag_io {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// One CSV of the pack: its header and rows, the integer columns (ns stamps, seq, sizes) kept
// exact as int64, every other column as double.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> values;   // per row, per column (NaN for integer columns)
  std::vector<std::vector<int64_t>> integers;  // per row, per column (0 for the others)

  int Col(const fs::path& file, const std::string& name) const {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return static_cast<int>(i);
    }
    throw InputError(file.string() + ":1: no column \"" + name + "\"");
  }
};

bool IsIntegerColumn(const std::string& name) {
  return name == "rec_ns" || name == "stamp_ns" || name == "seq" || name == "n" || name == "n_full";
}

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> f(1);
  for (char c : line) {
    if (c == ',') {
      f.emplace_back();
    } else if (c != '\r') {
      f.back() += c;
    }
  }
  return f;
}

Table ReadTable(const fs::path& file) {
  CheckInputFile(file, kMaxTableFileBytes, "a CSV file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot read");
  Table t;
  std::string line;
  if (!std::getline(in, line) || line.empty()) throw InputError(file.string() + ":1: empty file, expected a header");
  t.header = Fields(line);
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> f = Fields(line);
    const std::string where = file.string() + ":" + std::to_string(n);
    if (f.size() != t.header.size()) {
      throw InputError(where + ": " + std::to_string(f.size()) + " fields, the header has " +
                       std::to_string(t.header.size()));
    }
    std::vector<double> v(f.size());
    std::vector<int64_t> k(f.size(), 0);
    for (size_t i = 0; i < f.size(); ++i) {
      char* end = nullptr;
      errno = 0;
      if (IsIntegerColumn(t.header[i])) {
        k[i] = std::strtoll(f[i].c_str(), &end, 10);
        if (f[i].empty() || *end != '\0' || errno == ERANGE) {
          throw InputError(where + ": " + t.header[i] + " = \"" + f[i] + "\"; expected an integer");
        }
      } else {
        v[i] = std::strtod(f[i].c_str(), &end);
        if (f[i].empty() || *end != '\0') {
          throw InputError(where + ": " + t.header[i] + " = \"" + f[i] + "\"; expected a number (nan for a missing depth)");
        }
      }
    }
    t.values.push_back(std::move(v));
    t.integers.push_back(std::move(k));
  }
  return t;
}

json Time(int64_t ns) {
  const int64_t s = ns / 1000000000LL;
  return {{"secs", s}, {"nsecs", ns - s * 1000000000LL}};
}

json Header(int64_t stamp_ns, int64_t seq, const char* frame) {
  return {{"seq", seq}, {"stamp", Time(stamp_ns)}, {"frame_id", frame}};
}

json PoseOf(const Table& t, size_t r, const fs::path& f) {
  auto v = [&](const char* c) { return t.values[r][static_cast<size_t>(t.Col(f, c))]; };
  return {{"position", {{"x", v("px")}, {"y", v("py")}, {"z", v("pz")}}},
          {"orientation", {{"x", v("qx")}, {"y", v("qy")}, {"z", v("qz")}, {"w", v("qw")}}}};
}

// float32 message fields: the pack writes the shortest decimal that round-trips to the float.
double Float32(double v) { return static_cast<double>(static_cast<float>(v)); }

// The first of the columns "<prefix>0".."<prefix>{n-1}", checked to follow each other.
size_t BlockStart(const Table& t, const fs::path& f, const std::string& prefix, int n) {
  const int first = t.Col(f, prefix + "0");
  for (int k = 0; k < n; ++k) {
    const size_t c = static_cast<size_t>(first + k);
    if (c >= t.header.size() || t.header[c] != prefix + std::to_string(k)) {
      throw InputError(f.string() + ":1: expected column " + prefix + std::to_string(k) + " after " + prefix + "0");
    }
  }
  return static_cast<size_t>(first);
}

// n values of row r from column `first` on, as float32 values.
void Block(const Table& t, size_t r, size_t first, int n, std::vector<double>* into) {
  for (int k = 0; k < n; ++k) into->push_back(Float32(t.values[r][first + static_cast<size_t>(k)]));
}

}  // namespace

ClosedLoopCsvSource::ClosedLoopCsvSource(const fs::path& dir) {
  using namespace ros_msgs;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": no such closed-loop run folder");
  auto add = [&](const std::string& topic, const std::string& type, std::vector<BagMessage> m) {
    topics_.push_back({topic, type, m.size()});
    messages_[topic] = std::move(m);
  };
  for (const auto& [file, topic] : {std::pair<const char*, const char*>{"u_tcp.csv", kDesiredTcpTopic},
                                    {"tcp.csv", kActualTcpTopic}}) {
    const fs::path f = dir / file;
    if (!fs::exists(f, ec)) continue;
    const Table t = ReadTable(f);
    const int rec = t.Col(f, "rec_ns"), stamp = t.Col(f, "stamp_ns"), seq = t.Col(f, "seq");
    std::vector<BagMessage> m;
    for (size_t r = 0; r < t.values.size(); ++r) {
      json v = {{"header", Header(t.integers[r][stamp], t.integers[r][seq], kWorldFrame)}, {"pose", PoseOf(t, r, f)}};
      m.push_back({t.integers[r][rec], std::move(v)});
    }
    add(topic, "geometry_msgs/PoseStamped", std::move(m));
  }
  if (const fs::path f = dir / "joints.csv"; fs::exists(f, ec)) {
    const Table t = ReadTable(f);
    const int rec = t.Col(f, "rec_ns"), stamp = t.Col(f, "stamp_ns"), seq = t.Col(f, "seq");
    std::vector<BagMessage> m;
    for (size_t r = 0; r < t.values.size(); ++r) {
      json names = json::array(), q = json::array();
      for (int j = 0; j < 7; ++j) {
        names.push_back(kWamJointNames[j]);
        q.push_back(t.values[r][static_cast<size_t>(t.Col(f, "q" + std::to_string(j + 1)))]);
      }
      m.push_back({t.integers[r][rec],
                   {{"header", Header(t.integers[r][stamp], t.integers[r][seq], "")}, {"name", names}, {"position", q}}});
    }
    add(kJointStatesTopic, "sensor_msgs/JointState", std::move(m));
  }
  if (const fs::path f = dir / "som_state_4x4.csv"; fs::exists(f, ec)) {
    // The pack keeps the 4 x 4 sub-mesh of the 13 x 13 state (n_full says which).
    const Table t = ReadTable(f);
    const int rec = t.Col(f, "rec_ns"), stamp = t.Col(f, "stamp_ns"), seq = t.Col(f, "seq");
    std::vector<size_t> first;
    for (const char* p : {"x", "y", "z", "vx", "vy", "vz"}) first.push_back(BlockStart(t, f, p, 16));
    std::vector<BagMessage> m;
    for (size_t r = 0; r < t.values.size(); ++r) {
      std::vector<double> s;
      for (size_t b : first) Block(t, r, b, 16, &s);
      m.push_back({t.integers[r][rec],
                   {{"header", Header(t.integers[r][stamp], t.integers[r][seq], kWorldFrame)}, {"size", 4}, {"states", s}}});
    }
    add(kSomStateTopic, "mpc_vision/SOMstate", std::move(m));
  }
  for (const auto& [file, topic] : {std::pair<const char*, const char*>{"mesh_camera.csv", kClothMeshTopic},
                                    {"mesh_filtered_camera.csv", kClothMeshFilteredTopic}}) {
    const fs::path f = dir / file;
    if (!fs::exists(f, ec)) continue;
    const Table t = ReadTable(f);
    const int rec = t.Col(f, "rec_ns"), stamp = t.Col(f, "stamp_ns"), seq = t.Col(f, "seq"), size = t.Col(f, "n");
    std::vector<BagMessage> m;
    int64_t n = 0;
    size_t bx = 0, by = 0, bz = 0;
    for (size_t r = 0; r < t.values.size(); ++r) {
      if (r == 0 || t.integers[r][size] != n) {
        n = t.integers[r][size];
        if (n < 2 || n > 200) {
          throw InputError(f.string() + ":" + std::to_string(r + 2) + ": n = " + std::to_string(n) + "; expected 2..200");
        }
        const int nn = static_cast<int>(n * n);
        bx = BlockStart(t, f, "x", nn), by = BlockStart(t, f, "y", nn), bz = BlockStart(t, f, "z", nn);
      }
      std::vector<double> x, y, z;
      Block(t, r, bx, static_cast<int>(n * n), &x);
      Block(t, r, by, static_cast<int>(n * n), &y);
      Block(t, r, bz, static_cast<int>(n * n), &z);
      m.push_back({t.integers[r][rec], {{"header", Header(t.integers[r][stamp], t.integers[r][seq], kCameraFrame)},
                                        {"x", x}, {"y", y}, {"z", z}, {"size", n}}});
    }
    add(topic, "cloth_segmentation_msgs/ClothMesh", std::move(m));
  }
  if (const fs::path f = dir / "camera_pose.csv"; fs::exists(f, ec)) {
    const Table t = ReadTable(f);
    const int rec = t.Col(f, "rec_ns");
    std::vector<BagMessage> m;
    for (size_t r = 0; r < t.values.size(); ++r) m.push_back({t.integers[r][rec], PoseOf(t, r, f)});
    add(kCameraPoseTopic, "geometry_msgs/Pose", std::move(m));
  }
  if (topics_.empty()) {
    throw InputError(dir.string() + ": not a closed-loop run folder (none of u_tcp.csv, tcp.csv, joints.csv, "
                     "som_state_4x4.csv, mesh_camera.csv, camera_pose.csv; data README §4)");
  }
}

std::vector<BagMessage> ClosedLoopCsvSource::Read(const std::string& topic) const {
  const auto it = messages_.find(topic);
  return it == messages_.end() ? std::vector<BagMessage>{} : it->second;
}

}  // namespace clothmpc::rosbag_io
