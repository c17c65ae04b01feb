#include "clothmpc/runner/closed_loop_replay.h"
#include "clothmpc/runner/host_step.h"

#include <chrono>
#include <cmath>
#include <optional>
#include <utility>

#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/command_guard.h"
#include "clothmpc/runner/modelled_optimiser.h"
#include "clothmpc/runner/sequence_player.h"
#include "clothmpc/runner/plant.h"
#include "clothmpc/mpc/controller.h"

namespace clothmpc::runner {
namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Clock = std::chrono::steady_clock;

Vec6 LowerCornersOf(const Eigen::VectorXd& x, const mesh::Grid& g) {
  const int n = g.num_nodes();
  return mesh::Interleave({mesh::NodePosition(x, n, g.lower_left()), mesh::NodePosition(x, n, g.lower_right())});
}

// The grids of the replay: the COM's, the estimate's (the observer's, else the recording's) and
// the vision's.
struct ReplayGrids {
  mesh::Grid com, est, vis;
};

// The measurement buffers, kept across samples.
struct VisionBuffers {
  Eigen::VectorXd pos, vel, fpos, fvel;
};

// The running sums of the result's RMS values.
struct ReplaySums {
  double err2 = 0, rot2 = 0, est2 = 0, solve_sum = 0;
  int solves = 0;
};

// One recorded vision sample to the observer at t (docs/method.md §2.4: the B-SOM brings it
// forward over its delay, gates it and blends it with W_V); counts its outcome.
void CorrectWith(Experiment& ex, const RecordedVision& v, double t, const ReplayGrids& g, VisionBuffers& b, ReplaySums& sums,
                 Vec6& last_vision, ClosedLoopReplayResult& out, ReplayStep& row) {
  const mesh::Grid& vis_grid = g.vis;
  const mesh::Grid& est_grid = g.est;
  Eigen::VectorXd &pos = b.pos, &vel = b.vel, &fpos = b.fpos, &fvel = b.fvel;
  double& est2 = sums.est2;
  pos = v.positions, vel = v.velocities;
  fpos.resize(pos.size()), fvel.resize(vel.size());
  clothmpc_measurement m{};
  m.struct_size = sizeof(m);
  m.capture_time_s = v.capture_s;
  m.delivery_time_s = v.delivery_s;
  m.n_rows = vis_grid.n_rows;
  m.n_cols = vis_grid.n_cols;
  m.frame = CLOTHMPC_FRAME_WORLD;
  m.has_velocity = 1;
  m.positions = pos.data();
  m.velocities = vel.data();
  m.capacity_nodes = static_cast<uint32_t>(vis_grid.num_nodes());
  clothmpc_measurement f{};
  f.struct_size = sizeof(f);
  f.positions = fpos.data();
  f.velocities = fvel.data();
  f.capacity_nodes = m.capacity_nodes;
  Eigen::VectorXd xv(6 * vis_grid.num_nodes());
  xv << v.positions, v.velocities;
  const Vec6 seen = LowerCornersOf(xv, vis_grid);
  const Vec6 predicted = LowerCornersOf(ex.observer->Estimate(est_grid.state_size()), est_grid);
  est2 += (predicted - seen).squaredNorm() / 2.0;
  ++out.vision_samples;
  last_vision = seen;
  row.feedback_outcome = ex.observer->Correct(m, t, &f);
  switch (row.feedback_outcome) {
    case CLOTHMPC_FEEDBACK_ACCEPTED: ++out.accepted; break;
    case CLOTHMPC_FEEDBACK_LATE: ++out.late; break;
    case CLOTHMPC_FEEDBACK_FAR: ++out.far; break;
    default: ++out.invalid; break;
  }
}

// The command lag that best explains the recorded commands (the node's latency): the lowest
// position RMSE of ours against the recorded ones shifted by up to 2 s.
void BestLag(ClosedLoopReplayResult& out, int steps, double ts) {
  out.tcp_position_rmse_at_best_lag_m = out.tcp_position_rmse_m;
  const int max_lag = std::min(steps / 2, static_cast<int>(std::lround(2.0 / ts)));
  for (int lag = 1; lag <= max_lag; ++lag) {
    double e2 = 0;
    for (int k = 0; k + lag < steps; ++k) {
      e2 += (out.steps[static_cast<size_t>(k)].ours_p - out.steps[static_cast<size_t>(k + lag)].recorded_p).squaredNorm();
    }
    const double rmse = std::sqrt(e2 / (steps - lag));
    if (rmse < out.tcp_position_rmse_at_best_lag_m) {
      out.tcp_position_rmse_at_best_lag_m = rmse;
      out.best_lag_steps = lag;
    }
  }
}

// The COM as the MPC's linear model, at the host's step.
mpc::LinearModel ComModel(Experiment& ex, const mesh::Grid& com_grid, double ts) {
  const loader::ModelComponent::Linear lin = ex.com->GetLinear();
  mpc::LinearModel model;
  model.A = lin.A;
  model.B = lin.B;
  model.C = lin.C;
  model.f = lin.f;
  model.ts_s = CheckedStep(ts, lin.ts_s, "/com: " + ex.com->name());
  model.n_rows = com_grid.n_rows;
  model.n_cols = com_grid.n_cols;
  return model;
}

}  // namespace

ClosedLoopReplayResult ReplayClosedLoop(Experiment& ex, const ClosedLoopRecording& rec) {
  if (rec.commands.empty()) throw InputError("closed-loop replay: the recording has no commands (u_tcp.csv)");
  const mesh::Grid com_grid{ex.com->n_rows(), ex.com->n_cols()};
  const clothmpc_observer_info& oi = ex.observer->info();
  const mesh::Grid est_grid = oi.n_rows > 0 ? mesh::Grid{oi.n_rows, oi.n_cols} : mesh::Grid{rec.n_rows, rec.n_cols};
  const mesh::Grid vis_grid{rec.n_rows, rec.n_cols};
  const ReplayGrids grids{com_grid, est_grid, vis_grid};
  const double ts = ex.ts_s;
  const double tcp_offset = ex.spec.controller.tcp_offset_m;

  // The start: the robot's first recorded command (the authors' node starts from the pose
  // the arm holds), the cloth hanging flat and vertical from it (docs/method.md §1.1).
  mesh::CornerPair command = mesh::CornersFromTcp(rec.commands.front().X_WT, ex.cloth_width_m, tcp_offset);
  const Eigen::Vector3d down(0, 0, ex.cloth_width_m);
  const Eigen::VectorXd x0 = mesh::InitialStateFromLowerCorners(est_grid, command.left_W - down, command.right_W - down);
  ex.com->Reset(mesh::ToGrid(x0, est_grid, com_grid));
  ex.observer->Reset(x0, est_grid.n_rows, est_grid.n_cols, 0.0);
  const mpc::LinearModel model = ComModel(ex, com_grid, ts);
  mpc::Controller controller(model, ex.problem_options, ex.warm_start, ex.parametrisation);
  Eigen::VectorXd w(controller.problem().num_vars());
  Eigen::VectorXd lambda(std::max(1, controller.problem().num_constraints()));

  ClosedLoopReplayResult out;
  Vec6 u_prev_local = Vec6::Zero();
  Vec6 last_vision = LowerCornersOf(x0, est_grid);
  VisionBuffers buffers;
  ReplaySums sums;
  // Samples delivered before the first command: only the newest one is used (the node's
  // callback keeps the latest state).
  size_t next = 0;
  while (next + 1 < rec.vision.size() && rec.vision[next + 1].delivery_s <= 0) ++next;
  const int steps = static_cast<int>(rec.commands.size());
  // The authors' optimiser node: its solves take /controller/solve_time_s on the robot's
  // computer (0: each is played at its own step), over the hard limit they are dropped.
  ModelledOptimiser<mpc::Sequence> optimiser(ex.spec.controller.solve_time_s, ts, ex.HardLimitS());
  SequencePlayer player(controller.horizon());
  for (int k = 0; k < steps; ++k) {
    const double t = k * ts;
    ReplayStep row;
    row.t_s = t;
    // 1. Vision delivered by now, oldest first (docs/method.md §2.4: the B-SOM brings each
    //    sample forward over its delay, gates it and blends it with W_V).
    for (; next < rec.vision.size() && rec.vision[next].delivery_s <= t; ++next) {
      CorrectWith(ex, rec.vision[next], t, grids, buffers, sums, last_vision, out, row);
    }
    // 2. A sequence the optimiser has finished by now plays from its first element (the
    //    authors' node; with no modelled solve time, the one planned at this step, below).
    auto adopt_arrived = [&] {
      if (std::optional<mpc::Sequence> s = optimiser.Arrived(k)) player.Adopt(std::move(*s), k, /*time_align=*/false);
    };
    adopt_arrived();
    // 3. Plan from the estimate (the C++ node's alignment: window rows k..k+Hp) when the
    //    optimiser is free.
    if (optimiser.Free(k)) {
      mpc::PlanRequest req;
      req.step = k;
      req.command_W = command;
      req.u_prev_local = u_prev_local;
      req.window_W = reference::Window(ex.trajectory, k + ex.lead, controller.horizon() + 1);
      req.x_com_W = mesh::ToGrid(ex.observer->Estimate(est_grid.state_size()), est_grid, com_grid);
      SetUpperCornersToCommand(req.x_com_W, com_grid, command, oi.role == CLOTHMPC_OBSERVER_ESTIMATOR);
      const Clock::time_point t0 = Clock::now();
      const clothmpc_problem problem = controller.Prepare(req, 0.0, nullptr, nullptr);
      clothmpc_solution sol{};
      sol.struct_size = sizeof(sol);
      sol.w = w.data();
      sol.multipliers = problem.num_constraints > 0 ? lambda.data() : nullptr;
      ex.solver->Solve(problem, sol);
      row.compute_s = std::chrono::duration<double>(Clock::now() - t0).count();
      sums.solve_sum += row.compute_s;
      ++sums.solves;
      bool finite = true;
      for (int i = 0; i < problem.num_vars; ++i) finite = finite && std::isfinite(w[i]);
      row.solved = finite && (sol.status == CLOTHMPC_SOLVE_OPTIMAL || sol.status == CLOTHMPC_SOLVE_ACCEPTABLE);
      const bool kept = optimiser.Take(k);
      if (!row.solved) {
        ++out.solver_failures;  // nothing is published: the node plays on what it has
        controller.ResetWarmStart();
      } else if (kept) {
        optimiser.Hold(controller.Accept(w.data()));
      } else {
        controller.Accept(w.data());  // the warm start, as the node's optimiser keeps it
        ++out.dropped_solves;
      }
      adopt_arrived();
    }
    const PlayedStep played = player.Next(command, sums.solves > 0);
    const mesh::CornerPair cmd = played.corners;
    const Vec6 u_local = played.input_local;
    // 4. The command as the TCP pose the node published, beside the recorded one.
    const Eigen::Isometry3d X = mesh::TcpFromCorners(cmd, tcp_offset);
    const Eigen::Isometry3d& R = rec.commands[static_cast<size_t>(k)].X_WT;
    row.ours_p = X.translation();
    row.recorded_p = R.translation();
    row.orientation_error_rad = Eigen::AngleAxisd(X.linear().transpose() * R.linear()).angle();
    sums.err2 += (row.ours_p - row.recorded_p).squaredNorm();
    sums.rot2 += row.orientation_error_rad * row.orientation_error_rad;
    out.tcp_position_max_m = std::max(out.tcp_position_max_m, (row.ours_p - row.recorded_p).norm());
    out.max_link_error_m = std::max(out.max_link_error_m,
                                    std::abs((cmd.right_W - cmd.left_W).norm() - ex.problem_options.link_length_m));
    // 5. The B-SOM advances with the command it was given (u_bef -> u_abs, §2.3 step 5).
    ex.observer->Predict(ToSdkGrasp(cmd), t + ts);
    row.estimate_lower = LowerCornersOf(ex.observer->Estimate(est_grid.state_size()), est_grid);
    row.vision_lower = last_vision;
    row.reference = ex.trajectory.rows[std::min<size_t>(static_cast<size_t>(k), ex.trajectory.rows.size() - 1)];
    out.steps.push_back(row);
    command = cmd;
    u_prev_local = u_local;
  }
  out.tcp_position_rmse_m = std::sqrt(sums.err2 / steps);
  BestLag(out, steps, ts);
  out.tcp_orientation_rmse_deg = std::sqrt(sums.rot2 / steps) * 180.0 / M_PI;
  out.estimate_vs_vision_rmse_m = out.vision_samples > 0 ? std::sqrt(sums.est2 / out.vision_samples) : NAN;
  out.kpi2_s = sums.solves > 0 ? sums.solve_sum / sums.solves : 0;
  return out;
}

}  // namespace clothmpc::runner
