// `clothmpc replay-closed-loop RUN_DIR | --all`: the project's controller and B-SOM on the
// authors' recorded real closed-loop runs (data pack closed_loop/, README there), compared
// with the commands the authors' node sent (u_TCP).
#include "replay_closed_loop_command.h"

#include <algorithm>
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
#include "clothmpc/common/paths.h"
#include "clothmpc/runner/closed_loop_replay.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* kHelp =
    "usage: clothmpc replay-closed-loop RUN_DIR [--config CONFIG] [--set /ptr=value]... [--out DIR] [--quiet]\n"
    "       clothmpc replay-closed-loop --all [--config CONFIG] [--set ...]... [--out DIR] [--quiet]\n"
    "\n"
    "Feeds a recorded real closed-loop run (a folder of the data pack's closed_loop/, e.g.\n"
    "closed_loop/session_2021_07_14/cl8_traj10_ts20_hp25_feedback_w20) through the project's\n"
    "controller and observer: the recorded vision state (som_state_4x4.csv) reaches the B-SOM\n"
    "at its recorded reception time with its capture stamp, the MPC plans every Ts from the\n"
    "estimate (trajectory, Ts, Hp and W_V from the pack's index.csv), and each command, as the\n"
    "TCP pose the node publishes, is set beside the recorded u_tcp.csv row of the same step.\n"
    "CONFIG defaults to configs/paper/replay_closed_loop.json (the authors' node settings).\n"
    "DIR (default runs/replay_closed_loop/<run>) receives steps.csv and summary.json; --all\n"
    "replays every run of index.csv into DIR (default runs/replay_closed_loop) and writes\n"
    "report.md and report.csv.\n";

struct IndexRow {
  std::string session, experiment;
  int traj = 0, hp = 0;
  double ts_s = 0, w_v = 0;
};

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      f.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  f.push_back(cur);
  return f;
}

std::vector<IndexRow> ReadIndex(const fs::path& file) {
  CheckInputFile(file, kMaxTableFileBytes, "the closed-loop index (a CSV file)");
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot read the closed-loop index");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = SplitCsv(line);
  auto col = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(file.string() + ":1: no column " + name);
    return static_cast<size_t>(it - header.begin());
  };
  const size_t cs = col("session"), ce = col("experiment"), ct = col("traj"), cts = col("Ts_s"), ch = col("Hp"), cw = col("W_V");
  std::vector<IndexRow> rows;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const std::vector<std::string> f = SplitCsv(line);
    try {
      rows.push_back({f.at(cs), f.at(ce), std::stoi(f.at(ct)), std::stoi(f.at(ch)), std::stod(f.at(cts)), std::stod(f.at(cw))});
    } catch (const std::exception&) {
      throw InputError(file.string() + ":" + std::to_string(n) + ": expected session, experiment, traj, Ts_s, Hp, W_V");
    }
  }
  return rows;
}

Eigen::Isometry3d Pose(const std::vector<double>& r, size_t first) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(r[first], r[first + 1], r[first + 2]);
  X.linear() = Eigen::Quaterniond(r[first + 6], r[first + 3], r[first + 4], r[first + 5]).normalized().toRotationMatrix();
  return X;
}

// u_tcp.csv (rec_ns, stamp_ns, seq, px..qw) and som_state_4x4.csv (rec_ns, stamp_ns, seq,
// n_full, x0.., y.., z.., vx.., vy.., vz..) with times relative to the first command's stamp.
runner::ClosedLoopRecording LoadRun(const fs::path& dir) {
  CsvOptions co;
  co.has_header = true;
  co.allow_nan = true;
  const NumericTable u = ReadNumericCsv(dir / "u_tcp.csv", co);
  const NumericTable s = ReadNumericCsv(dir / "som_state_4x4.csv", co);
  if (u.rows.empty() || u.num_cols() != 10) throw InputError((dir / "u_tcp.csv").string() + ": expected rec_ns,stamp_ns,seq,px,py,pz,qx,qy,qz,qw rows");
  const size_t nodes = (s.num_cols() - 4) / 6;
  const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(nodes))));
  if (s.rows.empty() || side * side != static_cast<int>(nodes) || 4 + 6 * nodes != s.num_cols()) {
    throw InputError((dir / "som_state_4x4.csv").string() + ": expected rec_ns,stamp_ns,seq,n_full and 6 n² state columns");
  }
  runner::ClosedLoopRecording rec;
  rec.n_rows = rec.n_cols = side;
  const double t0 = u.rows.front()[1];
  for (const std::vector<double>& r : u.rows) rec.commands.push_back({(r[1] - t0) * 1e-9, Pose(r, 3)});
  for (const std::vector<double>& r : s.rows) {
    runner::RecordedVision v;
    v.delivery_s = (r[0] - t0) * 1e-9;
    v.capture_s = (r[1] - t0) * 1e-9;
    v.positions = Eigen::Map<const Eigen::VectorXd>(r.data() + 4, static_cast<Eigen::Index>(3 * nodes));
    v.velocities = Eigen::Map<const Eigen::VectorXd>(r.data() + 4 + 3 * nodes, static_cast<Eigen::Index>(3 * nodes));
    if (!v.positions.allFinite()) continue;  // a state the vision node could not fill
    if (!v.velocities.allFinite()) v.velocities.setZero();
    rec.vision.push_back(v);
  }
  std::stable_sort(rec.vision.begin(), rec.vision.end(),
                   [](const runner::RecordedVision& a, const runner::RecordedVision& b) { return a.delivery_s < b.delivery_s; });
  return rec;
}

std::string Num(double v, const char* fmt = "%.9g") {
  char b[48];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

json ReplayOne(const fs::path& data, const IndexRow& row, const fs::path& config, const std::vector<std::string>& user_sets,
               const fs::path& out, bool quiet) {
  const fs::path dir = data / "closed_loop" / row.session / row.experiment;
  std::vector<std::string> sets = {"/reference/trajectory=" + std::to_string(row.traj),
                                   "/controller/ts_s=" + Num(row.ts_s, "%.17g"),
                                   "/controller/horizon_steps=" + std::to_string(row.hp),
                                   "/observer/vision_weight=" + Num(row.w_v, "%.17g")};
  for (const std::string& s : user_sets) sets.push_back(s);
  runner::ValidatedConfig cfg = runner::LoadAndValidate(config, sets);
  std::unique_ptr<runner::Experiment> ex = runner::Build(std::move(cfg));
  const runner::ClosedLoopRecording rec = LoadRun(dir);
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
  const json summary = {{"run", row.session + "/" + row.experiment}, {"trajectory", row.traj}, {"ts_s", row.ts_s},
                        {"horizon_steps", row.hp}, {"vision_weight", row.w_v}, {"steps", r.steps.size()},
                        {"tcp_position_rmse_m", r.tcp_position_rmse_m}, {"tcp_position_max_m", r.tcp_position_max_m},
                        {"tcp_orientation_rmse_deg", r.tcp_orientation_rmse_deg},
                        {"best_lag_steps", r.best_lag_steps}, {"best_lag_s", r.best_lag_steps * row.ts_s},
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
                 row.experiment.c_str(), 1e3 * r.tcp_position_rmse_m, 1e3 * r.tcp_position_max_m,
                 1e3 * r.tcp_position_rmse_at_best_lag_m, r.best_lag_steps * row.ts_s, r.tcp_orientation_rmse_deg, 1e3 * r.estimate_vs_vision_rmse_m, r.vision_samples,
                 r.accepted, r.late, r.far, out.c_str());
  }
  return summary;
}

}  // namespace

int ReplayClosedLoopCommand(int argc, char** argv, int first) {
  std::vector<std::string> positional, sets;
  fs::path config = ProjectDir() / "configs" / "paper" / "replay_closed_loop.json", out;
  bool all = false, quiet = false;
  for (int i = first; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() {
      if (i + 1 >= argc) throw InputError(s + " needs a value; see clothmpc replay-closed-loop --help");
      return std::string(argv[++i]);
    };
    if (s == "--help" || s == "-h") {
      std::cout << kHelp;
      return 0;
    } else if (s == "--config") {
      config = value();
    } else if (s == "--set") {
      sets.push_back(value());
    } else if (s == "--out") {
      out = value();
    } else if (s == "--all") {
      all = true;
    } else if (s == "--quiet" || s == "-q") {
      quiet = true;
    } else if (!s.empty() && s[0] == '-') {
      throw InputError("unknown option " + s + "; see clothmpc replay-closed-loop --help");
    } else {
      positional.push_back(s);
    }
  }
  const fs::path data = DataDir();
  if (data.empty()) throw InputError("clothmpc replay-closed-loop: the authors' data pack is not found ($CLOTHMPC_DATA, else ../shared/data)");
  const std::vector<IndexRow> index = ReadIndex(data / "closed_loop" / "index.csv");
  if (all) {
    if (!positional.empty()) throw InputError("clothmpc replay-closed-loop --all takes no RUN_DIR; see --help");
    const fs::path base = out.empty() ? fs::path("runs") / "replay_closed_loop" : out;
    std::ostringstream md, csv;
    md << "# The project's controller and B-SOM on the authors' real closed-loop runs (clothmpc replay-closed-loop --all)\n\n"
       << "| run | traj | Ts ms | Hp | W_V | steps | TCP command RMSE mm | max mm | recorded lag s | RMSE at that lag mm | orientation RMSE deg | B-SOM vs vision mm | vision accepted / samples |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    csv << "run,trajectory,ts_s,horizon_steps,vision_weight,steps,tcp_position_rmse_m,tcp_position_max_m,tcp_orientation_rmse_deg,"
           "estimate_vs_vision_rmse_m,feedback_accepted,vision_samples,best_lag_s,tcp_position_rmse_at_best_lag_m\n";
    for (const IndexRow& row : index) {
      const json s = ReplayOne(data, row, config, sets, base / row.experiment, quiet);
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
  if (positional.size() != 1) throw InputError("clothmpc replay-closed-loop takes one RUN_DIR (or --all); see --help");
  const fs::path dir = fs::absolute(positional[0]).lexically_normal();
  const std::string name = dir.filename().string(), session = dir.parent_path().filename().string();
  const auto it = std::find_if(index.begin(), index.end(), [&](const IndexRow& r) { return r.experiment == name && r.session == session; });
  if (it == index.end()) {
    std::string known;
    for (const IndexRow& r : index) known += "\n  " + r.session + "/" + r.experiment;
    throw InputError(positional[0] + ": not a run of the data pack's closed_loop/index.csv; known runs:" + known);
  }
  ReplayOne(data, *it, config, sets, out.empty() ? fs::path("runs") / "replay_closed_loop" / name : out, quiet);
  return 0;
}

}  // namespace clothmpc::app
