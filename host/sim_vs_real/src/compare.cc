// `clothmpc sim-vs-real`'s comparison: the jobs read and checked, the simulations run, both runs
// put in the same form and through clothmpc report's decomposition, the tables written.
#include "clothmpc/sim_vs_real/sim_vs_real.h"

#include <sys/types.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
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
#include "clothmpc/config/config.h"
#include "clothmpc/reference/trajectory.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/report/error_decomposition.h"
#include "clothmpc/runner/child_process.h"
#include "clothmpc/runner/run_record.h"
#include "clothmpc/sim_vs_real/closed_loop_index.h"
#include "clothmpc/report/error_decomposition.h"
#include "samples.h"

namespace clothmpc::sim_vs_real {
namespace {

using Clock = std::chrono::steady_clock;

// The mean over the two corners of one statistic of a difference of report.json (KPI1 averages
// the corners so); NaN when the difference is not available.
double CornerMean(const json& report, const char* key, const char* stat) {
  const json& d = report["differences"][key];
  if (d.contains("unavailable")) return kNaN;
  double sum = 0;
  for (const char* c : {"left", "right"}) {
    const json& v = d[c]["all"][stat];
    if (v.is_null()) return kNaN;
    sum += v.get<double>();
  }
  return 0.5 * sum;
}

// The norm of the mean of a difference (its constant part), averaged over the corners.
double CornerBias(const json& report, const char* key) {
  const json& d = report["differences"][key];
  if (d.contains("unavailable")) return kNaN;
  double sum = 0;
  for (const char* c : {"left", "right"}) {
    const json& m = d[c]["all"]["mean_m"];
    if (m.is_null()) return kNaN;
    sum += Eigen::Vector3d(m["x"].get<double>(), m["y"].get<double>(), m["z"].get<double>()).norm();
  }
  return 0.5 * sum;
}

struct Parts {
  double error = kNaN, a = kNaN, b = kNaN, c = kNaN, d_bias = kNaN, e = kNaN, f = kNaN;
  int rows = 0;
};

Parts FromReport(const json& report) {
  Parts p;
  // eq. (KPI1) on the vision: 1/2 (||RMSE(ref - vis)_L|| + ||RMSE(ref - vis)_R||); the norm of
  // the per-axis RMSE is the RMSE of the error's norm, the report's rmse_norm_m.
  p.error = CornerMean(report, "d_total", "rmse_norm_m");
  p.a = CornerMean(report, "a_mpc", "rmse_norm_m");
  p.b = CornerMean(report, "b_robot", "rmse_norm_m");
  p.c = CornerMean(report, "c_cloth_vision", "rmse_norm_m");
  p.d_bias = CornerBias(report, "d_total");
  p.e = CornerMean(report, "e_tracking", "rmse_norm_m");
  p.f = CornerMean(report, "f_vision", "rmse_norm_m");
  p.rows = report["differences"]["d_total"]["left"]["all"]["rows_used"].get<int>();
  return p;
}

// A number, or null where it is not finite (JSON has no NaN).
json NumberOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json PartsJson(const Parts& p) {
  const auto n = NumberOrNull;
  return {{"tracking_error_m", n(p.error)}, {"a_mpc_m", n(p.a)}, {"b_robot_m", n(p.b)}, {"c_cloth_vision_m", n(p.c)},
          {"d_total_bias_m", n(p.d_bias)}, {"e_tracking_m", n(p.e)}, {"f_vision_m", n(p.f)}, {"vision_states", p.rows}};
}

// One real run and its simulated twin.
struct Job {
  ClosedLoopIndexRow row;
  fs::path pack_dir;   ///< DATA/closed_loop/<session>/<experiment>
  fs::path dir;        ///< OUT/<experiment>
  std::vector<std::string> sets;  ///< the simulated run's overrides (child `clothmpc run --set`)
  json resolved;       ///< its resolved config
  reference::Trajectory reference;
  double tcp_offset_m = 0.09;
  std::vector<Sample> real;
  bool simulated_before = false;
  std::string error;   ///< the simulated run failed: why
  double sim_wall_s = 0;
  json camera;         ///< where the simulated camera was and how it segmented (comparison.json)
};

// The real segmentation's lost outline, in pixels per side: the median over the pack's two
// open-loop sessions (32 recordings of the 0.30 m cloth at rest, 0.98 m and 1.21 m from the
// camera; `ctest -R SeenBand`, docs/simulation.md "The lost outline"), data that none of the
// closed-loop runs compared here is part of.
constexpr int kRealSegmentationErosionPx = 6;
// How old the cloth a real mesh shows is when it is published, and stamped (its stamp is its
// reception in every mesh of the closed-loop runs): the median over the 2021-06-23 open-loop
// session, 0.288 s (0.20-0.32 s over 21 recordings), from the grasped corners against the
// measured TCP (`ctest -R SeenAge`), to the 10 ms.
constexpr double kRealVisionAgeS = 0.29;
// What is left of the seen grasp's error once that age is out, per camera axis (x right, y
// down, z depth) and its correlation time: the medians over the same 21 recordings, 12.0, 8.8
// and 5.8 mm and 0.12 s (`ctest -R SeenWander`), to the millimetre and the 10 ms.
constexpr double kRealVisionWanderM[3] = {0.012, 0.009, 0.006};
constexpr double kRealVisionWanderCorrelationS = 0.12;

// The simulated camera as the real one was: at the run's calibrated pose (the pack's
// camera_pose.csv) when it has one, seeing the cloth through a segmentation that misses its
// outline as the real one did, its meshes as old when published and stamped when published.
// Only for the simulated Kinect (another sensor is left as the config has it). Returns the
// overrides; fills `camera` with what was done (comparison.json's sim_camera).
std::vector<config::Override> RealCamera(const fs::path& pack_dir, json& camera) {
  std::vector<config::Override> o;
  Eigen::Isometry3d pose;
  const fs::path file = pack_dir / "camera_pose.csv";
  if (RecordedCameraPose(pack_dir, &pose)) {
    const Eigen::Vector3d p = pose.translation();
    const Eigen::Matrix3d R = pose.linear();
    std::string rows = "[";
    for (int i = 0; i < 3; ++i) {
      rows += std::string(i ? "," : "") + "[" + Exact(R(i, 0)) + "," + Exact(R(i, 1)) + "," + Exact(R(i, 2)) + "]";
    }
    o.push_back({"/sensor/camera_position_m=[" + Exact(p.x()) + "," + Exact(p.y()) + "," + Exact(p.z()) + "]", file.string()});
    o.push_back({"/sensor/camera_rotation_rows=" + rows + "]", file.string()});
    camera["pose_from"] = file.string();
  } else {
    camera["pose_from"] = "the config's /sensor (the run has no camera_pose.csv)";
  }
  o.push_back({"/sensor/segmentation_erosion_px=" + std::to_string(kRealSegmentationErosionPx),
               "clothmpc sim-vs-real (the real segmentation's lost outline, measured on the open-loop sessions)"});
  o.push_back({"/sensor/latency_s=" + Exact(kRealVisionAgeS),
               "clothmpc sim-vs-real (the real meshes' age when published, measured on the 2021-06-23 session)"});
  o.push_back({"/sensor/stamp=\"publish\"", "clothmpc sim-vs-real (the real meshes are stamped when published)"});
  const std::string wander = "[" + Exact(kRealVisionWanderM[0]) + "," + Exact(kRealVisionWanderM[1]) + "," + Exact(kRealVisionWanderM[2]) + "]";
  o.push_back({"/sensor/segmentation_wander_m=" + wander,
               "clothmpc sim-vs-real (the real meshes' wander against the measured TCP, 2021-06-23)"});
  o.push_back({"/sensor/segmentation_wander_correlation_s=" + Exact(kRealVisionWanderCorrelationS),
               "clothmpc sim-vs-real (the real meshes' wander against the measured TCP, 2021-06-23)"});
  camera["segmentation_erosion_px"] = kRealSegmentationErosionPx;
  camera["latency_s"] = kRealVisionAgeS;
  camera["stamp"] = "publish";
  camera["segmentation_wander_m"] = json::parse(wander);
  camera["segmentation_wander_correlation_s"] = kRealVisionWanderCorrelationS;
  return o;
}

std::string Name(const ClosedLoopIndexRow& r) { return r.session + "/" + r.experiment; }

std::string ReadSmallFile(const fs::path& p) { return ReadInputFile(p, kMaxJsonFileBytes, "a JSON file"); }

// A simulation of the same config finished in the folder before (kpis.json is written last; an
// interrupted run says so in it).
bool SimulatedBefore(const Job& j) {
  std::error_code ec;
  const fs::path run = j.dir / "run";
  if (!fs::is_regular_file(run / "kpis.json", ec) || !fs::is_regular_file(run / "log.csv", ec)) return false;
  try {
    const json k = json::parse(ReadSmallFile(run / "kpis.json"));
    if (!k.is_object() || k.value("interrupted", false)) return false;
    return json::parse(ReadSmallFile(run / "config.resolved.json")) == j.resolved;
  } catch (const std::exception&) {
    return false;
  }
}

std::string TailOf(const fs::path& file, size_t max_bytes) {
  std::ifstream in(file, std::ios::binary);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (s.size() > max_bytes) s = s.substr(s.size() - max_bytes);
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

// The simulations not done before, N at a time, each `clothmpc run` in a child process (which
// dies with this one, so that a resume never meets a stray run writing into its folder).
void Simulate(std::vector<Job>& jobs, const fs::path& config, int threads, bool quiet) {
  struct Running {
    size_t job;
    pid_t pid;
    Clock::time_point started;
  };
  std::vector<Running> running;
  size_t next = 0;
  int todo = 0, started = 0;
  for (const Job& j : jobs) todo += j.simulated_before ? 0 : 1;
  for (;;) {
    while (static_cast<int>(running.size()) < threads && next < jobs.size()) {
      Job& j = jobs[next++];
      if (j.simulated_before) continue;
      const fs::path run = j.dir / "run";
      std::error_code ec;
      fs::remove_all(run, ec);
      fs::create_directories(j.dir, ec);
      if (ec) throw RuntimeError(j.dir.string() + ": cannot create folder: " + ec.message());
      std::vector<std::string> args = {"clothmpc", "run", config.string()};
      for (const std::string& s : j.sets) {
        args.push_back("--set");
        args.push_back(s);
      }
      for (const std::string& a : {std::string("--out"), run.string(), std::string("--quiet")}) args.push_back(a);
      ++started;
      if (!quiet) {
        std::fprintf(stderr, "sim-vs-real: [%d/%d] %s: simulating (trajectory %d, Ts %s ms, Hp %d, W_V %s) -> %s\n", started, todo,
                     j.row.experiment.c_str(), j.row.traj, Fmt(1e3 * j.row.ts_s, "%g").c_str(), j.row.hp,
                     Fmt(j.row.w_v, "%.2f").c_str(), run.c_str());
      }
      running.push_back({next - 1, runner::SpawnSelf(args, j.dir / "run.stderr"), Clock::now()});
    }
    if (running.empty()) break;
    int status = 0;
    const pid_t w = ::waitpid(-1, &status, 0);
    if (w < 0) {
      if (errno == EINTR) continue;
      throw RuntimeError(std::string("waitpid: ") + std::strerror(errno));
    }
    const auto it = std::find_if(running.begin(), running.end(), [&](const Running& r) { return r.pid == w; });
    if (it == running.end()) continue;
    Job& j = jobs[it->job];
    j.sim_wall_s = std::chrono::duration<double>(Clock::now() - it->started).count();
    std::error_code ec;
    if (WIFSIGNALED(status)) {
      j.error = "killed by signal " + std::to_string(WTERMSIG(status)) + ": " + TailOf(j.dir / "run.stderr", 300);
    } else if (WEXITSTATUS(status) != 0) {
      j.error = "exit status " + std::to_string(WEXITSTATUS(status)) + ": " + TailOf(j.dir / "run.stderr", 300);
    } else if (!fs::is_regular_file(j.dir / "run" / "kpis.json", ec)) {
      j.error = "exited 0 without writing kpis.json";
    }
    if (!quiet) {
      if (j.error.empty()) {
        std::fprintf(stderr, "sim-vs-real: %s: simulated in %.1f s\n", j.row.experiment.c_str(), j.sim_wall_s);
      } else {
        std::fprintf(stderr, "sim-vs-real: %s: the simulated run failed (%s)\n", j.row.experiment.c_str(), j.error.c_str());
      }
    }
    running.erase(it);
  }
}

// The real run in the form of a run folder's config: what is known of it (the index row's
// settings, the twin's Δh, the authors' B-SOM, robot and camera node), the rest the schema's, as
// a run record is validated. Building a config (docs/architecture.md "The typed experiment"):
// the one place of this command that writes one for a real run.
json RealRunConfig(const Job& j) {
  config::Document doc;
  doc.path = j.dir / "real" / "config.resolved.json";
  doc.value = {
      {"description", "The authors' real closed-loop run " + Name(j.row) + " (" + j.pack_dir.string() + ") in the form of "
                      "clothmpc sim-vs-real: at each vision state (som_state_4x4.csv, nodes 0 and 3) from the first command to "
                      "the end of the reference, the reference row round(t / Ts), the latest u_TCP and the measured TCP (tcp.csv) "
                      "interpolated."},
      {"reference", {{"trajectory", j.row.traj}, {"source", "data_pack"}}},
      {"controller", {{"ts_s", j.row.ts_s}, {"horizon_steps", j.row.hp}, {"tcp_offset_m", j.tcp_offset_m}}},
      {"observer", {{"plugin", "observer/bsom"}, {"vision_weight", j.row.w_v}}},
      {"robot", {{"plugin", "robot/wam_ros"}}},
      // The authors' vision node sent the 4 x 4 world-frame state (mpc_vision/SOMstate: the
      // pack's som_state_4x4.csv).
      {"sensor", {{"plugin", "sensor/ros_mesh"}, {"message", "som_state"}, {"n_rows", 4}}}};
  return runner::ValidateRecordedConfig(std::move(doc)).doc.value;
}

// The comparison of one run (its simulation done): both in the report's form, both reports.
json Compare(const Job& j) {
  const fs::path run = j.dir / "run";
  const std::vector<Sample> sim = SimSamples(run / "log.csv", j.reference, j.row.ts_s, j.real.back().t_s);
  const json real_kpis = {{"naive_kpi1_m_in_index", NumberOrNull(j.row.naive_kpi1_m)}};
  const runner::RunRecord sim_run = runner::ReadRunRecord(run);
  const json& sim_kpis = sim_run.kpis;
  WriteReportFolder(j.dir / "real", j.real, false, RealRunConfig(j), real_kpis);
  WriteReportFolder(j.dir / "sim", sim, true, sim_run.cfg.doc.value, sim_kpis);
  const Parts r = FromReport(report::WriteRunReport(j.dir / "real"));
  const Parts s = FromReport(report::WriteRunReport(j.dir / "sim"));
  // How much of the gap is the real vision's constant offset (the pack README: the real cloth is
  // seen narrower and higher than it hangs)? The simulated vision moved, after the fact, so that
  // its first seen offset is the real run's: the controller does not react to the move, so this
  // splits the gap into that offset and the rest; it is not a prediction.
  const Vec6 moved_by = SeenOffset(j.real) - SeenOffset(sim);
  WriteReportFolder(j.dir / "sim_seen_offset", VisionMoved(sim, moved_by), true, sim_run.cfg.doc.value, sim_kpis);
  const Parts m = FromReport(report::WriteRunReport(j.dir / "sim_seen_offset"));
  // And how much is the real controller's lag behind its reference (the simulated one has
  // none)? The real run's error against the reference as late as its commands follow it.
  const double real_lag_s = CommandLagS(j.real);
  double real_against_late_reference = kNaN;
  if (std::isfinite(real_lag_s)) {
    WriteReportFolder(j.dir / "real_reference_late", ReferenceLate(j.real, j.reference, j.row.ts_s, real_lag_s), false,
                      RealRunConfig(j), real_kpis);
    real_against_late_reference = FromReport(report::WriteRunReport(j.dir / "real_reference_late")).error;
  }
  const double diff = s.error - r.error;
  const auto n = NumberOrNull;
  const json out = {{"run", Name(j.row)}, {"trajectory", j.row.traj}, {"ts_s", j.row.ts_s}, {"horizon_steps", j.row.hp},
                    {"vision_weight", j.row.w_v},
                    {"naive_kpi1_m_in_index", n(j.row.naive_kpi1_m)},
                    {"window_s", {j.real.front().t_s, j.real.back().t_s}},
                    {"real", PartsJson(r)}, {"sim", PartsJson(s)},
                    {"command_lag_s", {{"real", n(real_lag_s)}, {"sim", n(CommandLagS(sim))}}},
                    {"real_against_reference_late",
                     {{"tracking_error_m", n(real_against_late_reference)},
                      {"note", "post hoc: the real run's error against the reference command_lag_s.real later"}}},
                    {"sim_with_real_seen_offset",
                     {{"tracking_error_m", n(m.error)},
                      {"d_total_bias_m", n(m.d_bias)},
                      {"vision_moved_by_m", {{"left", {moved_by[0], moved_by[1], moved_by[2]}},
                                             {"right", {moved_by[3], moved_by[4], moved_by[5]}}}},
                      {"note", "post hoc: the simulated vision moved so that its first seen offset (vis - TCP) is the real "
                               "run's; the controller did not react to it"}}},
                    {"sim_kpi1_m", sim_kpis.value("kpi1_m", json(nullptr))},
                    {"sim_camera", j.camera},
                    {"seen_lower_width_m", {{"real", n(SeenLowerWidthM(j.real))}, {"sim", n(SeenLowerWidthM(sim))}}},
                    {"difference_m", n(diff)},
                    {"within_1cm", std::isfinite(diff) && std::abs(diff) <= kBandM},
                    {"cloth", sim_run.spec.components.som}};
  WriteFileAtomically(j.dir / "comparison.json", out.dump(2) + "\n");
  return out;
}

double Get(const json& j, const char* a, const char* b = nullptr) {
  const json& v = b ? j[a][b] : j[a];
  return v.is_number() ? v.get<double>() : kNaN;
}

// What the simulated camera was, for report.md: the real camera's settings when they were set
// (the same on every run but the pose), else that the config's camera was kept.
std::string CameraLine(const std::vector<json>& rows) {
  int posed = 0, set = 0;
  json any;
  for (const json& c : rows) {
    const json& cam = c.value("sim_camera", json());
    if (!cam.is_object() || !cam.contains("segmentation_erosion_px")) continue;
    ++set;
    any = cam;
    posed += cam.value("pose_from", "").find("camera_pose.csv") != std::string::npos &&
             cam.value("pose_from", "").find("no camera_pose.csv") == std::string::npos;
  }
  if (set == 0) return "Simulated camera: the config's /sensor as it is (not the simulated Kinect, or no run).\n\n";
  return "Simulated camera: the real one as measured on the pack's open-loop sessions, " +
         std::to_string(any["segmentation_erosion_px"].get<int>()) + " px of the cloth's outline lost, meshes " +
         Fmt(any["latency_s"].get<double>(), "%.2f") + " s old when published and stamped then, wandering by (" +
         Fmt(1e3 * any["segmentation_wander_m"][0].get<double>(), "%.0f") + ", " + Fmt(1e3 * any["segmentation_wander_m"][1].get<double>(), "%.0f") +
         ", " + Fmt(1e3 * any["segmentation_wander_m"][2].get<double>(), "%.0f") + ") mm over " +
         Fmt(any["segmentation_wander_correlation_s"].get<double>(), "%.2f") + " s; at the run's calibrated pose on " +
         std::to_string(posed) + " of the " + std::to_string(set) + " runs (the others: the config's); comparison.json sim_camera.\n\n";
}

void WriteTables(const fs::path& out, const std::vector<json>& rows, const std::string& cloth_label, bool quiet) {
  std::ostringstream md, csv;
  md << "# Does the simulated scheme predict the real one? (clothmpc sim-vs-real)\n\n"
     << "Cloth: " << cloth_label << ". Error = eq. (KPI1) on the vision, 1/2 (RMSE||ref - vis||_L + RMSE||ref - vis||_R), "
     << "over the vision states at 20 Hz from the first command to the end of the reference (and of the shorter run), "
     << "in mm; the real one is the pack's naive KPI1. (a) MPC, (b) robot, (c) cloth + vision: clothmpc report's "
     << "decomposition (RMSE of the norm, mean of the corners); (d) bias: the norm of the mean of ref - vis (its constant "
     << "part); (e) ref - y and (f) vis - y: the simulated cloth's true corners.\n\n"
     << CameraLine(rows) << "| run | traj | Ts ms | Hp | W_V | real mm | sim mm | sim - real mm | within 1 cm | real (a) | real (b) | real (c) | "
        "real (d) bias | sim (a) | sim (b) | sim (c) | sim (d) bias | sim (e) | sim (f) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  csv << "run,trajectory,ts_s,horizon_steps,vision_weight,real_error_m,sim_error_m,difference_m,within_1cm,"
         "real_a_mpc_m,real_b_robot_m,real_c_cloth_vision_m,real_d_bias_m,sim_a_mpc_m,sim_b_robot_m,sim_c_cloth_vision_m,"
         "sim_d_bias_m,sim_e_tracking_m,sim_f_vision_m,naive_kpi1_m_in_index,real_vision_states,sim_vision_states,window_end_s,"
         "sim_error_with_real_seen_offset_m,real_command_lag_s,sim_command_lag_s,real_error_against_reference_late_m,"
         "real_seen_lower_width_m,sim_seen_lower_width_m\n";
  auto mm = [](double v) { return Fmt(1e3 * v, "%.1f"); };
  for (const json& c : rows) {
    const json& r = c["real"];
    const json& s = c["sim"];
    const json& o = c["sim_with_real_seen_offset"];  // the CSV has the split of the second table too
    const bool within = c["within_1cm"].get<bool>();
    md << "| " << c["run"].get<std::string>() << " | " << c["trajectory"] << " | " << Fmt(1e3 * Get(c, "ts_s"), "%.0f") << " | "
       << c["horizon_steps"] << " | " << Fmt(Get(c, "vision_weight"), "%.2f") << " | " << mm(Get(r, "tracking_error_m")) << " | "
       << mm(Get(s, "tracking_error_m")) << " | " << Fmt(1e3 * Get(c, "difference_m"), "%+.1f") << " | " << (within ? "yes" : "no")
       << " | " << mm(Get(r, "a_mpc_m")) << " | " << mm(Get(r, "b_robot_m")) << " | " << mm(Get(r, "c_cloth_vision_m")) << " | "
       << mm(Get(r, "d_total_bias_m")) << " | " << mm(Get(s, "a_mpc_m")) << " | " << mm(Get(s, "b_robot_m")) << " | "
       << mm(Get(s, "c_cloth_vision_m")) << " | " << mm(Get(s, "d_total_bias_m")) << " | " << mm(Get(s, "e_tracking_m")) << " | "
       << mm(Get(s, "f_vision_m")) << " |\n";
    auto e = [](double v) { return std::isfinite(v) ? Exact(v) : std::string(); };
    csv << c["run"].get<std::string>() << "," << c["trajectory"] << "," << Exact(Get(c, "ts_s")) << "," << c["horizon_steps"] << ","
        << Exact(Get(c, "vision_weight")) << "," << e(Get(r, "tracking_error_m")) << "," << e(Get(s, "tracking_error_m")) << ","
        << e(Get(c, "difference_m")) << "," << (within ? "yes" : "no") << "," << e(Get(r, "a_mpc_m")) << "," << e(Get(r, "b_robot_m"))
        << "," << e(Get(r, "c_cloth_vision_m")) << "," << e(Get(r, "d_total_bias_m")) << "," << e(Get(s, "a_mpc_m")) << ","
        << e(Get(s, "b_robot_m")) << "," << e(Get(s, "c_cloth_vision_m")) << "," << e(Get(s, "d_total_bias_m")) << ","
        << e(Get(s, "e_tracking_m")) << "," << e(Get(s, "f_vision_m")) << "," << e(Get(c, "naive_kpi1_m_in_index")) << ","
        << r["vision_states"] << "," << s["vision_states"] << "," << e(c["window_s"][1].get<double>()) << ","
        << e(Get(o, "tracking_error_m")) << "," << e(Get(c, "command_lag_s", "real")) << ","
        << e(Get(c, "command_lag_s", "sim")) << "," << e(Get(c, "real_against_reference_late", "tracking_error_m")) << ","
        << e(Get(c, "seen_lower_width_m", "real")) << "," << e(Get(c, "seen_lower_width_m", "sim")) << "\n";
  }
  md << "\nWhere the gap goes (after the fact, not a prediction), in mm: \"sim + real offset\", the simulated error with "
        "its vision moved by the difference of the two runs' first seen offsets (vis - TCP), the real vision's constant "
        "offset, to which the controller did not react; the lag, how late each run's commanded TCP follows the reference "
        "(the shift that best aligns it with the corners' midpoint, horizontally), in s; the real error against the "
        "reference that late; and what the two leave.\n\n"
     << "| run | real | sim | gap | sim + real offset | real lag s | sim lag s | real against the late reference | left |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const json& c : rows) {
    const double real = Get(c["real"], "tracking_error_m"), sim = Get(c["sim"], "tracking_error_m");
    const double moved = Get(c["sim_with_real_seen_offset"], "tracking_error_m");
    const double late = Get(c["real_against_reference_late"], "tracking_error_m");
    md << "| " << c["run"].get<std::string>() << " | " << mm(real) << " | " << mm(sim) << " | " << Fmt(1e3 * (sim - real), "%+.1f")
       << " | " << mm(moved) << " | " << Fmt(Get(c, "command_lag_s", "real"), "%.2f") << " | "
       << Fmt(Get(c, "command_lag_s", "sim"), "%.2f") << " | " << mm(late) << " | "
       << Fmt(1e3 * (moved - late), "%+.1f") << " |\n";
  }
  WriteFileAtomically(out / "report.md", md.str());
  WriteFileAtomically(out / "report.csv", csv.str());
  if (!quiet) std::cerr << md.str();
}

// RUN as named: an experiment of the index, session/experiment, or the run's folder in the pack.
const ClosedLoopIndexRow& FindRun(const std::string& named, const std::vector<ClosedLoopIndexRow>& index, const fs::path& data) {
  std::error_code ec;
  for (const ClosedLoopIndexRow& r : index) {
    if (named == r.experiment || named == Name(r)) return r;
    const fs::path folder = data / "closed_loop" / r.session / r.experiment;
    if (fs::exists(named, ec) && fs::equivalent(named, folder, ec)) return r;
  }
  std::string all;
  for (const ClosedLoopIndexRow& r : index) all += (all.empty() ? "" : ", ") + r.experiment;
  throw InputError(named + ": not a run of " + (data / "closed_loop" / "index.csv").string() + "; expected one of " + all +
                   " (or SESSION/EXPERIMENT, its folder, or --all)");
}

// Everything is read and checked first: bad input stops the command before anything is
// written. Returns the jobs; `cloth_entry` receives the simulated cloth's model entry.
std::vector<Job> PrepareJobs(const Request& r, json& cloth_entry) {
  // The cloth: /som of the --cloth config (its /extends followed). Building a config, not
  // reading one: the entry goes into each twin's config as a --set (the one place of this
  // command that takes JSON out of an experiment file).
  const config::Document cloth_doc = config::Load(r.cloth);
  const json::json_pointer som_ptr("/som");
  if (!cloth_doc.value.contains(som_ptr) || !cloth_doc.value[som_ptr].is_object() || !cloth_doc.value[som_ptr].contains("plugin")) {
    throw InputError(r.cloth.string() + ": /som " + (cloth_doc.value.contains(som_ptr) ? "= " + config::ValueText(cloth_doc.value[som_ptr]) : "missing") +
                     "; expected the simulated cloth, a model entry {\"plugin\": \"model/...\", ...} (e.g. "
                     "configs/validation/bullet_som_n10.json)");
  }
  cloth_entry = cloth_doc.value[som_ptr];
  const fs::path data = DataDir();
  if (data.empty()) throw InputError("clothmpc sim-vs-real: the authors' data pack is not found ($CLOTHMPC_DATA, else ../shared/data)");
  const fs::path index_file = data / "closed_loop" / "index.csv";
  const std::vector<ClosedLoopIndexRow> index = ReadClosedLoopIndex(index_file);
  std::vector<ClosedLoopIndexRow> selected;
  if (r.all) {
    selected = index;
  } else {
    for (const std::string& named : r.runs) {
      const ClosedLoopIndexRow& r = FindRun(named, index, data);
      if (std::none_of(selected.begin(), selected.end(), [&](const ClosedLoopIndexRow& x) { return x.line == r.line; })) selected.push_back(r);
    }
  }
  std::vector<Job> jobs;
  const std::string model_lut = R"({"plugin": "model/linear_com", "n_rows": 4})";
  for (const ClosedLoopIndexRow& row : selected) {
    Job j;
    j.row = row;
    j.pack_dir = data / "closed_loop" / row.session / row.experiment;
    j.dir = r.out / row.experiment;
    // The run's settings each from its index line, so that a bad one is reported there.
    const std::string at = index_file.string() + ":" + std::to_string(row.line);
    std::vector<config::Override> o = {
        {"/reference/trajectory=" + std::to_string(row.traj), at},
        {"/reference/source=\"data_pack\"", "clothmpc sim-vs-real (the real node read the pack's ref_<k>{L,R}.csv)"},
        {"/controller/ts_s=" + Fmt(row.ts_s, "%.17g"), at},
        {"/controller/horizon_steps=" + std::to_string(row.hp), at},
        {"/observer/vision_weight=" + Fmt(row.w_v, "%.17g"), at},
        // The authors' LUT row for the run's Ts, as their node loaded it (data pack).
        {"/com=" + model_lut, "clothmpc sim-vs-real (the authors' LUT row)"},
        {"/bsom=" + model_lut, "clothmpc sim-vs-real (the authors' LUT row)"},
        {"/som=" + cloth_entry.dump(), r.cloth.string()}};
    std::vector<config::Override> user;
    for (const std::string& s : r.sets) user.push_back({s, "--set"});
    // The camera before the user's --set, so that --set /sensor/... has the last word.
    std::vector<config::Override> probe = o;
    probe.insert(probe.end(), user.begin(), user.end());
    const json sensor = runner::LoadAndValidateOverrides(r.config, probe).doc.value.value("sensor", json::object());
    if (sensor.value("plugin", "") == "sensor/rgbd_sim") {
      const std::vector<config::Override> camera = RealCamera(j.pack_dir, j.camera);
      o.insert(o.end(), camera.begin(), camera.end());
    }
    o.insert(o.end(), user.begin(), user.end());
    std::unique_ptr<runner::Experiment> ex = runner::Build(runner::LoadAndValidateOverrides(r.config, o));
    for (const config::Override& x : o) j.sets.push_back(x.assignment);
    j.resolved = ex->cfg.doc.value;
    j.reference = ex->trajectory;
    j.tcp_offset_m = ex->spec.controller.tcp_offset_m;
    j.real = RealSamples(j.pack_dir, j.reference, row.ts_s);
    jobs.push_back(std::move(j));
  }
  for (Job& j : jobs) {
    j.simulated_before = SimulatedBefore(j);
    if (j.simulated_before && !r.quiet) {
      std::fprintf(stderr, "sim-vs-real: %s: simulated before (%s), not run again\n", j.row.experiment.c_str(), (j.dir / "run").c_str());
    }
  }
  return jobs;
}

}  // namespace

Result SimulateAndCompare(const Request& r) {
  json cloth_entry;
  std::vector<Job> jobs = PrepareJobs(r, cloth_entry);

  // --- The simulations, then the comparisons (cheap: recomputed every time).
  Simulate(jobs, r.config, r.threads, r.quiet);
  std::vector<json> rows;
  int failed = 0;
  for (const Job& j : jobs) {
    if (!j.error.empty()) {
      ++failed;
      continue;
    }
    const json c = Compare(j);
    if (!r.quiet) {
      std::fprintf(stderr, "sim-vs-real: %s: real %s mm, simulated %s mm (%s mm) -> %s\n", j.row.experiment.c_str(),
                   Fmt(1e3 * Get(c, "real", "tracking_error_m"), "%.1f").c_str(), Fmt(1e3 * Get(c, "sim", "tracking_error_m"), "%.1f").c_str(),
                   Fmt(1e3 * Get(c, "difference_m"), "%+.1f").c_str(), (j.dir / "comparison.json").c_str());
    }
    rows.push_back(c);
  }
  std::error_code ec;
  fs::create_directories(r.out, ec);
  if (ec) throw RuntimeError(r.out.string() + ": cannot create folder: " + ec.message());
  WriteTables(r.out, rows, r.cloth.string() + " (/som: " + cloth_entry.dump() + ")", r.quiet);
  Result result;
  result.compared = rows.size();
  for (const Job& j : jobs) {
    if (!j.error.empty()) result.failures.push_back({j.row.experiment, j.error});
  }
  return result;
}

}  // namespace clothmpc::sim_vs_real
