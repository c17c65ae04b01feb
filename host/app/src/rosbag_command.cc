#include "rosbag_command.h"

#include "closed_loop_run.h"
#include "commands.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>
#include <string>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/recording/pack_import.h"
#include "clothmpc/rosbag_io/bag.h"
#include "clothmpc/rosbag_io/closed_loop_csv.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;


double Number(const std::string& flag, const std::string& v, double lo, double hi) {
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (*end != '\0' || !(x >= lo) || !(x <= hi)) {
    throw InputError(flag + " " + v + ": expected a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return x;
}

}  // namespace

const CommandSpec& ImportRosbagSpec() {
  static const CommandSpec spec = {
      "import",
      "a ROS 1 bag (or a pack closed-loop run) into a canonical recording",
      {{"--rosbag FILE.bag --out DIR",
        {"--mesh-source", "--campose", "--width-m", "--tcp-offset-m", "--keep-duplicates", "--topic", "--ts"}, true},
       {"--closed-loop RUN_DIR --out DIR [the same options]", {}, true}},
      "Converts a ROS 1 bag of the authors' kind (data pack README §4; or a run recorded with\n"
      "/output/rosbag) into the canonical recording: mesh.csv (world frame, canonical order),\n"
      "grasp.csv (the upper corners commanded by /mpc_controller/u_TCP: the rigid piece of width W,\n"
      "default 0.30 m, Δh H, default 0.09 m), tcp.csv (/iri_wam_controller/libbarrett_link_tcp),\n"
      "joints.csv (/joint_states) and meta.json (the topics used, counts, t0). Times are stamps\n"
      "relative to the first u_TCP stamp. Messages are decoded by the definitions in the bag.\n"
      "DIR/replay/ keeps what clothmpc replay-closed-loop DIR needs, in the data pack's layout:\n"
      "u_tcp.csv (every command with its reception and header stamps and its orientation),\n"
      "som_state_4x4.csv (every vision state with its reception and capture stamps) and\n"
      "settings.json (the bag's /clothmpc/settings, when it has them).\n"
      "--closed-loop RUN_DIR reads one of the data pack's closed-loop runs (closed_loop/<session>/\n"
      "<experiment>: the CSVs its bag was converted to, data README §4) exactly as its bag would be\n"
      "read: u_tcp.csv, tcp.csv, joints.csv, som_state_4x4.csv (4 x 4), mesh_camera.csv (13 x 13, raw)\n"
      "and camera_pose.csv are the topics; --mesh-source cloth_mesh gives the full 13 x 13 mesh.\n",
      {{"--rosbag", "FILE.bag", "the bag"},
       {"--closed-loop", "RUN_DIR", "a data pack closed-loop run folder, read as its bag would be"},
       {"--out", "DIR", "the recording folder"},
       {"--mesh-source", "S",
        "auto (default: state_som when the bag has /mpc_controller/state_SOM, else\n"
        "cloth_mesh), state_som (the world-frame vision state as recorded),\n"
        "cloth_mesh / cloth_mesh_filtered (the raw camera mesh through the host's\n"
        "vision chain: reorder, NaN fill, camera -> world)"},
       {"--campose", "FILE",
        "the camera pose for a raw mesh: a calibration bag (last\n"
        "/mpc_controller/camera_pose) or a campose CSV (last row); default: the\n"
        "bag's own /mpc_controller/camera_pose"},
       {"--width-m", "W", "the rigid piece's width [m] (default 0.30)"},
       {"--tcp-offset-m", "H", "the TCP's height above the upper corners, Δh [m] (default 0.09)"},
       {"--keep-duplicates", "",
        "keep consecutive identical state_SOM messages (the authors' node\n"
        "republishes its latest state every 50 ms)"},
       {"--topic", "ROLE=NAME",
        "another topic for a role: mesh, mesh_filtered, state, tcp, joints,\n"
        "desired, camera_pose", true},
       {"--ts", "S|command",
        "resample the mesh linearly at S seconds (command: the command's median\n"
        "step, the run's Ts) and shift every clock so that frame 0 is at t = 0:\n"
        "the uniform step clothmpc replay and clothmpc diagnose need"}},
      "",
      "import --rosbag"};
  return spec;
}

int ImportRosbagCommand(const ParsedArgs& args) {
  rosbag_io::BagImportOptions o;
  if (!args.positional().empty()) {
    throw InputError("clothmpc import " + std::string(args.Has("--closed-loop") ? "--closed-loop" : "--rosbag") +
                     ": unknown argument " + args.positional()[0] + "; see --help");
  }
  const std::string bag = args.Get("--rosbag"), closed_loop = args.Get("--closed-loop"), out = args.Get("--out"),
                    campose = args.Get("--campose");
  o.mesh_source = args.Get("--mesh-source", o.mesh_source);
  if (args.Has("--width-m")) o.width_m = Number("--width-m", args.Get("--width-m"), 1e-3, 10);
  if (args.Has("--tcp-offset-m")) o.tcp_offset_m = Number("--tcp-offset-m", args.Get("--tcp-offset-m"), -10, 10);
  if (args.Has("--ts")) {
    const std::string v = args.Get("--ts");
    if (v == "command") {
      o.resample_at_command_step = true;
    } else {
      o.resample_ts_s = Number("--ts", v, 1e-4, 10);
    }
  }
  o.keep_duplicates = args.Has("--keep-duplicates");
  for (const std::string& v : args.All("--topic")) {
    const size_t eq = v.find('=');
    static const char* roles[] = {"mesh", "mesh_filtered", "state", "tcp", "joints", "desired", "camera_pose"};
    bool known = false;
    for (const char* r : roles) known = known || (eq != std::string::npos && v.substr(0, eq) == r);
    if (!known || eq + 1 >= v.size()) {
      throw InputError("--topic " + v + ": expected ROLE=NAME with ROLE one of mesh, mesh_filtered, state, tcp, "
                       "joints, desired, camera_pose");
    }
    o.topics[v.substr(0, eq)] = v.substr(eq + 1);
  }
  if (!bag.empty() && !closed_loop.empty()) throw InputError("clothmpc import takes --rosbag or --closed-loop, not both");
  if ((bag.empty() && closed_loop.empty()) || out.empty()) {
    throw InputError(std::string("clothmpc import ") + (bag.empty() ? "--closed-loop takes RUN_DIR" : "--rosbag takes FILE.bag") +
                     " and --out DIR; see --help");
  }
  if (!campose.empty()) {
    o.camera_pose = fs::path(campose).extension() == ".csv" ? recording::ReadCameraPose(campose)
                                                            : rosbag_io::LastCameraPose(campose);
  }
  // Everything is read before anything is written.
  const rosbag_io::BagImport imp = !bag.empty() ? rosbag_io::ImportBag(bag, o)
                                                : rosbag_io::ImportMessages(rosbag_io::ClosedLoopCsvSource(closed_loop),
                                                                            closed_loop, o);
  // Beside the recording, the run as the replay reads it (docs/recordings.md "Replay of the real closed-loop runs"): `clothmpc replay-closed-loop OUT` replays the imported bag.
  const std::map<std::string, std::string> replay =
      !bag.empty() ? rosbag_io::ReplayInputsCsv(rosbag_io::BagReader(bag), o)
                   : rosbag_io::ReplayInputsCsv(rosbag_io::ClosedLoopCsvSource(closed_loop), o);
  rosbag_io::WriteBagImport(out, imp);
  if (!replay.empty()) {
    std::error_code ec;
    fs::create_directories(fs::path(out) / "replay", ec);
    if (ec) throw RuntimeError((fs::path(out) / "replay").string() + ": cannot create the folder: " + ec.message());
  }
  for (const auto& [file, text] : replay) WriteFileAtomically(fs::path(out) / "replay" / file, text);
  const recording::Recording& r = imp.recording;
  std::cout << out << ": " << r.num_frames() << " frames, " << r.grid.n_rows << "x" << r.grid.n_cols << " from "
            << imp.summary["mesh"]["topic"].get<std::string>() << " (" << imp.summary["mesh"]["source"].get<std::string>()
            << ")";
  if (r.grasp) std::cout << ", grasp " << r.grasp->t_s.size();
  if (r.tcp) std::cout << ", tcp " << r.tcp->t_s.size();
  if (imp.joints) std::cout << ", joints " << imp.joints->t_s.size();
  std::cout << "\n";
  return 0;
}

// ---------------------------------------------------------------------------------------------

class BagTap final : public runner::RunTap {
 public:
  explicit BagTap(rosbag_io::RunBagWriter& w) : w_(w) {}
  void CameraPose(const Eigen::Isometry3d& X_WC) override { w_.CameraPose(0.0, X_WC); }
  void Command(const clothmpc_robot_command& c) override { w_.DesiredTcp(c.t_s, c.X_WT.p_W, c.X_WT.q_xyzw); }
  void RobotState(double t_s, const clothmpc_robot_state& s) override {
    w_.ActualTcp(t_s, s.X_WT.p_W, s.X_WT.q_xyzw);
    if (s.num_joints > 0) w_.Joints(t_s, s.joints_rad, s.num_joints);
  }
  void Measurement(double t_now_s, const clothmpc_measurement& m) override {
    if (m.frame == CLOTHMPC_FRAME_CAMERA_RAW && m.n_rows > 0) {
      w_.ClothMesh(m.capture_time_s, t_now_s, m.n_rows, m.n_cols, m.positions);
    }
  }
  void WorldSample(double t_now_s, const clothmpc_measurement& m) override {
    w_.SomState(m.capture_time_s, t_now_s, m.n_rows, m.n_cols, m.positions, m.has_velocity ? m.velocities : nullptr);
  }

 private:
  rosbag_io::RunBagWriter& w_;
};

struct RunBagRecorder::Impl {
  fs::path partial, final_path;
  std::unique_ptr<rosbag_io::RunBagWriter> writer;
  std::unique_ptr<BagTap> tap;
};

RunBagRecorder::RunBagRecorder(const fs::path& run_dir) : impl_(std::make_unique<Impl>()) {
  std::error_code ec;
  fs::create_directories(run_dir, ec);
  if (ec) throw RuntimeError(run_dir.string() + ": cannot create the run folder: " + ec.message());
  impl_->final_path = run_dir / "run.bag";
  impl_->partial = run_dir / "run.bag.partial";
  // ROS time of t = 0: now, to the nanosecond (so a bag of a simulated run sorts with real ones).
  const int64_t epoch_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count();
  impl_->writer = std::make_unique<rosbag_io::RunBagWriter>(impl_->partial, epoch_ns);
  impl_->tap = std::make_unique<BagTap>(*impl_->writer);
}

RunBagRecorder::~RunBagRecorder() {
  if (impl_->writer) {
    impl_->writer.reset();
    std::error_code ec;
    fs::remove(impl_->partial, ec);
  }
}

runner::RunTap* RunBagRecorder::tap() { return impl_->tap.get(); }

void RunBagRecorder::Settings(const runner::ExperimentSpec& spec) {
  nlohmann::json settings = nlohmann::json::object();
  for (const auto& [pointer, value] : ReplaySettings(spec)) settings[pointer] = value;
  impl_->writer->Settings(0.0, settings);
}

fs::path RunBagRecorder::Finish() {
  impl_->writer->Close();
  impl_->writer.reset();
  std::error_code ec;
  fs::rename(impl_->partial, impl_->final_path, ec);
  if (ec) throw RuntimeError(impl_->final_path.string() + ": cannot move the bag into place: " + ec.message());
  return impl_->final_path;
}

}  // namespace clothmpc::app
