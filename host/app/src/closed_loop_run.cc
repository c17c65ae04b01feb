// A recorded real closed-loop run (closed_loop_run.h).
#include "closed_loop_run.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/common/json_limits.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/config/config.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/ros_msgs/topics.h"
#include "clothmpc/rosbag_io/bag.h"
#include "clothmpc/rosbag_io/closed_loop_csv.h"
#include "clothmpc/rosbag_io/message_decoder.h"
#include "clothmpc/runner/closed_loop_replay.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/run_record.h"
#include "clothmpc/sim_vs_real/closed_loop_index.h"
#include "learn_util.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;


// The settings a replay needs, by config pointer, with what they mean (for the error that names
// a missing one).
const std::pair<const char*, const char*> kRequired[] = {{"/reference/trajectory", "the reference trajectory"},
                                                         {"/controller/ts_s", "T_s"},
                                                         {"/controller/horizon_steps", "H_p"},
                                                         {"/observer/vision_weight", "W_V"}};
using IndexRow = sim_vs_real::ClosedLoopIndexRow;


// The index row's settings, each from its line, so that a bad value in the index is reported
// there ("index.csv:9: /observer/vision_weight = 10; ...") and not as a --set nobody typed.
std::vector<config::Override> IndexSettings(const fs::path& index, const IndexRow& row) {
  const std::string at = index.string() + ":" + std::to_string(row.line);
  return {{"/reference/trajectory=" + std::to_string(row.traj), at},
          {"/controller/ts_s=" + Num(row.ts_s, "%.17g"), at},
          {"/controller/horizon_steps=" + std::to_string(row.hp), at},
          {"/observer/vision_weight=" + Num(row.w_v, "%.17g"), at}};
}


// The settings a bag carries on /clothmpc/settings (the last message).
std::vector<config::Override> BagSettings(const rosbag_io::MessageSource& m, const std::string& bag) {
  const std::string topic = m.Find(ros_msgs::kSettingsTopic);
  if (topic.empty()) return {};
  const std::vector<rosbag_io::BagMessage> msgs = m.Read(topic);
  if (msgs.empty()) return {};
  const std::string where = bag + ": " + ros_msgs::kSettingsTopic;  // in messages; the origin is the file
  json j;
  try {
    j = ParseJsonBounded(msgs.back().value.value("data", std::string()), where);
  } catch (const json::exception& e) {
    throw InputError(where + ": not a JSON object of settings (" + e.what() + ")");
  }
  if (!j.is_object()) throw InputError(where + ": not a JSON object of settings");
  std::vector<config::Override> out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key().empty() || it.key()[0] != '/') throw InputError(where + ": key \"" + it.key() + "\" is not a JSON pointer");
    out.push_back({it.key() + "=" + it.value().dump(), bag});
  }
  return out;
}





// A float32 message value as the data pack's CSV holds it (its shortest decimal) read back as a
// double: the numbers the pack's runs were replayed with (the table of docs/recordings.md), whether the run comes
// from the pack's CSVs or from a bag, where the value is the float itself.
double AsPackDecimal(double float32_value) {
  if (!std::isfinite(float32_value)) return float32_value;
  char text[48];
  const auto r = std::to_chars(text, text + sizeof text - 1, static_cast<float>(float32_value));
  *r.ptr = '\0';
  return std::strtod(text, nullptr);
}

Eigen::Isometry3d Pose(const RawCommand& c) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(c.p[0], c.p[1], c.p[2]);
  X.linear() = Eigen::Quaterniond(c.q[3], c.q[0], c.q[1], c.q[2]).normalized().toRotationMatrix();
  return X;
}

}  // namespace

std::vector<std::pair<std::string, json>> ReplaySettings(const runner::ExperimentSpec& spec) {
  std::vector<std::pair<std::string, json>> settings;
  if (!spec.reference.trajectory_as_given.is_null()) settings.emplace_back("/reference/trajectory", spec.reference.trajectory_as_given);
  settings.emplace_back("/controller/ts_s", spec.controller.ts_s);
  settings.emplace_back("/controller/horizon_steps", spec.controller.horizon_steps);
  // W_V is the B-SOM's own key: carried when the run's observer has it.
  const json& observer = spec.components.observer;
  if (observer.is_object() && observer.contains("vision_weight")) settings.emplace_back("/observer/vision_weight", observer["vision_weight"]);
  if (!spec.components.com.is_null()) settings.emplace_back("/com", spec.components.com);
  return settings;
}

RunSource OpenRun(const std::string& named) {
  RunSource r;
  r.label = named;
  const fs::path path = named;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  const std::string expected =
      "expected a closed-loop run folder (u_tcp.csv, som_state_4x4.csv), a clothmpc run folder "
      "(config.resolved.json, kpis.json, run.bag) or a ROS 1 bag";
  if (st.type() == fs::file_type::not_found) throw InputError(named + ": no such run folder or bag; " + expected);
  if (st.type() != fs::file_type::directory) {
    r.messages = std::make_unique<rosbag_io::BagReader>(path);  // refuses what is not a bag
    r.bag = named;
    r.name = path.stem().string();
    r.recorded = BagSettings(*r.messages, named);
    return r;
  }
  const fs::path dir = fs::absolute(path).lexically_normal();
  r.name = (dir.filename().empty() ? dir.parent_path() : dir).filename().string();
  if (fs::exists(dir / "run.bag", ec) && fs::exists(dir / "config.resolved.json", ec)) {
    // A clothmpc run (/output/rosbag): the settings of the config it ran with.
    const runner::RunRecord run = runner::ReadRunRecord(dir);
    r.bag = (fs::path(named) / "run.bag").string();
    r.messages = std::make_unique<rosbag_io::BagReader>(run.bag_file);
    r.recorded = BagSettings(*r.messages, r.bag);
    for (const auto& [pointer, value] : ReplaySettings(run.spec)) {
      r.recorded.push_back({pointer + "=" + value.dump(), run.config_file.string()});
    }
    return r;
  }
  if (fs::exists(dir / "meta.json", ec) && fs::exists(dir / "replay" / "u_tcp.csv", ec)) {
    // A recording of `clothmpc import --rosbag`: the run in the pack's layout is in replay/.
    r.messages = std::make_unique<rosbag_io::ClosedLoopCsvSource>(dir / "replay");
    const fs::path settings = dir / "replay" / "settings.json";
    if (fs::exists(settings, ec)) {
      const json j = config::ReadJsonObjectFile(settings);
      for (auto it = j.begin(); it != j.end(); ++it) r.recorded.push_back({it.key() + "=" + it.value().dump(), settings.string()});
    }
    return r;
  }
  if (!fs::exists(dir / "u_tcp.csv", ec)) throw InputError(named + ": not a run folder; " + expected);
  r.messages = std::make_unique<rosbag_io::ClosedLoopCsvSource>(dir);
  // Inside the data pack (the very folder, not one of the same name elsewhere): its index row.
  const fs::path data = DataDir();
  if (!data.empty() && fs::is_regular_file(data / "closed_loop" / "index.csv", ec)) {
    const fs::path index = data / "closed_loop" / "index.csv";
    for (const IndexRow& row : sim_vs_real::ReadClosedLoopIndex(index)) {
      if (fs::equivalent(data / "closed_loop" / row.session / row.experiment, dir, ec)) {
        r.recorded = IndexSettings(index, row);
        break;
      }
    }
  }
  return r;
}

std::vector<config::Override> Overrides(const RunSource& run, const std::vector<std::string>& user_sets) {
  std::vector<config::Override> all = run.recorded;
  for (const std::string& s : user_sets) all.push_back({s, "--set"});
  std::string missing, how;
  for (const auto& [pointer, meaning] : kRequired) {
    const std::string prefix = std::string(pointer) + "=";
    const bool given = std::any_of(all.begin(), all.end(), [&](const config::Override& o) {
      return o.assignment.compare(0, prefix.size(), prefix) == 0;
    });
    if (given) continue;
    missing += std::string(missing.empty() ? "" : ", ") + pointer + " (" + meaning + ")";
    how += std::string(" --set ") + pointer + "=...";
  }
  if (!missing.empty()) {
    throw InputError(run.label + ": the run records no " + missing + "; give" + how);
  }
  return all;
}

RawRun ReadRawRun(const rosbag_io::MessageSource& m, const std::string& label) {
  RawRun raw;
  const std::string u = m.Find(ros_msgs::kDesiredTcpTopic), s = m.Find(ros_msgs::kSomStateTopic);
  if (u.empty()) throw InputError(label + ": no " + std::string(ros_msgs::kDesiredTcpTopic) + " (the commands the replay sets beside its own)");
  if (s.empty()) throw InputError(label + ": no " + std::string(ros_msgs::kSomStateTopic) + " (the vision states the B-SOM is fed)");
  for (const rosbag_io::BagMessage& b : m.Read(u)) {
    RawCommand c;
    c.stamp_ns = rosbag_io::TimeNs(b.value["header"]["stamp"]);
    const json& pose = b.value["pose"];
    const char* axes[] = {"x", "y", "z", "w"};
    for (int a = 0; a < 3; ++a) c.p[a] = pose["position"][axes[a]].get<double>();
    for (int a = 0; a < 4; ++a) c.q[a] = pose["orientation"][axes[a]].get<double>();
    raw.commands.push_back(c);
  }
  for (const rosbag_io::BagMessage& b : m.Read(s)) {
    RawState v;
    v.rec_ns = b.bag_time_ns;
    v.stamp_ns = rosbag_io::TimeNs(b.value["header"]["stamp"]);
    v.n = b.value.value("size", 0);
    v.states = rosbag_io::Numbers(b.value, "states");
    if (v.n < 2 || v.states.size() != static_cast<size_t>(6 * v.n * v.n)) {
      throw InputError(label + ": " + std::string(ros_msgs::kSomStateTopic) + " message " + std::to_string(raw.states.size() + 1) +
                       ": size " + std::to_string(v.n) + " and " + std::to_string(v.states.size()) +
                       " states; expected 6 size² (positions, velocities)");
    }
    if (!raw.states.empty() && v.n != raw.states.front().n) {
      throw InputError(label + ": " + std::string(ros_msgs::kSomStateTopic) + " changes size from " +
                       std::to_string(raw.states.front().n) + " to " + std::to_string(v.n));
    }
    raw.states.push_back(std::move(v));
  }
  if (raw.commands.empty()) throw InputError(label + ": " + std::string(ros_msgs::kDesiredTcpTopic) + " has no messages");
  if (raw.states.empty()) throw InputError(label + ": " + std::string(ros_msgs::kSomStateTopic) + " has no messages");
  return raw;
}

runner::ClosedLoopRecording ToRecording(const RawRun& raw) {
  runner::ClosedLoopRecording rec;
  const int n = raw.states.front().n;
  const size_t nodes = static_cast<size_t>(n * n);
  rec.n_rows = rec.n_cols = n;
  const double t0 = static_cast<double>(raw.commands.front().stamp_ns);
  for (const RawCommand& c : raw.commands) rec.commands.push_back({(static_cast<double>(c.stamp_ns) - t0) * 1e-9, Pose(c)});
  for (const RawState& s : raw.states) {
    runner::RecordedVision v;
    v.delivery_s = (static_cast<double>(s.rec_ns) - t0) * 1e-9;
    v.capture_s = (static_cast<double>(s.stamp_ns) - t0) * 1e-9;
    v.positions.resize(static_cast<Eigen::Index>(3 * nodes));
    v.velocities.resize(static_cast<Eigen::Index>(3 * nodes));
    for (size_t i = 0; i < 3 * nodes; ++i) {
      v.positions[static_cast<Eigen::Index>(i)] = AsPackDecimal(s.states[i]);
      v.velocities[static_cast<Eigen::Index>(i)] = AsPackDecimal(s.states[3 * nodes + i]);
    }
    if (!v.positions.allFinite()) continue;  // a state the vision node could not fill
    if (!v.velocities.allFinite()) v.velocities.setZero();
    rec.vision.push_back(v);
  }
  std::stable_sort(rec.vision.begin(), rec.vision.end(),
                   [](const runner::RecordedVision& a, const runner::RecordedVision& b) { return a.delivery_s < b.delivery_s; });
  return rec;
}

json WithParameters(json entry, const loader::ModelComponent& model) {
  const std::vector<std::string> names = model.ParamNames();
  const Eigen::VectorXd p = model.Params();
  const std::vector<std::string> linear_com = {"kx_n_per_m", "ky_n_per_m", "kz_n_per_m", "bx_n_s_per_m",
                                               "by_n_s_per_m", "bz_n_s_per_m", "delta_l0z_m"};
  if (entry.value("plugin", "") != "model/linear_com" || names != linear_com || p.size() != 7) return entry;
  entry["stiffness_n_per_m"] = {p[0], p[1], p[2]};
  entry["damping_n_s_per_m"] = {p[3], p[4], p[5]};
  entry["delta_l0z_m"] = p[6];
  entry.erase("lut_file");
  return entry;
}

void WriteRunBag(const RawRun& raw, const std::vector<config::Override>& settings, const fs::path& file) {
  const int64_t t0 = raw.commands.front().stamp_ns;
  auto rel = [&](int64_t ns) { return static_cast<double>(ns - t0) * 1e-9; };
  json carried = json::object();
  for (const config::Override& o : settings) {
    const size_t eq = o.assignment.find('=');
    json value;
    try {
      value = json::parse(o.assignment.substr(eq + 1));
    } catch (const json::exception&) {
      value = o.assignment.substr(eq + 1);
    }
    carried[o.assignment.substr(0, eq)] = value;
  }
  const fs::path partial = file.string() + ".partial";
  {
    rosbag_io::RunBagWriter w(partial, t0);
    w.Settings(0.0, carried);
    for (const RawCommand& c : raw.commands) w.DesiredTcp(rel(c.stamp_ns), c.p, c.q);
    for (const RawState& s : raw.states) {
      const size_t nodes = static_cast<size_t>(s.n * s.n);
      w.SomState(rel(s.stamp_ns), rel(s.rec_ns), s.n, s.n, s.states.data(), s.states.data() + 3 * nodes);
    }
    w.Close();
  }
  std::error_code ec;
  fs::rename(partial, file, ec);
  if (ec) throw RuntimeError(file.string() + ": cannot move the bag into place: " + ec.message());
}

}  // namespace clothmpc::app
