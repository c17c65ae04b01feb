#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/interrupt.h"
#include "clothmpc/runner/closed_loop.h"

namespace clothmpc::runner {
namespace fs = std::filesystem;

namespace {

// Shortest text that reads back to the same double (17 significant digits at most).
std::string Num(double v) {
  char buf[32];
  for (int p = 15; p <= 17; ++p) {
    std::snprintf(buf, sizeof(buf), "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

const char* kCorner[6] = {"xL", "xR", "yL", "yR", "zL", "zR"};

std::string LogCsv(const std::vector<StepLog>& log) {
  std::ostringstream out;
  out << "t_s,step";
  for (const char* prefix : {"ref_", "y_", "cmd_", "u_local_"}) {
    for (const char* c : kCorner) out << "," << prefix << c << "_m";
  }
  for (const char* prefix : {"tcp_des_", "tcp_act_"}) {
    for (const char* c : {"x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"}) out << "," << prefix << c;
  }
  out << ",compute_s,sequence_id,sequence_index,solver_status,iterations,link_error_m,fallback";
  for (const char* prefix : {"vis_", "est_"}) {
    for (const char* c : kCorner) out << "," << prefix << c << "_m";
  }
  out << ",vis_capture_s,vis_outcome,robot_clipped_total,robot_stale\n";
  for (const StepLog& r : log) {
    out << Num(r.t_s) << "," << r.step;
    for (const Vec6* v : {&r.reference, &r.output, &r.command, &r.input_local}) {
      for (int i = 0; i < 6; ++i) out << "," << Num((*v)[i]);
    }
    for (const Vec7* v : {&r.tcp_desired, &r.tcp_actual}) {
      for (int i = 0; i < 7; ++i) out << "," << Num((*v)[i]);
    }
    out << "," << Num(r.compute_s) << "," << r.sequence_id << "," << r.sequence_index << ","
        << r.solver_status << "," << r.iterations << "," << Num(r.link_error_m) << ","
        << (r.fallback ? 1 : 0);
    for (const Vec6* v : {&r.vision, &r.estimate}) {
      for (int i = 0; i < 6; ++i) out << "," << Num((*v)[i]);
    }
    out << "," << Num(r.vision_capture_s) << "," << r.vision_outcome << ","
        << r.robot_clipped_total << "," << (r.robot_stale ? 1 : 0) << "\n";
  }
  return out.str();
}

nlohmann::json KpisJson(const Kpis& k) {
  nlohmann::json j;
  j["kpi1_m"] = k.kpi1_m;
  j["kpi2_s"] = k.kpi2_s;
  j["kpi2_max_s"] = k.kpi2_max_s;
  j["steps"] = k.steps;
  j["solves"] = k.solves;
  j["timeouts"] = k.timeouts;
  j["solver_failures"] = k.solver_failures;
  j["fallback_steps"] = k.fallback_steps;
  j["held_steps"] = k.held_steps;
  j["solver_errors"] = k.solver_errors;
  if (!k.first_solver_error.empty()) j["first_solver_error"] = k.first_solver_error;
  j["invalid_estimates"] = k.invalid_estimates;
  j["workspace_clamped_steps"] = k.workspace_clamped_steps;
  j["solver_abandoned"] = k.solver_abandoned;
  if (k.interrupted_by != 0) {
    // Only an interrupted run says so: a finished run's kpis.json keeps its keys.
    j["interrupted"] = true;
    j["interrupted_by"] = InterruptSignalName(k.interrupted_by);
    j["steps_planned"] = k.steps_planned;
  }
  j["max_link_error_m"] = k.max_link_error_m;
  j["max_step_m"] = k.max_step_m;
  j["feedback_accepted"] = k.feedback_accepted;
  j["feedback_late"] = k.feedback_late;
  j["feedback_far"] = k.feedback_far;
  j["feedback_invalid"] = k.feedback_invalid;
  j["feedback_passed"] = k.feedback_passed;
  j["vision_unusable"] = k.vision_unusable;
  j["robot_clipped"] = k.robot_clipped;
  j["robot_stale_steps"] = k.robot_stale_steps;
  if (!k.vision.empty()) j["vision"] = k.vision;
  nlohmann::json rmse;
  for (int i = 0; i < 6; ++i) rmse[std::string(kCorner[i]) + "_m"] = k.rmse_m[i];
  j["rmse"] = rmse;
  j["wall_time_s"] = k.wall_time_s;
  j["real_time_factor"] = k.real_time_factor;
  return j;
}

}  // namespace

void WriteRun(const fs::path& dir, const Experiment& ex, const RunResult& result) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeError(dir.string() + ": cannot create the run folder: " + ec.message());
  WriteFileAtomically(dir / "config.resolved.json", ex.cfg.doc.value.dump(2) + "\n");
  WriteFileAtomically(dir / "log.csv", LogCsv(result.log));
  nlohmann::json k = KpisJson(result.kpis);
  k["trajectory"] = ex.trajectory.name;
  k["plugins"] = {{"com", ex.com->name()},   {"som", ex.som->name()},
                  {"solver", ex.solver->name()}, {"observer", ex.observer->name()},
                  {"robot", ex.robot->name()},   {"sensor", ex.sensor->name()}};
  // kpis.json last: its presence marks a finished run (sweeps resume on it).
  WriteFileAtomically(dir / "kpis.json", k.dump(2) + "\n");
}

}  // namespace clothmpc::runner
