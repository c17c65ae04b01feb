#include "clothmpc/rosbag_io/bag.h"

#include <optional>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <sstream>

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/PoseStamped.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/String.h>

#include "cartesian_msgs/CartesianCommand.h"
#include "cloth_segmentation_msgs/ClothMesh.h"
#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/ros_msgs/topics.h"
#include "clothmpc/rosbag_io/message_decoder.h"
#include "clothmpc/recording/pack_import.h"
#include "mpc_vision/SOMstate.h"

namespace clothmpc::rosbag_io {
namespace fs = std::filesystem;
using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Reading.

struct BagReader::Impl {
  rosbag::Bag bag;
};

BagReader::BagReader(const fs::path& path) : impl_(std::make_unique<Impl>()), path_(path) {
  CheckInputFile(path, kMaxBagFileBytes, "a ROS 1 bag file");
  try {
    impl_->bag.open(path.string(), rosbag::bagmode::Read);
    rosbag::View all(impl_->bag);
    std::map<std::string, BagTopic> by_name;
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      BagTopic& t = by_name[c->topic];
      t.name = c->topic;
      t.type = c->datatype;
    }
    for (auto& [name, t] : by_name) {
      rosbag::View v(impl_->bag, rosbag::TopicQuery(name));
      t.count = v.size();
      topics_.push_back(t);
    }
  } catch (const rosbag::BagException& e) {
    throw InputError(path.string() + ": not a readable ROS 1 bag (" + e.what() + ")");
  }
}

BagReader::~BagReader() = default;

std::string MessageSource::Find(const std::string& name) const {
  for (const BagTopic& t : topics()) {
    if (t.name == name) return t.name;
  }
  const std::string last = name.substr(name.find_last_of('/') + 1);
  std::string found;
  for (const BagTopic& t : topics()) {
    if (t.name.substr(t.name.find_last_of('/') + 1) == last) {
      if (!found.empty()) return "";  // ambiguous
      found = t.name;
    }
  }
  return found;
}

std::vector<BagMessage> BagReader::Read(const std::string& topic) const {
  std::vector<BagMessage> out;
  std::map<std::string, MessageLayout> layouts;  // by type + definition (connections may differ)
  std::vector<uint8_t> buf;
  try {
    rosbag::View v(impl_->bag, rosbag::TopicQuery(topic));
    for (const rosbag::MessageInstance& m : v) {
      const std::string key = m.getDataType() + "\n" + m.getMessageDefinition();
      auto it = layouts.find(key);
      if (it == layouts.end()) {
        it = layouts.emplace(key, MessageLayout::Parse(m.getDataType(), m.getMessageDefinition())).first;
      }
      buf.resize(m.size());
      ros::serialization::OStream s(buf.data(), static_cast<uint32_t>(buf.size()));
      m.write(s);
      BagMessage b;
      b.bag_time_ns = static_cast<int64_t>(m.getTime().toNSec());
      b.value = it->second.Decode(buf.data(), buf.size());
      out.push_back(std::move(b));
    }
  } catch (const InputError& e) {
    throw InputError(path_.string() + ": " + topic + ": " + e.what());
  } catch (const rosbag::BagException& e) {
    throw InputError(path_.string() + ": " + topic + ": " + e.what());
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Import.

namespace {

struct Pose {
  int64_t stamp_ns = 0;
  bool has_stamp = false;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector4d q = Eigen::Vector4d(0, 0, 0, 1);  // x, y, z, w
};

// A pose anywhere in a decoded message: PoseStamped (pose), CartesianCommand (desired_pose),
// Pose itself, or a Transform(Stamped) (translation, rotation).
bool FindPose(const json& m, Pose* out) {
  if (m.is_object() && m.contains("header") && m["header"].contains("stamp")) {
    out->stamp_ns = TimeNs(m["header"]["stamp"]);
    out->has_stamp = true;
  }
  auto vec = [](const json& v, const char* a, const char* b, const char* c) {
    return Eigen::Vector3d(v.at(a).get<double>(), v.at(b).get<double>(), v.at(c).get<double>());
  };
  if (m.is_object() && m.contains("position") && m.contains("orientation")) {
    out->p = vec(m["position"], "x", "y", "z");
    const json& o = m["orientation"];
    out->q = Eigen::Vector4d(o.at("x"), o.at("y"), o.at("z"), o.at("w"));
    return true;
  }
  if (m.is_object() && m.contains("translation") && m.contains("rotation")) {
    out->p = vec(m["translation"], "x", "y", "z");
    const json& o = m["rotation"];
    out->q = Eigen::Vector4d(o.at("x"), o.at("y"), o.at("z"), o.at("w"));
    return true;
  }
  for (const char* key : {"pose", "desired_pose", "transform"}) {
    if (m.is_object() && m.contains(key) && FindPose(m[key], out)) return true;
  }
  return false;
}

int64_t StampOr(const json& m, int64_t fallback) {
  if (m.contains("header") && m["header"].contains("stamp")) return TimeNs(m["header"]["stamp"]);
  return fallback;
}

Eigen::Isometry3d Isometry(const Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(p.q[3], p.q[0], p.q[1], p.q[2]).normalized().toRotationMatrix();
  X.translation() = p.p;
  return X;
}

std::vector<Pose> Poses(const MessageSource& bag, const std::string& topic, const std::string& file) {
  std::vector<Pose> out;
  for (const BagMessage& m : bag.Read(topic)) {
    Pose p;
    if (!FindPose(m.value, &p)) {
      throw InputError(file + ": " + topic + ": no pose (position + orientation) in its messages");
    }
    if (!p.has_stamp) p.stamp_ns = m.bag_time_ns;
    out.push_back(p);
  }
  return out;
}

// The topic of a role: the override, else the authors' name (or the same last segment).
std::string TopicFor(const MessageSource& bag, const BagImportOptions& o, const std::string& role,
                     const std::string& authors) {
  const auto it = o.topics.find(role);
  if (it != o.topics.end()) return bag.Find(it->second) == it->second ? it->second : "";
  return bag.Find(authors);
}

std::string TopicList(const MessageSource& bag) {
  std::string s;
  for (const BagTopic& t : bag.topics()) s += (s.empty() ? "" : ", ") + t.name + " (" + t.type + ")";
  return s.empty() ? "none" : s;
}

int SideOf(const json& m, size_t values) {
  if (m.contains("size") && m["size"].is_number_integer() && m["size"].get<int>() > 0) return m["size"].get<int>();
  const int n = static_cast<int>(std::lround(std::sqrt(static_cast<double>(values))));
  return n * n == static_cast<int>(values) ? n : 0;
}

}  // namespace

BagImport ImportBag(const fs::path& file, const BagImportOptions& o) {
  return ImportMessages(BagReader(file), file.string(), o);
}

namespace {

// The topics of each role (the authors' names unless --topic says otherwise) and which mesh is
// the recording's: the world-frame vision state, or a raw camera mesh through the vision chain.
struct ImportTopics {
  std::string desired, tcp, joints, state, raw_mesh, raw_filtered, campose;
  std::string source;      ///< state_som, cloth_mesh or cloth_mesh_filtered
  std::string mesh_topic;  ///< the topic of `source`
};

ImportTopics ChooseTopics(const MessageSource& bag, const std::string& file, const BagImportOptions& o) {
  using namespace ros_msgs;
  ImportTopics tp;
  tp.desired = TopicFor(bag, o, "desired", kDesiredTcpTopic);
  tp.tcp = TopicFor(bag, o, "tcp", kActualTcpTopic);
  tp.joints = TopicFor(bag, o, "joints", kJointStatesTopic);
  tp.state = TopicFor(bag, o, "state", kSomStateTopic);
  tp.raw_mesh = TopicFor(bag, o, "mesh", kClothMeshTopic);
  tp.raw_filtered = TopicFor(bag, o, "mesh_filtered", kClothMeshFilteredTopic);
  tp.campose = TopicFor(bag, o, "camera_pose", kCameraPoseTopic);
  std::string& source = tp.source;
  source = o.mesh_source;
  if (source == "auto") source = !tp.state.empty() ? "state_som" : !tp.raw_mesh.empty() ? "cloth_mesh" : "cloth_mesh_filtered";
  tp.mesh_topic = source == "state_som" ? tp.state : source == "cloth_mesh" ? tp.raw_mesh
                  : source == "cloth_mesh_filtered" ? tp.raw_filtered : "";
  if (source != "state_som" && source != "cloth_mesh" && source != "cloth_mesh_filtered") {
    throw InputError("--mesh-source " + o.mesh_source + ": expected auto, state_som, cloth_mesh or cloth_mesh_filtered");
  }
  if (tp.mesh_topic.empty() && o.mesh_source == "auto") {
    throw InputError(file + ": no mesh topic (" + kSomStateTopic + ", " + kClothMeshTopic + " or " +
                     kClothMeshFilteredTopic + "); topics in the bag: " + TopicList(bag));
  }
  if (tp.mesh_topic.empty()) {
    throw InputError(file + ": no " + (source == "state_som" ? std::string(kSomStateTopic)
                                                : source == "cloth_mesh" ? kClothMeshTopic : kClothMeshFilteredTopic) +
                     " for --mesh-source " + source + "; topics in the bag: " + TopicList(bag));
  }
  return tp;
}

// The camera pose a raw mesh is moved into world frame with: given, or the bag's last
// /mpc_controller/camera_pose.
Eigen::Isometry3d CameraPose(const MessageSource& bag, const std::string& file, const BagImportOptions& o,
                             const ImportTopics& tp, json& used) {
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  if (o.camera_pose) {
    X_WC = *o.camera_pose;
    used["camera_pose"] = "given";
  } else {
    if (tp.campose.empty()) {
      throw InputError(file + ": the raw mesh " + tp.mesh_topic + " needs the camera pose, and the bag has no " +
                       ros_msgs::kCameraPoseTopic + ": give --campose FILE (a calibration bag or campose CSV)");
    }
    X_WC = Isometry(Poses(bag, tp.campose, file).back());
    used["camera_pose"] = tp.campose + " (last message)";
  }
  used["T_WC"] = json::array();
  for (int i = 0; i < 4; ++i) used["T_WC"].push_back({X_WC(i, 0), X_WC(i, 1), X_WC(i, 2), X_WC(i, 3)});
  return X_WC;
}

struct MeshCounts {
  int dropped_time = 0, dropped_duplicates = 0, dropped_unusable = 0, dropped_size = 0;
  size_t frames = 0;
};

// The mesh messages as world positions at their stamps (relative to t0) into r: a state as it
// is, a raw mesh by the authors' recipe; meshes of another size, not after the previous one,
// unusable or (unless kept) repeated are counted and left out.
MeshCounts ReadMeshes(const std::vector<BagMessage>& meshes, const std::string& source, const Eigen::Isometry3d& X_WC,
                      const BagImportOptions& o, int64_t t0, recording::Recording& r) {
  auto rel = [&](int64_t ns) { return static_cast<double>(ns - t0) * 1e-9; };
  MeshCounts c;
  std::vector<Eigen::VectorXd> frames;
  int n = 0;
  for (const BagMessage& m : meshes) {
    const json& v = m.value;
    const int64_t stamp = StampOr(v, m.bag_time_ns);
    Eigen::VectorXd p;
    int side = 0;
    if (source == "state_som") {
      const std::vector<double> s = Numbers(v, "states");
      side = SideOf(v, s.size() / 6);
      if (side < 2 || s.size() != static_cast<size_t>(6 * side * side)) {
        ++c.dropped_size;
        continue;
      }
      p = Eigen::Map<const Eigen::VectorXd>(s.data(), 3 * side * side);
    } else {
      const std::vector<double> x = Numbers(v, "x"), y = Numbers(v, "y"), z = Numbers(v, "z");
      side = SideOf(v, x.size());
      const size_t nn = static_cast<size_t>(side) * side;
      if (side < 2 || x.size() != nn || y.size() != nn || z.size() != nn) {
        ++c.dropped_size;
        continue;
      }
      // The authors' recipe for a raw mesh (docs/simulation.md, the pack import's processing):
      // reorder, fill each NaN coordinate from its 4-neighbours, p_W = T_WC p_C. A frame with
      // NaN left (no valid neighbour) is dropped, as update_som does not publish it.
      recording::Recording one;
      one.grid = {side, side};
      one.t_s = {rel(stamp)};
      one.positions.resize(static_cast<Eigen::Index>(3 * nn), 1);
      for (size_t k = 0; k < nn; ++k) {
        one.positions(static_cast<Eigen::Index>(k), 0) = x[k];
        one.positions(static_cast<Eigen::Index>(nn + k), 0) = y[k];
        one.positions(static_cast<Eigen::Index>(2 * nn + k), 0) = z[k];
      }
      recording::PackProcessing steps;
      steps.smoothing = "none";
      steps.trim = false;
      try {
        p = recording::Process(one, X_WC, steps).positions.col(0);
      } catch (const InputError&) {
        ++c.dropped_unusable;
        continue;
      }
    }
    if (n == 0) n = side;
    if (side != n) {
      ++c.dropped_size;
      continue;
    }
    const double t = rel(stamp);
    if (!r.t_s.empty() && !(t > r.t_s.back())) {
      ++c.dropped_time;
      continue;
    }
    if (!o.keep_duplicates && !frames.empty() && p == frames.back()) {
      ++c.dropped_duplicates;
      continue;
    }
    r.t_s.push_back(t);
    frames.push_back(p);
  }
  c.frames = frames.size();
  if (frames.empty()) return c;
  r.grid = {n, n};
  r.positions.resize(3 * n * n, static_cast<Eigen::Index>(frames.size()));
  for (size_t i = 0; i < frames.size(); ++i) r.positions.col(static_cast<Eigen::Index>(i)) = frames[i];
  return c;
}

// Poses at their stamps (relative to t0, each after the previous): the commanded corners
// through the rigid piece (the data pack README §4), or the measured TCP as is.
recording::Track PoseTrack(const std::vector<Pose>& poses, bool corners, const BagImportOptions& o, int64_t t0) {
  recording::Track t;
  t.values.resize(static_cast<Eigen::Index>(poses.size()), corners ? 6 : 7);
  Eigen::Index row = 0;
  for (const Pose& p : poses) {
    const double ts = static_cast<double>(p.stamp_ns - t0) * 1e-9;
    if (!t.t_s.empty() && !(ts > t.t_s.back())) continue;
    t.t_s.push_back(ts);
    if (corners) {
      const mesh::CornerPair c = mesh::CornersFromTcp(Isometry(p), o.width_m, o.tcp_offset_m);
      t.values.row(row) << c.left_W.transpose(), c.right_W.transpose();
    } else {
      t.values.row(row) << p.p.transpose(), p.q.transpose();
    }
    ++row;
  }
  t.values.conservativeResize(row, t.values.cols());
  return t;
}

std::optional<recording::Track> JointTrack(const MessageSource& bag, const std::string& joints, int64_t t0) {
  recording::Track jt;
  std::vector<std::vector<double>> rows;
  for (const BagMessage& m : bag.Read(joints)) {
    std::vector<double> q = Numbers(m.value, "position");
    if (q.empty()) continue;
    q.resize(7, std::numeric_limits<double>::quiet_NaN());
    const double ts = static_cast<double>(StampOr(m.value, m.bag_time_ns) - t0) * 1e-9;
    if (!jt.t_s.empty() && !(ts > jt.t_s.back())) continue;
    jt.t_s.push_back(ts);
    rows.push_back(q);
  }
  jt.values.resize(static_cast<Eigen::Index>(rows.size()), 7);
  for (size_t i = 0; i < rows.size(); ++i) {
    for (int j = 0; j < 7; ++j) jt.values(static_cast<Eigen::Index>(i), j) = rows[i][j];
  }
  if (rows.empty()) return std::nullopt;
  return jt;
}

// The uniform step asked for: --ts S, or the command's median step rounded to the millisecond.
double ResampleStep(const BagImportOptions& o, const recording::Recording& r, const ImportTopics& tp,
                    const std::string& file) {
  if (!o.resample_at_command_step) return o.resample_ts_s;
  if (!r.grasp || r.grasp->t_s.size() < 2) {
    throw InputError(file + ": resampling at the command's step needs " + (tp.desired.empty() ? "a command topic" : tp.desired) + " with 2 or more messages");
  }
  std::vector<double> steps;
  for (size_t i = 1; i < r.grasp->t_s.size(); ++i) steps.push_back(r.grasp->t_s[i] - r.grasp->t_s[i - 1]);
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const double ts = std::round(steps[steps.size() / 2] * 1e3) * 1e-3;
  if (!(ts > 0)) throw InputError(file + ": the command's median step rounds to 0 ms; give --ts S");
  return ts;
}

// A uniform step (diagnose, replay): the mesh resampled from its first frame after t0 to the
// end of the command, every clock shifted to that frame. Returns the shift.
double ResampleUniform(double resample_ts, const std::string& mesh_topic, const std::string& file,
                       recording::Recording& r, std::optional<recording::Track>& joints) {
  const double start = std::max(0.0, r.t_s.front());
  const double end = r.grasp ? std::min(r.t_s.back(), r.grasp->t_s.back()) : r.t_s.back();
  if (r.t_s.size() < 2 || !(end - start >= resample_ts)) {
    throw InputError(file + ": " + mesh_topic + " spans less than one step of " + std::to_string(resample_ts) +
                     " s after t0 (and before the command ends); nothing to resample");
  }
  r = recording::Resample(r, resample_ts, start, end);
  for (size_t i = 0; i < r.t_s.size(); ++i) r.t_s[i] = static_cast<double>(i) * resample_ts;
  auto shift = [&](recording::Track& t, bool window) {
    recording::Track kept;
    kept.values.resize(t.values.rows(), t.values.cols());
    Eigen::Index row = 0;
    for (size_t i = 0; i < t.t_s.size(); ++i) {
      const double ts = t.t_s[i] - start;
      if (window && (ts < -1.0 || ts > end - start + 1.0)) continue;
      kept.t_s.push_back(ts);
      kept.values.row(row++) = t.values.row(static_cast<Eigen::Index>(i));
    }
    kept.values.conservativeResize(row, t.values.cols());
    t = std::move(kept);
  };
  if (r.grasp) shift(*r.grasp, false);
  if (r.tcp) shift(*r.tcp, true);
  if (joints) shift(*joints, true);
  return start;
}

// meta.json's "processing": what was done to the mesh, in order.
json ProcessingSteps(const std::string& source, const BagImportOptions& o, int dropped_duplicates, double resample_ts,
                     double shifted_by) {
  json processing = json::array();
  if (source == "state_som") {
    processing.push_back({{"step", "state_som"}, {"what", "world-frame vision state as recorded (canonical order)"}});
  } else {
    processing.push_back({{"step", "raw_mesh"}, {"what", "the authors' recipe: reorder, NaN fill per coordinate, camera -> world (core/recording)"}});
  }
  if (!o.keep_duplicates) processing.push_back({{"step", "drop_duplicates"}, {"dropped", dropped_duplicates}});
  if (resample_ts > 0) {
    processing.push_back({{"step", "resample"}, {"ts_s", resample_ts}, {"what", "linear in time"},
                          {"from", o.resample_at_command_step ? "the command's median step" : "--ts"},
                          {"t0_shifted_by_s", shifted_by}});
  }
  return processing;
}

}  // namespace

BagImport ImportMessages(const MessageSource& bag, const std::string& file, const BagImportOptions& o) {
  BagImport out;
  json used = json::object();
  const ImportTopics tp = ChooseTopics(bag, file, o);
  const std::vector<Pose> commands = tp.desired.empty() ? std::vector<Pose>{} : Poses(bag, tp.desired, file);
  const std::vector<Pose> measured = tp.tcp.empty() ? std::vector<Pose>{} : Poses(bag, tp.tcp, file);
  const std::vector<BagMessage> meshes = bag.Read(tp.mesh_topic);
  if (meshes.empty()) throw InputError(file + ": " + tp.mesh_topic + " has no messages");
  const int64_t t0 = !commands.empty() ? commands.front().stamp_ns
                     : !measured.empty() ? measured.front().stamp_ns
                                         : StampOr(meshes.front().value, meshes.front().bag_time_ns);

  recording::Recording& r = out.recording;
  const Eigen::Isometry3d X_WC = tp.source != "state_som" ? CameraPose(bag, file, o, tp, used)
                                                          : Eigen::Isometry3d::Identity();
  const MeshCounts counts = ReadMeshes(meshes, tp.source, X_WC, o, t0, r);
  if (counts.frames == 0) throw InputError(file + ": " + tp.mesh_topic + ": no usable mesh");
  if (!commands.empty()) r.grasp = PoseTrack(commands, true, o, t0);
  if (!measured.empty()) r.tcp = PoseTrack(measured, false, o, t0);
  if (!tp.joints.empty()) out.joints = JointTrack(bag, tp.joints, t0);

  const double resample_ts = ResampleStep(o, r, tp, file);
  double shifted_by = 0;
  if (resample_ts > 0) {
    shifted_by = ResampleUniform(resample_ts, tp.mesh_topic, file, r, out.joints);
    used["resample_ts_s"] = resample_ts;
    used["frame0_after_t0_s"] = shifted_by;
    used["resampled_frames"] = r.num_frames();
  }

  used["mesh"] = {{"topic", tp.mesh_topic}, {"source", tp.source}, {"messages", meshes.size()},
                  {"frames", counts.frames}, {"dropped_duplicates", counts.dropped_duplicates},
                  {"dropped_not_after_previous", counts.dropped_time}, {"dropped_unusable", counts.dropped_unusable},
                  {"dropped_size", counts.dropped_size}};
  if (!tp.desired.empty()) used["grasp"] = {{"topic", tp.desired}, {"rows", r.grasp->t_s.size()},
                                            {"width_m", o.width_m}, {"tcp_offset_m", o.tcp_offset_m}};
  if (!tp.tcp.empty()) used["tcp"] = {{"topic", tp.tcp}, {"rows", r.tcp->t_s.size()}};
  if (out.joints) used["joints"] = {{"topic", tp.joints}, {"rows", out.joints->t_s.size()}};
  used["t0_ns"] = t0;
  used["t0_from"] = !commands.empty() ? tp.desired : !measured.empty() ? tp.tcp : tp.mesh_topic;
  out.summary = used;
  r.meta["source"] = file;
  r.meta["rosbag"] = used;
  r.meta["processing"] = ProcessingSteps(tp.source, o, counts.dropped_duplicates, resample_ts, shifted_by);
  return out;
}

namespace {
std::string Num(double v) {
  char buf[32];
  for (int p = 15; p <= 17; ++p) {
    std::snprintf(buf, sizeof(buf), "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}
}  // namespace

void WriteBagImport(const fs::path& dir, const BagImport& import) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeError(dir.string() + ": cannot create folder: " + ec.message());
  if (import.joints) {
    std::ostringstream s;
    s << "t_s,q1,q2,q3,q4,q5,q6,q7\n";
    const recording::Track& j = *import.joints;
    for (size_t i = 0; i < j.t_s.size(); ++i) {
      s << Num(j.t_s[i]);
      for (int c = 0; c < 7; ++c) s << "," << Num(j.values(static_cast<Eigen::Index>(i), c));
      s << "\n";
    }
    WriteFileAtomically(dir / "joints.csv", s.str());
  }
  recording::Write(dir, import.recording);  // meta.json last
}

Eigen::Isometry3d LastCameraPose(const fs::path& file, const std::string& topic) {
  const BagReader bag(file);
  const std::string t = bag.Find(topic.empty() ? ros_msgs::kCameraPoseTopic : topic);
  if (t.empty()) {
    throw InputError(file.string() + ": no camera pose topic " +
                     (topic.empty() ? std::string(ros_msgs::kCameraPoseTopic) : topic) + "; topics: " + TopicList(bag));
  }
  const std::vector<Pose> poses = Poses(bag, t, file.string());
  if (poses.empty()) throw InputError(file.string() + ": " + t + " has no messages");
  return Isometry(poses.back());
}

namespace {
template <typename T>
std::string Shortest(T v) {
  if (std::isnan(v)) return "nan";
  char text[48];
  const auto r = std::to_chars(text, text + sizeof text, v);
  return std::string(text, r.ptr);
}
}  // namespace

std::map<std::string, std::string> ReplayInputsCsv(const MessageSource& source, const BagImportOptions& o) {
  using namespace ros_msgs;
  std::map<std::string, std::string> files;
  if (const std::string desired = TopicFor(source, o, "desired", kDesiredTcpTopic); !desired.empty()) {
    std::string csv = "rec_ns,stamp_ns,seq,px,py,pz,qx,qy,qz,qw\n";
    for (const BagMessage& m : source.Read(desired)) {
      const json& pose = m.value["pose"];
      csv += std::to_string(m.bag_time_ns) + "," + std::to_string(TimeNs(m.value["header"]["stamp"])) + "," +
             std::to_string(m.value["header"].value("seq", int64_t{0}));
      for (const char* a : {"x", "y", "z"}) csv += "," + Shortest(pose["position"][a].get<double>());
      for (const char* a : {"x", "y", "z", "w"}) csv += "," + Shortest(pose["orientation"][a].get<double>());
      csv += "\n";
    }
    files["u_tcp.csv"] = csv;
  }
  if (const std::string state = TopicFor(source, o, "state", kSomStateTopic); !state.empty()) {
    std::string csv = "rec_ns,stamp_ns,seq,n_full";
    for (const char* a : {"x", "y", "z", "vx", "vy", "vz"}) {
      for (int k = 0; k < 16; ++k) csv += std::string(",") + a + std::to_string(k);
    }
    csv += "\n";
    bool nests = true;
    for (const BagMessage& m : source.Read(state)) {
      const int n = m.value.value("size", 0);
      const std::vector<double> s = Numbers(m.value, "states");
      const size_t N = static_cast<size_t>(n) * static_cast<size_t>(n);
      // The 4 x 4 sub-mesh of a nested n x n mesh (canonical order k = r n + c, from the bottom).
      if (n < 4 || (n - 1) % 3 != 0 || s.size() != 6 * N) {
        nests = false;
        break;
      }
      const int step = (n - 1) / 3;
      csv += std::to_string(m.bag_time_ns) + "," + std::to_string(TimeNs(m.value["header"]["stamp"])) + "," +
             std::to_string(m.value["header"].value("seq", int64_t{0})) + "," + std::to_string(n);
      for (int block = 0; block < 6; ++block) {
        for (int r = 0; r < 4; ++r) {
          for (int c = 0; c < 4; ++c) {
            const size_t k = static_cast<size_t>(r * step) * static_cast<size_t>(n) + static_cast<size_t>(c * step);
            csv += "," + Shortest(static_cast<float>(s[static_cast<size_t>(block) * N + k]));
          }
        }
      }
      csv += "\n";
    }
    if (nests) files["som_state_4x4.csv"] = csv;
  }
  // The settings a bag of the project carries (clothmpc replay-closed-loop --write-bag, /output/rosbag).
  if (const std::string settings = source.Find(kSettingsTopic); !settings.empty()) {
    const std::vector<BagMessage> m = source.Read(settings);
    if (!m.empty()) files["settings.json"] = m.back().value.value("data", std::string("{}")) + "\n";
  }
  return files;
}

// ---------------------------------------------------------------------------------------------
// Writing.

struct RunBagWriter::Impl {
  rosbag::Bag bag;
  ros::Time epoch;
  bool open = false;
  uint32_t seq_desired = 0, seq_tcp = 0, seq_joints = 0, seq_mesh = 0, seq_state = 0;
  ros::Time At(double t_s) const {
    return t_s >= 0 ? epoch + ros::Duration(t_s) : epoch - ros::Duration(-t_s);
  }
};

RunBagWriter::RunBagWriter(const fs::path& path, int64_t epoch_ns) : impl_(std::make_unique<Impl>()) {
  impl_->epoch.fromNSec(static_cast<uint64_t>(epoch_ns));
  try {
    impl_->bag.open(path.string(), rosbag::bagmode::Write);
    impl_->open = true;
  } catch (const rosbag::BagException& e) {
    throw RuntimeError(path.string() + ": cannot write the bag: " + e.what());
  }
}

RunBagWriter::~RunBagWriter() {
  try {
    Close();
  } catch (...) {
  }
}

void RunBagWriter::Close() {
  if (!impl_->open) return;
  impl_->open = false;
  impl_->bag.close();
}

namespace {
geometry_msgs::Pose PoseMsg(const double p[3], const double q[4]) {
  geometry_msgs::Pose m;
  m.position.x = p[0];
  m.position.y = p[1];
  m.position.z = p[2];
  m.orientation.x = q[0];
  m.orientation.y = q[1];
  m.orientation.z = q[2];
  m.orientation.w = q[3];
  return m;
}
}  // namespace

void RunBagWriter::CameraPose(double t_s, const Eigen::Isometry3d& X_WC) {
  const Eigen::Quaterniond q(X_WC.linear());
  const double p[3] = {X_WC.translation().x(), X_WC.translation().y(), X_WC.translation().z()};
  const double qq[4] = {q.x(), q.y(), q.z(), q.w()};
  impl_->bag.write(ros_msgs::kCameraPoseTopic, impl_->At(t_s), PoseMsg(p, qq));
}

void RunBagWriter::DesiredTcp(double t_s, const double p[3], const double q[4]) {
  geometry_msgs::PoseStamped m;
  m.header.seq = impl_->seq_desired++;
  m.header.stamp = impl_->At(t_s);
  m.header.frame_id = ros_msgs::kWorldFrame;
  m.pose = PoseMsg(p, q);
  impl_->bag.write(ros_msgs::kDesiredTcpTopic, m.header.stamp, m);
  cartesian_msgs::CartesianCommand g;
  g.desired_pose = m;
  g.duration = 0.01;
  impl_->bag.write(ros_msgs::kCartesianGoalTopic, m.header.stamp, g);
}

void RunBagWriter::ActualTcp(double t_s, const double p[3], const double q[4]) {
  geometry_msgs::PoseStamped m;
  m.header.seq = impl_->seq_tcp++;
  m.header.stamp = impl_->At(t_s);
  m.header.frame_id = ros_msgs::kWorldFrame;
  m.pose = PoseMsg(p, q);
  impl_->bag.write(ros_msgs::kActualTcpTopic, m.header.stamp, m);
}

void RunBagWriter::Joints(double t_s, const double* q, int n) {
  sensor_msgs::JointState m;
  m.header.seq = impl_->seq_joints++;
  m.header.stamp = impl_->At(t_s);
  for (int j = 0; j < n; ++j) {
    m.name.push_back(j < 7 ? ros_msgs::kWamJointNames[j] : "joint_" + std::to_string(j + 1));
    m.position.push_back(q[j]);
  }
  impl_->bag.write(ros_msgs::kJointStatesTopic, m.header.stamp, m);
}

void RunBagWriter::ClothMesh(double capture_s, double delivery_s, int n_rows, int n_cols, const double* positions) {
  cloth_segmentation_msgs::ClothMesh m;
  m.header.seq = impl_->seq_mesh++;
  m.header.stamp = impl_->At(capture_s);
  m.header.frame_id = ros_msgs::kCameraFrame;
  const int n = n_rows * n_cols;
  m.x.assign(positions, positions + n);
  m.y.assign(positions + n, positions + 2 * n);
  m.z.assign(positions + 2 * n, positions + 3 * n);
  m.size = n_rows;
  impl_->bag.write(ros_msgs::kClothMeshTopic, impl_->At(delivery_s), m);
}

void RunBagWriter::SomState(double capture_s, double delivery_s, int n_rows, int n_cols, const double* positions,
                            const double* velocities) {
  mpc_vision::SOMstate m;
  m.header.seq = impl_->seq_state++;
  m.header.stamp = impl_->At(capture_s);
  m.header.frame_id = ros_msgs::kWorldFrame;
  const int n = n_rows * n_cols;
  m.size = n_rows;
  m.states.resize(6 * n, 0.0f);
  for (int i = 0; i < 3 * n; ++i) m.states[i] = static_cast<float>(positions[i]);
  if (velocities != nullptr) {
    for (int i = 0; i < 3 * n; ++i) m.states[3 * n + i] = static_cast<float>(velocities[i]);
  }
  impl_->bag.write(ros_msgs::kSomStateTopic, impl_->At(delivery_s), m);
}

void RunBagWriter::Settings(double t_s, const nlohmann::json& settings) {
  std_msgs::String m;
  m.data = settings.dump();
  impl_->bag.write(ros_msgs::kSettingsTopic, impl_->At(t_s), m);
}

}  // namespace clothmpc::rosbag_io
