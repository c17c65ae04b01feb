// `clothmpc replay-closed-loop RUN | --all`: the project's controller and B-SOM on a recorded
// real closed-loop run (the data pack's closed_loop/ runs, a clothmpc run, or any bag of the
// authors' kind), compared with the commands the recorded node sent (u_TCP); docs/recordings.md "Replay of the real closed-loop runs".
#include "commands.h"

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
#include "closed_loop_index.h"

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
// What a clothmpc run's config carries over into its replay: the required settings and the model.
const char* const kCarried[] = {"/reference/trajectory", "/controller/ts_s", "/controller/horizon_steps",
                                "/observer/vision_weight", "/com"};

using IndexRow = ClosedLoopIndexRow;

std::string Num(double v, const char* fmt = "%.9g");

// The index row's settings, each from its line, so that a bad value in the index is reported
// there ("index.csv:9: /observer/vision_weight = 10; ...") and not as a --set nobody typed.
std::vector<config::Override> IndexSettings(const fs::path& index, const IndexRow& row) {
  const std::string at = index.string() + ":" + std::to_string(row.line);
  return {{"/reference/trajectory=" + std::to_string(row.traj), at},
          {"/controller/ts_s=" + Num(row.ts_s, "%.17g"), at},
          {"/controller/horizon_steps=" + std::to_string(row.hp), at},
          {"/observer/vision_weight=" + Num(row.w_v, "%.17g"), at}};
}

// A run as named on the command line: its messages and the settings it carries.
struct RunSource {
  std::string name;   ///< the default output folder's name
  std::string label;  ///< the path as named (errors)
  std::unique_ptr<rosbag_io::MessageSource> messages;
  std::vector<config::Override> recorded;
  std::string bag;  ///< the bag file it was read from, if any
};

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

RunSource OpenRun(const std::string& named) {
  RunSource r;
  r.label = named;
  const fs::path path = named;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  const std::string expected =
      "expected a closed-loop run folder (u_tcp.csv, som_state_4x4.csv), a clothmpc run folder "
      "(config.resolved.json, run.bag) or a ROS 1 bag";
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
    const fs::path cfg_file = dir / "config.resolved.json";
    const json cfg = config::ReadJsonObjectFile(cfg_file);
    r.bag = (fs::path(named) / "run.bag").string();
    r.messages = std::make_unique<rosbag_io::BagReader>(dir / "run.bag");
    r.recorded = BagSettings(*r.messages, r.bag);
    for (const char* p : kCarried) {
      const json::json_pointer ptr(p);
      if (cfg.contains(ptr)) r.recorded.push_back({std::string(p) + "=" + cfg[ptr].dump(), cfg_file.string()});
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
    for (const IndexRow& row : ReadClosedLoopIndex(index)) {
      if (fs::equivalent(data / "closed_loop" / row.session / row.experiment, dir, ec)) {
        r.recorded = IndexSettings(index, row);
        break;
      }
    }
  }
  return r;
}

// The run's overrides: what it carries, then the user's --set (which win); every required
// setting must be among them.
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

// A run's messages, times in integer nanoseconds as recorded.
struct RawCommand {
  int64_t stamp_ns = 0;
  double p[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1};  ///< q: x, y, z, w
};
struct RawState {
  int64_t rec_ns = 0, stamp_ns = 0;
  int n = 0;
  std::vector<double> states;  ///< 6 n², float32 values: positions then velocities
};
struct RawRun {
  std::vector<RawCommand> commands;
  std::vector<RawState> states;
};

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

// Times relative to the first command's stamp. The stamps are taken as doubles before the
// difference, as the pack's CSV was read when the table of docs/recordings.md was made (a stamp of 2021 has
// a 256 ns resolution as a double): the same run gives the same numbers from either form.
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

// A model entry with the model's parameters written out (model/linear_com: its LUT row), so
// that it no longer needs the file they were looked up in. Other models' entries are kept.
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

// --write-bag: the run's commands, vision states and settings with the project's bag writer, the
// epoch at the first command's stamp so that every recorded time comes back to the nanosecond.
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

std::string Num(double v, const char* fmt) {
  char b[48];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

json ReplayOne(const RunSource& run, const fs::path& config, const std::vector<std::string>& user_sets,
               const fs::path& out, bool quiet) {
  runner::ValidatedConfig cfg = runner::LoadAndValidateOverrides(config, Overrides(run, user_sets));
  std::unique_ptr<runner::Experiment> ex = runner::Build(std::move(cfg));
  const runner::ClosedLoopRecording rec = ToRecording(ReadRawRun(*run.messages, run.label));
  const json& v = ex->cfg.doc.value;
  const double ts_s = ex->ts_s;
  const json trajectory = v["reference"]["trajectory"];
  const int hp = ex->problem_options.horizon_steps;
  const json w_v = v["observer"].value("vision_weight", json());
  const runner::ClosedLoopReplayResult r = runner::ReplayClosedLoop(*ex, rec);
  std::ostringstream csv;
  csv << "t_s,ours_px,ours_py,ours_pz,recorded_px,recorded_py,recorded_pz,position_error_m,orientation_error_deg,"
         "est_xL,est_xR,est_yL,est_yR,est_zL,est_zR,vis_xL,vis_xR,vis_yL,vis_yR,vis_zL,vis_zR,"
         "ref_xL,ref_xR,ref_yL,ref_yR,ref_zL,ref_zR,feedback,solved,compute_s\n";
  for (const runner::ReplayStep& s : r.steps) {
    csv << Num(s.t_s);
    for (int a = 0; a < 3; ++a) csv << "," << Num(s.ours_p[a]);
    for (int a = 0; a < 3; ++a) csv << "," << Num(s.recorded_p[a]);
    csv << "," << Num((s.ours_p - s.recorded_p).norm()) << "," << Num(s.orientation_error_rad * 180 / M_PI);
    for (int a = 0; a < 6; ++a) csv << "," << Num(s.estimate_lower[a]);
    for (int a = 0; a < 6; ++a) csv << "," << Num(s.vision_lower[a]);
    for (int a = 0; a < 6; ++a) csv << "," << Num(s.reference[a]);
    csv << "," << s.feedback_outcome << "," << (s.solved ? 1 : 0) << "," << Num(s.compute_s) << "\n";
  }
  const json summary = {{"run", run.name}, {"source", run.label}, {"trajectory", trajectory}, {"ts_s", ts_s},
                        {"horizon_steps", hp}, {"vision_weight", w_v}, {"steps", r.steps.size()},
                        {"tcp_position_rmse_m", r.tcp_position_rmse_m}, {"tcp_position_max_m", r.tcp_position_max_m},
                        {"tcp_orientation_rmse_deg", r.tcp_orientation_rmse_deg},
                        {"best_lag_steps", r.best_lag_steps}, {"best_lag_s", r.best_lag_steps * ts_s},
                        {"tcp_position_rmse_at_best_lag_m", r.tcp_position_rmse_at_best_lag_m},
                        {"estimate_vs_vision_rmse_m", r.estimate_vs_vision_rmse_m},
                        {"vision_samples", r.vision_samples}, {"feedback_accepted", r.accepted}, {"feedback_late", r.late},
                        {"feedback_far", r.far}, {"feedback_invalid", r.invalid}, {"solver_failures", r.solver_failures},
                        {"kpi2_s", r.kpi2_s}, {"config", fs::absolute(config).lexically_normal().string()}};
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw RuntimeError(out.string() + ": cannot create folder: " + ec.message());
  WriteFileAtomically(out / "steps.csv", csv.str());
  WriteFileAtomically(out / "summary.json", summary.dump(2) + "\n");
  if (!quiet) {
    std::fprintf(stderr, "%s: TCP command vs recorded RMSE %.1f mm (max %.1f mm; %.1f mm with the recorded commands %.2f s later; "
                 "orientation %.2f deg); B-SOM vs vision %.1f mm; vision %d (accepted %d, late %d, far %d) -> %s\n",
                 run.name.c_str(), 1e3 * r.tcp_position_rmse_m, 1e3 * r.tcp_position_max_m,
                 1e3 * r.tcp_position_rmse_at_best_lag_m, r.best_lag_steps * ts_s, r.tcp_orientation_rmse_deg, 1e3 * r.estimate_vs_vision_rmse_m, r.vision_samples,
                 r.accepted, r.late, r.far, out.c_str());
  }
  return summary;
}

}  // namespace

const CommandSpec& ReplayClosedLoopSpec() {
  static const CommandSpec spec = {
      "replay-closed-loop",
      "the controller and B-SOM on the authors' real closed-loop runs",
      {{"RUN", {"--config", "--set", "--out", "--quiet"}, true},
       {"RUN --write-bag FILE.bag", {"--set"}, true},
       {"--all", {"--config", "--set", "--out", "--quiet"}, true}},
      "Feeds a recorded real closed-loop run through the project's controller and observer: the\n"
      "recorded vision state (/mpc_controller/state_SOM) reaches the B-SOM at its recorded reception\n"
      "time with its capture stamp, the MPC plans every Ts from the estimate, and each command, as\n"
      "the TCP pose the node publishes, is set beside the recorded u_TCP of the same step.\n"
      "RUN is read as named, never replaced by the data pack's copy:\n"
      "  a run folder of the data pack's layout (u_tcp.csv, som_state_4x4.csv): inside the pack, its\n"
      "    settings (trajectory, Ts, Hp, W_V) are its closed_loop/index.csv row; elsewhere, --set;\n"
      "  a clothmpc run folder (config.resolved.json and run.bag): the settings of its config;\n"
      "  a recording of clothmpc import --rosbag (its replay/ folder): the bag's settings, else --set;\n"
      "  a ROS 1 bag: the settings it carries (/clothmpc/settings, written by --write-bag and by\n"
      "    /output/rosbag), else --set (a foreign bag: /reference/trajectory, /controller/ts_s,\n"
      "    /controller/horizon_steps, /observer/vision_weight; /com for another model).\n"
      "--set overrides a recorded setting; a setting neither recorded nor given is an error that\n"
      "names it. --write-bag writes RUN as a bag (its commands, vision states and settings) and\n"
      "replays nothing: the bag alone replays as RUN does.\n"
      "CONFIG defaults to configs/paper/replay_closed_loop.json (the authors' node settings).\n"
      "DIR (default runs/replay_closed_loop/<run>) receives steps.csv and summary.json; --all\n"
      "replays every run of index.csv into DIR (default runs/replay_closed_loop) and writes\n"
      "report.md and report.csv.\n",
      {{"--config", "CONFIG", "the scheme's config (default configs/paper/replay_closed_loop.json)"},
       kSetFlag,
       {"--out", "DIR", "the output folder (default runs/replay_closed_loop/<run>, --all: runs/replay_closed_loop)"},
       {"--all", "", "every run of the data pack's closed_loop/index.csv"},
       {"--write-bag", "FILE.bag", "write RUN as a bag (commands, vision states, settings); replay nothing"},
       {"--quiet", "", "print nothing", false, {"-q"}}},
      ""};
  return spec;
}

int ReplayClosedLoopCommand(const ParsedArgs& args) {
  const std::vector<std::string>& positional = args.positional();
  const std::vector<std::string> sets = args.All("--set");
  const fs::path config = args.Get("--config", (ProjectDir() / "configs" / "paper" / "replay_closed_loop.json").string());
  const fs::path out = args.Get("--out");
  const fs::path write_bag = args.Get("--write-bag");
  const bool all = args.Has("--all"), quiet = args.Has("--quiet");
  if (all) {
    if (!positional.empty()) throw InputError("clothmpc replay-closed-loop --all takes no RUN; see --help");
    const fs::path data = DataDir();
    if (data.empty()) throw InputError("clothmpc replay-closed-loop --all: the authors' data pack is not found ($CLOTHMPC_DATA, else ../shared/data)");
    const std::vector<IndexRow> index = ReadClosedLoopIndex(data / "closed_loop" / "index.csv");
    const fs::path base = out.empty() ? fs::path("runs") / "replay_closed_loop" : out;
    std::ostringstream md, csv;
    md << "# The project's controller and B-SOM on the authors' real closed-loop runs (clothmpc replay-closed-loop --all)\n\n"
       << "| run | traj | Ts ms | Hp | W_V | steps | TCP command RMSE mm | max mm | recorded lag s | RMSE at that lag mm | orientation RMSE deg | B-SOM vs vision mm | vision accepted / samples |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    csv << "run,trajectory,ts_s,horizon_steps,vision_weight,steps,tcp_position_rmse_m,tcp_position_max_m,tcp_orientation_rmse_deg,"
           "estimate_vs_vision_rmse_m,feedback_accepted,vision_samples,best_lag_s,tcp_position_rmse_at_best_lag_m\n";
    for (const IndexRow& row : index) {
      const json s = ReplayOne(OpenRun((data / "closed_loop" / row.session / row.experiment).string()), config, sets,
                               base / row.experiment, quiet);
      md << "| " << row.session << "/" << row.experiment << " | " << row.traj << " | " << Num(1e3 * row.ts_s, "%.0f") << " | " << row.hp
         << " | " << Num(row.w_v, "%.2f") << " | " << s["steps"].get<int>() << " | "
         << Num(1e3 * s["tcp_position_rmse_m"].get<double>(), "%.1f") << " | " << Num(1e3 * s["tcp_position_max_m"].get<double>(), "%.1f")
         << " | " << Num(s["best_lag_s"].get<double>(), "%.2f") << " | "
         << Num(1e3 * s["tcp_position_rmse_at_best_lag_m"].get<double>(), "%.1f")
         << " | " << Num(s["tcp_orientation_rmse_deg"].get<double>(), "%.2f") << " | "
         << Num(1e3 * s["estimate_vs_vision_rmse_m"].get<double>(), "%.1f") << " | " << s["feedback_accepted"].get<int>() << " / "
         << s["vision_samples"].get<int>() << " |\n";
      csv << row.session << "/" << row.experiment << "," << row.traj << "," << Num(row.ts_s) << "," << row.hp << "," << Num(row.w_v) << ","
          << s["steps"].get<int>() << "," << Num(s["tcp_position_rmse_m"].get<double>()) << "," << Num(s["tcp_position_max_m"].get<double>())
          << "," << Num(s["tcp_orientation_rmse_deg"].get<double>()) << "," << Num(s["estimate_vs_vision_rmse_m"].get<double>()) << ","
          << s["feedback_accepted"].get<int>() << "," << s["vision_samples"].get<int>() << "," << Num(s["best_lag_s"].get<double>())
          << "," << Num(s["tcp_position_rmse_at_best_lag_m"].get<double>()) << "\n";
    }
    WriteFileAtomically(base / "report.md", md.str());
    WriteFileAtomically(base / "report.csv", csv.str());
    if (!quiet) std::cerr << md.str();
    return 0;
  }
  if (positional.size() != 1) throw InputError("clothmpc replay-closed-loop takes one RUN (or --all); see --help");
  const RunSource run = OpenRun(positional[0]);
  if (!write_bag.empty()) {
    std::vector<config::Override> settings = Overrides(run, sets);
    // The settings are checked as the replay would check them, before the bag is written; the
    // model goes in with its parameters, so that the bag replays without the data pack's LUT.
    std::unique_ptr<runner::Experiment> ex = runner::Build(runner::LoadAndValidateOverrides(config, settings));
    for (const char* slot : {"/com", "/bsom", "/som"}) {
      const json& v = ex->cfg.doc.value;
      const json::json_pointer ptr(slot);
      if (!v.contains(ptr)) continue;
      // The B-SOM's model is inside the observer and the SOM is not used by the replay (but is
      // built): their parameters are the COM's when they are the same entry.
      if (std::string(slot) != "/com" && v[ptr] != v["com"]) continue;
      settings.push_back({std::string(slot) + "=" + WithParameters(v[ptr], *ex->com).dump(), "--write-bag"});
    }
    WriteRunBag(ReadRawRun(*run.messages, run.label), settings, write_bag);
    if (!quiet) std::fprintf(stderr, "%s: wrote %s (commands, vision states, settings)\n", run.label.c_str(), write_bag.c_str());
    return 0;
  }
  ReplayOne(run, config, sets, out.empty() ? fs::path("runs") / "replay_closed_loop" / run.name : out, quiet);
  return 0;
}

}  // namespace clothmpc::app
