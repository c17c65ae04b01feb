// `clothmpc replay-closed-loop RUN | --all`: the project's controller and B-SOM on a recorded
// real closed-loop run (the data pack's closed_loop/ runs, a clothmpc run, or any bag of the
// authors' kind), compared with the commands the recorded node sent (u_TCP); docs/recordings.md "Replay of the real closed-loop runs".
#include "closed_loop_run.h"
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
#include "clothmpc/sim_vs_real/closed_loop_index.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using IndexRow = sim_vs_real::ClosedLoopIndexRow;


// A number of steps.csv (nine significant digits unless `fmt` says otherwise).
std::string Num(double v, const char* fmt = "%.9g") {
  char b[48];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

json ReplayOne(const RunSource& run, const fs::path& config, const std::vector<std::string>& user_sets,
               const fs::path& out, bool quiet) {
  runner::ValidatedConfig cfg = runner::LoadAndValidateOverrides(config, Overrides(run, user_sets));
  std::unique_ptr<runner::Experiment> ex = runner::Build(std::move(cfg));
  const runner::ClosedLoopRecording rec = ToRecording(ReadRawRun(*run.messages, run.label));
  const double ts_s = ex->ts_s;
  const json trajectory = ex->spec.reference.trajectory_as_given;
  const int hp = ex->problem_options.horizon_steps;
  const double solve_time_s = ex->spec.controller.solve_time_s;
  const json& observer = ex->spec.components.observer;
  const json w_v = observer.contains("vision_weight") ? observer["vision_weight"] : json();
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
                        {"tcp_orientation_rmse_deg", r.tcp_orientation_rmse_deg}, {"max_link_error_m", r.max_link_error_m},
                        {"best_lag_steps", r.best_lag_steps}, {"best_lag_s", r.best_lag_steps * ts_s},
                        {"tcp_position_rmse_at_best_lag_m", r.tcp_position_rmse_at_best_lag_m},
                        {"estimate_vs_vision_rmse_m", r.estimate_vs_vision_rmse_m},
                        {"vision_samples", r.vision_samples}, {"feedback_accepted", r.accepted}, {"feedback_late", r.late},
                        {"feedback_far", r.far}, {"feedback_invalid", r.invalid}, {"solver_failures", r.solver_failures},
                        {"dropped_solves", r.dropped_solves}, {"solve_time_s", solve_time_s},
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
      "  a clothmpc run folder (config.resolved.json, kpis.json and run.bag): the settings of its config;\n"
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
    const std::vector<IndexRow> index = sim_vs_real::ReadClosedLoopIndex(data / "closed_loop" / "index.csv");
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
    const runner::ComponentsSpec& components = ex->spec.components;
    for (const char* slot : {"/com", "/bsom", "/som"}) {
      const json& entry = components.At(slot);
      if (entry.is_null()) continue;
      // The B-SOM's model is inside the observer and the SOM is not used by the replay (but is
      // built): their parameters are the COM's when they are the same entry.
      if (std::string(slot) != "/com" && entry != components.com) continue;
      settings.push_back({std::string(slot) + "=" + WithParameters(entry, *ex->com).dump(), "--write-bag"});
    }
    WriteRunBag(ReadRawRun(*run.messages, run.label), settings, write_bag);
    if (!quiet) std::fprintf(stderr, "%s: wrote %s (commands, vision states, settings)\n", run.label.c_str(), write_bag.c_str());
    return 0;
  }
  ReplayOne(run, config, sets, out.empty() ? fs::path("runs") / "replay_closed_loop" / run.name : out, quiet);
  return 0;
}

}  // namespace clothmpc::app
