#include "clothmpc/runner/closed_loop.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <optional>
#include <thread>

#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"

namespace clothmpc::runner {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

clothmpc_grasp ToGrasp(const mesh::CornerPair& c) {
  clothmpc_grasp g{};
  g.struct_size = sizeof(g);
  for (int a = 0; a < 3; ++a) {
    g.left_W[a] = c.left_W[a];
    g.right_W[a] = c.right_W[a];
  }
  return g;
}

clothmpc_pose ToPose(const Eigen::Isometry3d& X) {
  clothmpc_pose p{};
  p.struct_size = sizeof(p);
  const Eigen::Quaterniond q(X.linear());
  for (int a = 0; a < 3; ++a) p.p_W[a] = X.translation()[a];
  p.q_xyzw[0] = q.x();
  p.q_xyzw[1] = q.y();
  p.q_xyzw[2] = q.z();
  p.q_xyzw[3] = q.w();
  return p;
}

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

// What one solve produced.
struct SolveOutcome {
  bool usable = false;
  bool timed_out = false;
  int status = CLOTHMPC_SOLVE_FAILED;
  int iterations = 0;
  double seconds = 0;
  mpc::Sequence sequence;
};

struct StopContext {
  const std::atomic<bool>* abort = nullptr;
  Clock::time_point deadline = Clock::time_point::max();
};

int32_t ShouldStop(void* user) {
  const StopContext& c = *static_cast<const StopContext*>(user);
  return (c.abort != nullptr && c.abort->load()) || Clock::now() >= c.deadline;
}

class Loop {
 public:
  Loop(Experiment& ex, const RunOptions& options) : ex_(ex), options_(options) {
    som_grid_ = {ex.som->n_rows(), ex.som->n_cols()};
    com_grid_ = {ex.com->n_rows(), ex.com->n_cols()};
    const reference::Row& r0 = ex.trajectory.rows[0];
    const mesh::CornerPair lower0 = mesh::Deinterleave(r0);
    // method-notes §1.1: the cloth starts flat and vertical with its lower corners on r_0.
    const Eigen::VectorXd x_som0 =
        mesh::InitialStateFromLowerCorners(som_grid_, lower0.left_W, lower0.right_W);
    ex.som->Reset(x_som0);
    ex.com->Reset(mesh::InitialStateFromLowerCorners(com_grid_, lower0.left_W, lower0.right_W));
    const loader::ModelComponent::Linear lin = ex.com->GetLinear();
    mpc::LinearModel model;
    model.A = lin.A;
    model.B = lin.B;
    model.C = lin.C;
    model.f = lin.f;
    model.ts_s = lin.ts_s > 0 ? lin.ts_s : ex.ts_s;
    model.n_rows = com_grid_.n_rows;
    model.n_cols = com_grid_.n_cols;
    controller_ = std::make_unique<mpc::Controller>(model, ex.problem_options, ex.warm_start,
                                                    ex.parametrisation);
    command_ = UpperCorners(x_som0, som_grid_);
    initial_error_ = LowerCorners(x_som0, som_grid_) - r0;
    tcp_offset_m_ = ex.cfg.doc.value["controller"]["tcp_offset_m"].get<double>();
    time_align_ = ex.cfg.doc.value["controller"]["time_align_sequences"].get<bool>();
    const double timeout = ex.cfg.doc.value["controller"]["timeout_s"].get<double>();
    hard_limit_s_ = timeout > 0 ? timeout : ex.ts_s * ex.problem_options.horizon_steps / 4.0;

    clothmpc_robot_command init = RobotCommand(command_, 0.0);
    ex.robot->Reset(init);
    // The estimate's size: the observer's own (B-SOM), else the sensor's, else the SOM's.
    const clothmpc_observer_info& oi = ex.observer->info();
    const clothmpc_sensor_info& si = ex.sensor->info();
    est_grid_ = oi.n_rows > 0   ? mesh::Grid{oi.n_rows, oi.n_cols}
                : si.n_rows > 0 ? mesh::Grid{si.n_rows, si.n_cols}
                                : som_grid_;
    ex.observer->Reset(mesh::ToGrid(x_som0, som_grid_, est_grid_), est_grid_.n_rows,
                       est_grid_.n_cols, 0.0);
    const int meas_nodes = si.n_rows > 0 ? si.n_rows * si.n_cols : som_grid_.num_nodes();
    meas_pos_.resize(3 * meas_nodes);
    meas_vel_.resize(3 * meas_nodes);
    filt_pos_.resize(3 * meas_nodes);
    filt_vel_.resize(3 * meas_nodes);
    w_.resize(controller_->problem().num_vars());
    lambda_.resize(std::max(1, controller_->problem().num_constraints()));
  }

  RunResult Run() {
    const Clock::time_point t_start = Clock::now();
    const bool wall = ex_.cfg.doc.value["clock"] == "wall";
    if (wall) {
      RunWall();
    } else {
      RunDeterministic();
    }
    result_.kpis.wall_time_s = Seconds(Clock::now() - t_start);
    result_.kpis.real_time_factor =
        result_.kpis.wall_time_s > 0 ? ex_.num_steps * ex_.ts_s / result_.kpis.wall_time_s : 0;
    ComputeTrackingKpis(initial_error_, result_.log, result_.kpis);
    if (options_.progress) std::fprintf(stderr, "\n");
    return std::move(result_);
  }

 private:
  clothmpc_robot_command RobotCommand(const mesh::CornerPair& corners, double t) const {
    clothmpc_robot_command c{};
    c.struct_size = sizeof(c);
    c.X_WT = ToPose(mesh::TcpFromCorners(corners, tcp_offset_m_));
    c.grasp = ToGrasp(corners);
    c.t_s = t;
    return c;
  }

  mpc::PlanRequest MakeRequest(int k) const {
    mpc::PlanRequest req;
    req.step = k;
    req.command_W = command_;
    req.u_prev_local = u_prev_local_;
    req.window_W = reference::Window(ex_.trajectory, k + ex_.lead, controller_->horizon() + 1);
    const Eigen::VectorXd est = ex_.observer->Estimate(est_grid_.state_size());
    req.x_com_W = mesh::ToGrid(est, est_grid_, com_grid_);
    if (options_.record_requests != nullptr) options_.record_requests->push_back(req);
    return req;
  }

  SolveOutcome Solve(mpc::Controller& controller, const mpc::PlanRequest& req, double limit_s,
                     StopContext* stop) {
    SolveOutcome out;
    const Clock::time_point t0 = Clock::now();
    if (stop != nullptr) stop->deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                                                       std::chrono::duration<double>(limit_s));
    const clothmpc_problem problem =
        controller.Prepare(req, limit_s, stop != nullptr ? &ShouldStop : nullptr, stop);
    clothmpc_solution sol{};
    sol.struct_size = sizeof(sol);
    sol.w = w_.data();
    sol.multipliers = problem.num_constraints > 0 ? lambda_.data() : nullptr;
    ex_.solver->Solve(problem, sol);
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

  void Record(const SolveOutcome& s) {
    ++result_.kpis.solves;
    if (s.timed_out) ++result_.kpis.timeouts;
    if (!s.usable && !s.timed_out) ++result_.kpis.solver_failures;
    solve_time_sum_ += s.seconds;
    result_.kpis.kpi2_max_s = std::max(result_.kpis.kpi2_max_s, s.seconds);
    result_.kpis.kpi2_s = solve_time_sum_ / result_.kpis.solves;
  }

  // Plays the current sequence for step k, steps the robot, the plant, the sensor and the
  // observer, and logs (architecture steps 3-9).
  void Advance(int k, bool fresh, const SolveOutcome* finished) {
    const int hp = controller_->horizon();
    mesh::CornerPair next = command_;
    Vec6 u_local = Vec6::Zero();
    StepLog row;
    if (have_sequence_) {
      const int idx = std::min(h_, hp - 1);
      next = sequence_.absolute_W[idx];
      if (h_ < hp) u_local = sequence_.inputs_local[h_];
      row.sequence_id = sequence_.id;
      row.sequence_index = h_;
      ++h_;
    }
    // Safety guard: never command more than max_step_m per local axis in one step, whatever
    // the sequence (late absolute sequences can jump; method-notes §7 item 16).
    const Eigen::Matrix3d R_WL = mesh::LocalFrame(command_);
    const double ub = ex_.problem_options.max_step_m;
    for (Eigen::Vector3d* corner : {&next.left_W, &next.right_W}) {
      const Eigen::Vector3d& from = corner == &next.left_W ? command_.left_W : command_.right_W;
      const Eigen::Vector3d d = R_WL.transpose() * (*corner - from);
      *corner = from + R_WL * d.cwiseMax(-ub).cwiseMin(ub);
    }
    row.fallback = !fresh;
    if (!fresh) ++result_.kpis.fallback_steps;

    const double t_next = (k + 1) * ex_.ts_s;
    const clothmpc_robot_command cmd = RobotCommand(next, k * ex_.ts_s);
    ex_.robot->Command(cmd);
    ex_.robot->Advance(ex_.ts_s);
    const clothmpc_robot_state rs = ex_.robot->State();
    ex_.som->Step(rs.grasp, ex_.ts_s);
    ex_.observer->Predict(cmd.grasp, t_next);
    const Eigen::VectorXd x = ex_.som->State();
    clothmpc_cloth_view view{};
    view.struct_size = sizeof(view);
    view.n_rows = som_grid_.n_rows;
    view.n_cols = som_grid_.n_cols;
    view.state = x.data();
    view.t_s = t_next;
    ex_.sensor->Sense(view, &rs.X_WT);
    while (true) {
      clothmpc_measurement m{};
      m.struct_size = sizeof(m);
      m.positions = meas_pos_.data();
      m.velocities = meas_vel_.data();
      m.capacity_nodes = static_cast<uint32_t>(meas_pos_.size() / 3);
      if (!ex_.sensor->Poll(t_next, m)) break;
      clothmpc_measurement f{};
      f.struct_size = sizeof(f);
      f.positions = filt_pos_.data();
      f.velocities = filt_vel_.data();
      f.capacity_nodes = static_cast<uint32_t>(filt_pos_.size() / 3);
      switch (ex_.observer->Correct(m, t_next, &f)) {
        case CLOTHMPC_FEEDBACK_ACCEPTED: ++result_.kpis.feedback_accepted; break;
        case CLOTHMPC_FEEDBACK_LATE: ++result_.kpis.feedback_late; break;
        case CLOTHMPC_FEEDBACK_FAR: ++result_.kpis.feedback_far; break;
        case CLOTHMPC_FEEDBACK_PASSED: ++result_.kpis.feedback_passed; break;
        default: ++result_.kpis.feedback_invalid; break;
      }
    }

    row.t_s = t_next;
    row.step = k;
    row.reference = ex_.trajectory.rows[std::min(k + 1, ex_.trajectory.size() - 1)];
    row.output = LowerCorners(x, som_grid_);
    row.command = mesh::Interleave(next);
    row.input_local = u_local;
    row.tcp_desired = PoseVec(cmd.X_WT);
    row.tcp_actual = PoseVec(rs.X_WT);
    if (finished != nullptr) {
      row.compute_s = finished->seconds;
      row.solver_status = finished->status;
      row.iterations = finished->iterations;
    }
    row.link_error_m =
        std::abs((next.right_W - next.left_W).norm() - ex_.problem_options.link_length_m);
    result_.kpis.max_link_error_m = std::max(result_.kpis.max_link_error_m, row.link_error_m);
    result_.kpis.max_step_m =
        std::max(result_.kpis.max_step_m,
                 (R_WL.transpose() * (next.left_W - command_.left_W)).cwiseAbs().maxCoeff());
    result_.kpis.max_step_m =
        std::max(result_.kpis.max_step_m,
                 (R_WL.transpose() * (next.right_W - command_.right_W)).cwiseAbs().maxCoeff());
    result_.log.push_back(row);
    command_ = next;
    u_prev_local_ = u_local;
    Progress(k);
  }

  void Progress(int k) {
    if (!options_.progress) return;
    const int total = ex_.num_steps;
    if (k + 1 != total && (k % std::max(1, total / 100)) != 0) return;
    const double elapsed = Seconds(Clock::now() - started_);
    const double eta = k > 0 ? elapsed / (k + 1) * (total - k - 1) : 0;
    std::fprintf(stderr, "\r  step %d/%d (%3.0f%%)  solve %.2f ms mean  ETA %.0f s   ", k + 1,
                 total, 100.0 * (k + 1) / total, 1e3 * result_.kpis.kpi2_s, eta);
    std::fflush(stderr);
  }

  void RunDeterministic() {
    started_ = Clock::now();
    result_.kpis.steps = ex_.num_steps;
    for (int k = 0; k < ex_.num_steps; ++k) {
      const mpc::PlanRequest req = MakeRequest(k);
      const SolveOutcome s = Solve(*controller_, req, 0.0, nullptr);
      Record(s);
      if (s.usable) {
        sequence_ = s.sequence;
        have_sequence_ = true;
        h_ = 0;
      }
      Advance(k, s.usable, &s);
    }
  }

  // The paper's real-time scheme (Sec. III-C, method-notes §2.3): the optimiser runs on its
  // own thread and publishes whole sequences; the loop outputs one input every Ts from the
  // newest one, plays it on while solves are late (up to Hp steps, then holds), and drops any
  // solve that reaches the hard limit Ts Hp / 4.
  void RunWall() {
    std::mutex mu;
    std::condition_variable cv;
    std::optional<mpc::PlanRequest> pending;
    std::optional<SolveOutcome> newest;
    std::vector<SolveOutcome> finished;  // for Record() on the loop thread
    std::atomic<bool> stop{false};
    std::exception_ptr failure;
    StopContext stop_ctx;
    stop_ctx.abort = &stop;

    std::thread optimiser([&] {
      try {
        while (true) {
          mpc::PlanRequest req;
          {
            std::unique_lock<std::mutex> lock(mu);
            cv.wait(lock, [&] { return stop.load() || pending.has_value(); });
            if (stop.load()) return;
            req = std::move(*pending);
            pending.reset();
          }
          SolveOutcome s = Solve(*controller_, req, hard_limit_s_, &stop_ctx);
          std::lock_guard<std::mutex> lock(mu);
          finished.push_back(s);
          if (s.usable) newest = std::move(s);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        failure = std::current_exception();
      }
    });

    started_ = Clock::now();
    result_.kpis.steps = ex_.num_steps;
    try {
      for (int k = 0; k < ex_.num_steps; ++k) {
        std::this_thread::sleep_until(
            started_ + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(k * ex_.ts_s)));
        bool fresh = false;
        std::optional<SolveOutcome> last_finished;
        {
          std::lock_guard<std::mutex> lock(mu);
          if (failure) std::rethrow_exception(failure);
          for (const SolveOutcome& s : finished) Record(s);
          if (!finished.empty()) last_finished = finished.back();
          finished.clear();
          if (newest) {
            sequence_ = std::move(newest->sequence);
            newest.reset();
            have_sequence_ = true;
            fresh = true;
            h_ = time_align_ ? std::max(0, k - sequence_.made_at_step) : 0;
          }
          pending = MakeRequest(k);  // the latest request replaces an untaken one
        }
        cv.notify_one();
        Advance(k, fresh, last_finished ? &*last_finished : nullptr);
      }
    } catch (...) {
      stop = true;
      cv.notify_all();
      optimiser.join();
      throw;
    }
    stop = true;
    cv.notify_all();
    optimiser.join();
    for (const SolveOutcome& s : finished) Record(s);
  }

  Experiment& ex_;
  RunOptions options_;
  mesh::Grid som_grid_, com_grid_, est_grid_;
  std::unique_ptr<mpc::Controller> controller_;
  mesh::CornerPair command_;
  Vec6 u_prev_local_ = Vec6::Zero();
  mpc::Sequence sequence_;
  bool have_sequence_ = false;
  int h_ = 0;
  bool time_align_ = false;
  double tcp_offset_m_ = 0.09;
  double hard_limit_s_ = 0;
  double solve_time_sum_ = 0;
  Eigen::VectorXd w_, lambda_;
  std::vector<double> meas_pos_, meas_vel_, filt_pos_, filt_vel_;
  Clock::time_point started_;
  Vec6 initial_error_ = Vec6::Zero();
  RunResult result_;
};

}  // namespace

void ComputeTrackingKpis(const Vec6& initial_error, const std::vector<StepLog>& log, Kpis& kpis) {
  Vec6 sq = initial_error.cwiseAbs2();
  for (const StepLog& r : log) sq += (r.output - r.reference).cwiseAbs2();
  const Vec6 e = (sq / static_cast<double>(log.size() + 1)).cwiseSqrt();
  for (int i = 0; i < 6; ++i) kpis.rmse_m[i] = e[i];
  // eq. (KPI1): e = RMSE(y - r), split per corner (interleaved: L = 0, 2, 4; R = 1, 3, 5).
  const double eL = Eigen::Vector3d(e[0], e[2], e[4]).norm();
  const double eR = Eigen::Vector3d(e[1], e[3], e[5]).norm();
  kpis.kpi1_m = 0.5 * (eL + eR);
}

RunResult RunClosedLoop(Experiment& ex, const RunOptions& options) {
  Loop loop(ex, options);
  return loop.Run();
}

}  // namespace clothmpc::runner
