#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/host_step.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/runner/command_guard.h"
#include "clothmpc/runner/feedback.h"
#include "clothmpc/runner/kpi_accumulator.h"
#include "clothmpc/runner/plant.h"
#include "clothmpc/runner/sequence_player.h"
#include "scheduler.h"

namespace clothmpc::runner {
namespace {

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

Vec7 PoseVec(const clothmpc_pose& p) {
  Vec7 v;
  v << p.p_W[0], p.p_W[1], p.p_W[2], p.q_xyzw[0], p.q_xyzw[1], p.q_xyzw[2], p.q_xyzw[3];
  return v;
}

mesh::CornerPair UpperCorners(const Eigen::VectorXd& x, const mesh::Grid& g) {
  const int n = g.num_nodes();
  return {mesh::NodePosition(x, n, g.upper_left()), mesh::NodePosition(x, n, g.upper_right())};
}

Vec6 LowerCorners(const Eigen::VectorXd& x, const mesh::Grid& g) {
  const int n = g.num_nodes();
  return mesh::Interleave({mesh::NodePosition(x, n, g.lower_left()),
                           mesh::NodePosition(x, n, g.lower_right())});
}

bool Usable(int status) {
  return status == CLOTHMPC_SOLVE_OPTIMAL || status == CLOTHMPC_SOLVE_ACCEPTABLE;
}

int32_t ShouldStop(void* user) {
  const StopContext& c = *static_cast<const StopContext*>(user);
  return (c.abort != nullptr && c.abort->load()) || Clock::now() >= c.deadline;
}

class Loop final : public ControlSteps {
 public:
  Loop(Experiment& ex, const RunOptions& options)
      : ex_(ex), options_(options), plant_(ex), player_(0) {
    const ControllerSpec& controller = ex.spec.controller;
    tcp_offset_m_ = controller.tcp_offset_m;
    time_align_ = controller.time_align_sequences;
    const mesh::Grid& som_grid = plant_.grid();
    com_grid_ = {ex.com->n_rows(), ex.com->n_cols()};
    const reference::Row& r0 = ex.trajectory.rows[0];
    const mesh::CornerPair lower0 = mesh::Deinterleave(r0);
    // The cloth starts flat and vertical with its lower corners on r_0 (the plant and the COM).
    const clothmpc_robot_command init = plant_.Reset(tcp_offset_m_);
    const Eigen::VectorXd& x_som0 = plant_.initial_cloth();
    ex.com->Reset(mesh::InitialStateFromLowerCorners(com_grid_, lower0.left_W, lower0.right_W));
    const loader::ModelComponent::Linear lin = ex.com->GetLinear();
    mpc::LinearModel model;
    model.A = lin.A;
    model.B = lin.B;
    model.C = lin.C;
    model.f = lin.f;
    model.ts_s = CheckedStep(ex.ts_s, lin.ts_s, "/com: " + ex.com->name());
    model.n_rows = com_grid_.n_rows;
    model.n_cols = com_grid_.n_cols;
    controller_ = std::make_unique<mpc::Controller>(model, ex.problem_options, ex.warm_start,
                                                    ex.parametrisation);
    player_ = SequencePlayer(controller_->horizon());
    command_ = UpperCorners(x_som0, som_grid);
    initial_error_ = LowerCorners(x_som0, som_grid) - r0;
    hard_limit_s_ = ex.HardLimitS();
    box_ = ReadWorkspace(controller.workspace, ex.cfg.doc, command_);

    feedback_ = std::make_unique<Feedback>(ex, x_som0, som_grid, init, tcp_offset_m_, options.tap);
    kpis_.kpis().vision = feedback_->vision_info();
    w_.resize(controller_->problem().num_vars());
    lambda_.resize(std::max(1, controller_->problem().num_constraints()));
  }

  RunResult Run() {
    const Clock::time_point t_start = Clock::now();
    started_ = t_start;
    // The optimiser thread of the wall clock refers to this loop, not to the scheduler.
    Scheduler(ex_.num_steps, ex_.ts_s, ex_.spec.wall_clock, time_align_, hard_limit_s_, ex_.spec.controller.solve_time_s)
        .Run(*this, kpis_.kpis());
    Kpis& kpis = kpis_.kpis();
    kpis.wall_time_s = Seconds(Clock::now() - t_start);
    kpis.real_time_factor = kpis.wall_time_s > 0 ? kpis.steps * ex_.ts_s / kpis.wall_time_s : 0;
    result_.kpis = std::move(kpis);
    ComputeTrackingKpis(initial_error_, result_.log, result_.kpis);
    if (options_.progress) std::fprintf(stderr, "\n");
    return std::move(result_);
  }

  // The control step, as the scheduler calls it: reference and estimate (Request), controller
  // (Solve, Finished), then robot -> SOM -> sensor -> observer -> log (Step).
  mpc::PlanRequest Request(int k) override { return MakeRequest(k); }
  SolveOutcome Solve(const mpc::PlanRequest& request, double limit_s, StopContext* stop) override {
    return Solve(*controller_, request, limit_s, stop);
  }
  void Finished(const SolveOutcome& s) override { kpis_.AddSolve(Record(s)); }
  void Step(int k, mpc::Sequence* fresh, bool time_align, const SolveOutcome* finished) override {
    if (fresh != nullptr) player_.Adopt(std::move(*fresh), k, time_align);
    Advance(k, fresh != nullptr, finished);
  }

 private:
  mpc::PlanRequest MakeRequest(int k) const {
    mpc::PlanRequest req;
    req.step = k;
    req.command_W = command_;
    req.u_prev_local = u_prev_local_;
    req.window_W = reference::Window(ex_.trajectory, k + ex_.lead, controller_->horizon() + 1);
    req.x_com_W = mesh::ToGrid(feedback_->Estimate(), feedback_->grid(), com_grid_);
    SetUpperCornersToCommand(req.x_com_W, com_grid_, command_, feedback_->estimator());
    if (options_.record_requests != nullptr) options_.record_requests->push_back(req);
    return req;
  }

  SolveOutcome Solve(mpc::Controller& controller, const mpc::PlanRequest& req, double limit_s,
                     StopContext* stop) {
    SolveOutcome out;
    if (!req.x_com_W.allFinite()) {
      // A NaN plant or observer: no solver can plan from it (some would still report success).
      out.invalid_estimate = true;
      controller.ResetWarmStart();
      return out;
    }
    const Clock::time_point t0 = Clock::now();
    if (stop != nullptr) stop->deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                                                       std::chrono::duration<double>(limit_s));
    const clothmpc_problem problem =
        controller.Prepare(req, limit_s, stop != nullptr ? &ShouldStop : nullptr, stop);
    clothmpc_solution sol{};
    sol.struct_size = sizeof(sol);
    sol.w = w_.data();
    sol.multipliers = problem.num_constraints > 0 ? lambda_.data() : nullptr;
    try {
      ex_.solver->Solve(problem, sol);
    } catch (const std::exception& e) {
      // A solver that raises is a failed solve, not a failed run: the loop falls back to the
      // last good sequence and then holds, as for any other unusable solve.
      sol.status = CLOTHMPC_SOLVE_FAILED;
      out.error = e.what();
    }
    out.status = sol.status;
    out.iterations = sol.iterations;
    bool finite = true;
    for (int i = 0; i < problem.num_vars; ++i) finite = finite && std::isfinite(w_[i]);
    out.seconds = Seconds(Clock::now() - t0);
    out.timed_out = limit_s > 0 && out.seconds >= limit_s;
    out.usable = Usable(out.status) && finite && !out.timed_out;
    if (out.usable) {
      out.sequence = controller.Accept(w_.data());
    } else {
      controller.ResetWarmStart();
    }
    return out;
  }

  static SolveRecord Record(const SolveOutcome& s) {
    SolveRecord r;
    r.usable = s.usable;
    r.timed_out = s.timed_out;
    r.invalid_estimate = s.invalid_estimate;
    r.error = s.error;
    r.seconds = s.seconds;
    return r;
  }

  // One control step k after the controller (docs/architecture.md, steps 3-8): the element
  // of the current sequence through the guard, robot -> SOM -> sensor (the plant), observer,
  // log.
  void Advance(int k, bool fresh, const SolveOutcome* finished) {
    StepLog row;
    const PlayedStep play = player_.Next(command_, kpis_.kpis().solves > 0);
    const GuardedCommand guarded = GuardCommand(command_, play.corners, ex_.problem_options.max_step_m, box_);
    const mesh::CornerPair& next = guarded.corners;
    kpis_.AddStep(play.held, !fresh, guarded.workspace_clamped);
    row.sequence_id = play.sequence_id;
    row.sequence_index = play.index;
    row.fallback = !fresh;

    const double t_next = (k + 1) * ex_.ts_s;
    const clothmpc_robot_command cmd = CommandFromCorners(next, k * ex_.ts_s, tcp_offset_m_);
    if (options_.tap != nullptr) options_.tap->Command(cmd);
    const clothmpc_robot_state rs = plant_.Step(cmd, k);
    if (options_.tap != nullptr) options_.tap->RobotState(t_next, rs);
    feedback_->Predict(cmd.grasp, t_next);
    row.vision_outcome = feedback_->Correct(plant_, t_next, kpis_);

    row.vision = feedback_->last_vision();
    row.vision_capture_s = feedback_->last_vision_capture_s();
    const Eigen::VectorXd estimate = feedback_->Estimate();
    row.estimate = LowerCorners(estimate, feedback_->grid());
    if (options_.tap != nullptr) options_.tap->Cloth(k, t_next, plant_.cloth(), plant_.grid(), estimate, feedback_->grid());
    row.robot_clipped_total = rs.clipped_total;
    kpis_.kpis().robot_clipped = rs.clipped_total;
    row.robot_stale = rs.stale != 0;
    if (row.robot_stale) ++kpis_.kpis().robot_stale_steps;
    row.t_s = t_next;
    row.step = k;
    row.reference = ex_.trajectory.rows[std::min(k + 1, ex_.trajectory.size() - 1)];
    row.output = LowerCorners(plant_.cloth(), plant_.grid());
    row.command = mesh::Interleave(next);
    row.input_local = play.input_local;
    row.tcp_desired = PoseVec(cmd.X_WT);
    row.tcp_actual = PoseVec(rs.X_WT);
    if (finished != nullptr) {
      row.compute_s = finished->seconds;
      row.solver_status = finished->status;
      row.iterations = finished->iterations;
    }
    row.link_error_m = kpis_.AddMotion(command_, next, ex_.problem_options.link_length_m);
    result_.log.push_back(row);
    command_ = next;
    u_prev_local_ = play.input_local;
    Progress(k);
  }

  void Progress(int k) {
    if (!options_.progress) return;
    const int total = ex_.num_steps;
    if (k + 1 != total && (k % std::max(1, total / 100)) != 0) return;
    const double elapsed = Seconds(Clock::now() - started_);
    const double eta = k > 0 ? elapsed / (k + 1) * (total - k - 1) : 0;
    std::fprintf(stderr, "\r  step %d/%d (%3.0f%%)  solve %.2f ms mean  ETA %.0f s   ", k + 1,
                 total, 100.0 * (k + 1) / total, 1e3 * kpis_.kpis().kpi2_s, eta);
    std::fflush(stderr);
  }

  // The stop request of options_.interrupt, looked at before step k: the robot holds where it
  // is (its actual pose commanded: robot/wam_ros publishes it, the simulated WAM's servos stop
  // there) and the run ends with the k steps done.
  bool Interrupted(int k) override {
    const int signal = options_.interrupt != nullptr ? options_.interrupt() : 0;
    if (signal == 0) return false;
    kpis_.kpis().interrupted_by = signal;
    kpis_.kpis().steps = k;
    const clothmpc_robot_state rs = ex_.robot->State();
    clothmpc_robot_command hold{};
    hold.struct_size = sizeof(hold);
    hold.X_WT = rs.X_WT;
    hold.grasp = rs.grasp;
    hold.t_s = k * ex_.ts_s;
    ex_.robot->Command(hold);
    if (options_.tap != nullptr) options_.tap->Command(hold);
    return true;
  }

  Experiment& ex_;
  RunOptions options_;
  Plant plant_;
  mesh::Grid com_grid_;
  std::unique_ptr<Feedback> feedback_;
  std::unique_ptr<mpc::Controller> controller_;
  SequencePlayer player_;
  KpiAccumulator kpis_;
  Workspace box_;
  mesh::CornerPair command_;
  Vec6 u_prev_local_ = Vec6::Zero();
  bool time_align_ = false;
  double tcp_offset_m_ = 0.09;
  double hard_limit_s_ = 0;
  Eigen::VectorXd w_, lambda_;
  Clock::time_point started_;
  Vec6 initial_error_ = Vec6::Zero();
  RunResult result_;
};

}  // namespace

RunResult RunClosedLoop(Experiment& ex, const RunOptions& options) {
  auto loop = std::make_unique<Loop>(ex, options);
  RunResult result = loop->Run();
  // An abandoned optimiser thread may still use the loop: keep it (see Kpis::solver_abandoned).
  if (result.kpis.solver_abandoned) loop.release();
  return result;
}

}  // namespace clothmpc::runner
