#include "clothmpc/runner/closed_loop.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/config/schema.h"
#include "clothmpc/vision/vision.h"

namespace clothmpc::runner {
namespace {

using Clock = std::chrono::steady_clock;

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

// What one solve produced.
struct SolveOutcome {
  bool usable = false;
  bool timed_out = false;
  int status = CLOTHMPC_SOLVE_FAILED;
  int iterations = 0;
  double seconds = 0;
  std::string error;  ///< the solver plug-in's error message (the call failed)
  bool invalid_estimate = false;  ///< not solved: the state estimate was not finite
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

Eigen::Isometry3d PoseOf(const clothmpc_pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(p.q_xyzw[3], p.q_xyzw[0], p.q_xyzw[1], p.q_xyzw[2])
                   .normalized()
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.p_W[0], p.p_W[1], p.p_W[2]);
  return X;
}

nlohmann::json MatrixRows(const Eigen::Matrix4d& T) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({T(i, 0), T(i, 1), T(i, 2), T(i, 3)});
  return rows;
}

// The wind of /disturbances/wind: pressure drag on each node's share of the cloth, along the
// local normal, F_i = ½ ρ C_d a_i (w·n)|w·n| n, with a_i = area / N and n from central
// differences of the current mesh (the cloth's own velocity is neglected: a steady wind much
// faster than the cloth).
struct Wind {
  bool enabled = false;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  double t_start_s = 0, t_end_s = 0, pressure_factor = 0;  // ½ ρ C_d

  bool ActiveAt(double t) const { return enabled && t >= t_start_s && t < t_end_s; }

  Eigen::VectorXd Force(const Eigen::VectorXd& x, const mesh::Grid& g, double area_m2) const {
    const int n = g.num_nodes();
    Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * n);
    const double a_i = area_m2 / n;
    for (int r = 0; r < g.n_rows; ++r) {
      for (int c = 0; c < g.n_cols; ++c) {
        const int k = r * g.n_cols + c;
        auto node = [&](int rr, int cc) { return mesh::NodePosition(x, n, rr * g.n_cols + cc); };
        const Eigen::Vector3d tc = node(r, std::min(c + 1, g.n_cols - 1)) - node(r, std::max(c - 1, 0));
        const Eigen::Vector3d tr = node(std::min(r + 1, g.n_rows - 1), c) - node(std::max(r - 1, 0), c);
        const Eigen::Vector3d nn = tc.cross(tr);
        if (!(nn.norm() > 1e-12)) continue;
        const Eigen::Vector3d nrm = nn.normalized();
        const double wn = velocity.dot(nrm);
        const Eigen::Vector3d F = pressure_factor * a_i * wn * std::abs(wn) * nrm;
        for (int a = 0; a < 3; ++a) f[a * n + k] = F[a];
      }
    }
    return f;
  }
};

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
    ReadWorkspace();

    clothmpc_robot_command init = RobotCommand(command_, 0.0);
    ex.robot->Reset(init);
    // The estimate's size: the observer's own (B-SOM), else the sensor's, else the SOM's.
    const clothmpc_observer_info& oi = ex.observer->info();
    const clothmpc_sensor_info& si = ex.sensor->info();
    est_grid_ = oi.n_rows > 0   ? mesh::Grid{oi.n_rows, oi.n_cols}
                : si.n_rows > 0 ? mesh::Grid{si.n_rows, si.n_cols}
                                : som_grid_;
    observer_is_estimator_ = oi.role == CLOTHMPC_OBSERVER_ESTIMATOR;
    const nlohmann::json& dist = ex.cfg.doc.value["disturbances"];
    Eigen::VectorXd est0 = mesh::ToGrid(x_som0, som_grid_, est_grid_);
    const int ne = est_grid_.num_nodes();
    for (int a = 0; a < 3; ++a) {
      est0.segment(a * ne, ne).array() += dist["observer_offset_m"][a].get<double>();
    }
    ex.observer->Reset(est0, est_grid_.n_rows, est_grid_.n_cols, 0.0);
    const int meas_nodes = si.n_rows > 0 ? si.n_rows * si.n_cols : som_grid_.num_nodes();
    meas_pos_.resize(3 * meas_nodes);
    meas_vel_.resize(3 * meas_nodes);
    filt_pos_.resize(3 * meas_nodes);
    filt_vel_.resize(3 * meas_nodes);
    world_pos_.resize(3 * meas_nodes);
    world_vel_.resize(3 * meas_nodes);
    const nlohmann::json& w = dist["wind"];
    wind_.velocity = {w["velocity_m_per_s"][0].get<double>(), w["velocity_m_per_s"][1].get<double>(),
                      w["velocity_m_per_s"][2].get<double>()};
    wind_.enabled = wind_.velocity.norm() > 0;
    wind_.t_start_s = w["t_start_s"].get<double>();
    wind_.t_end_s = w["t_end_s"].get<double>();
    wind_.pressure_factor =
        0.5 * w["air_density_kg_per_m3"].get<double>() * w["drag_coefficient"].get<double>();
    if (si.frame != CLOTHMPC_FRAME_WORLD) SetUpVision(x_som0, init);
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
        result_.kpis.wall_time_s > 0 ? result_.kpis.steps * ex_.ts_s / result_.kpis.wall_time_s : 0;
    ComputeTrackingKpis(initial_error_, result_.log, result_.kpis);
    if (options_.progress) std::fprintf(stderr, "\n");
    return std::move(result_);
  }

 private:
  // The camera's pose for the vision chain (README "Vision"): given, the authors' default,
  // or calibrated as their calibration node does, from a second instance of the same sensor
  // (without the disturbance schedule) looking at the cloth hanging at its start pose while
  // the robot holds it, for /vision/calibration/duration_s.
  void SetUpVision(const Eigen::VectorXd& x_som0, const clothmpc_robot_command& init) {
    const config::Document& doc = ex_.cfg.doc;
    const nlohmann::json& vj = doc.value["vision"];
    const nlohmann::json& cj = vj["calibration"];
    vision::VisionChainOptions o;
    o.calibration.gate = cj["gate"].get<double>();
    o.calibration.orthonormalise = cj["orthonormalise"].get<bool>();
    o.tcp.tcp_offset_m = tcp_offset_m_;
    o.tcp.offset_axis =
        cj["offset_axis"] == "cloth_z" ? vision::OffsetAxis::kClothZ : vision::OffsetAxis::kCameraY;
    const nlohmann::json& pose = vj["camera_pose"];
    nlohmann::json info = {{"camera_pose", pose}};
    if (pose.is_object()) {
      Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
      for (int i = 0; i < 3; ++i) {
        T(i, 3) = pose["position_m"][i].get<double>();
        for (int j = 0; j < 3; ++j) T(i, j) = pose["rotation_rows"][i][j].get<double>();
      }
      o.T_WC = T;
    } else if (pose == "default") {
      o.T_WC = vision::DefaultT_WC();
    } else if (pose != "calibrate") {
      throw InputError(config::FormatIssue(doc, "/vision/camera_pose", config::ValueText(pose),
                                           "\"calibrate\", \"default\" or {\"position_m\": [x, y, z], "
                                           "\"rotation_rows\": [[..], [..], [..]]}"));
    }
    vision_ = std::make_unique<vision::VisionChain>(o);
    if (pose == "calibrate") {
      nlohmann::json entry = doc.value["sensor"];
      entry.erase("occluders");
      nlohmann::json context = ex_.context;
      context["role"] = "calibration";
      context["seed"] = doc.value["seed"].get<uint64_t>() * 1000003ull + 7ull;
      auto camera = loader::Create<loader::SensorComponent>(ex_.cfg.registry, CLOTHMPC_KIND_SENSOR,
                                                            entry, context, ex_.host->api());
      const double duration = cj["duration_s"].get<double>();
      const int steps = static_cast<int>(std::ceil(duration / ex_.ts_s - 1e-9));
      ex_.robot->Reset(init);
      int accepted = 0, rejected = 0, unusable = 0;
      for (int k = 0; k <= steps; ++k) {
        const clothmpc_robot_state rs = ex_.robot->State();
        clothmpc_cloth_view view{};
        view.struct_size = sizeof(view);
        view.n_rows = som_grid_.n_rows;
        view.n_cols = som_grid_.n_cols;
        view.state = x_som0.data();
        view.t_s = k * ex_.ts_s;
        camera->Sense(view, &rs.X_WT);
        while (true) {
          clothmpc_measurement m{};
          m.struct_size = sizeof(m);
          m.positions = meas_pos_.data();
          m.velocities = meas_vel_.data();
          m.capacity_nodes = static_cast<uint32_t>(meas_pos_.size() / 3);
          if (!camera->Poll(view.t_s, m)) break;
          const vision::CalibrationStep c = vision_->Calibrate(m, PoseOf(rs.X_WT));
          if (!c.usable) {
            ++unusable;
          } else if (c.outcome == vision::CalibrationOutcome::kRejectedGate) {
            ++rejected;
          } else {
            ++accepted;
          }
        }
        ex_.robot->Advance(ex_.ts_s);
      }
      if (accepted == 0) {
        throw RuntimeError("vision calibration: no usable sample in " + std::to_string(duration) +
                           " s (" + std::to_string(unusable) + " unusable, " +
                           std::to_string(rejected) + " gated); check /sensor and "
                           "/vision/calibration/duration_s, or set /vision/camera_pose");
      }
      vision_->FinishCalibration();
      ex_.robot->Reset(init);  // the run starts from rest at the initial command
      info["calibration"] = {{"accepted", accepted},
                             {"rejected", rejected},
                             {"unusable", unusable},
                             {"max_tcp_motion_m", vision_->calibration().max_tcp_motion_m()}};
    }
    info["T_WC"] = MatrixRows(vision_->camera_pose());
    result_.kpis.vision = info;
    if (options_.tap != nullptr) options_.tap->CameraPose(Eigen::Isometry3d(vision_->camera_pose()));
  }

  clothmpc_robot_command RobotCommand(const mesh::CornerPair& corners, double t) const {
    clothmpc_robot_command c{};
    c.struct_size = sizeof(c);
    c.X_WT = ToSdkPose(mesh::TcpFromCorners(corners, tcp_offset_m_));
    c.grasp = ToSdkGrasp(corners);
    c.t_s = t;
    return c;
  }

  // /controller/workspace: the box every commanded corner stays in (null: none). The start
  // pose must be inside, or the guard in Advance could not keep it.
  void ReadWorkspace() {
    const nlohmann::json& ws = ex_.cfg.doc.value["controller"]["workspace"];
    if (ws.is_null()) return;
    for (int a = 0; a < 3; ++a) {
      ws_min_[a] = ws["min_m"][a].get<double>();
      ws_max_[a] = ws["max_m"][a].get<double>();
      if (!(ws_min_[a] < ws_max_[a])) {
        throw InputError(config::FormatIssue(ex_.cfg.doc, "/controller/workspace", config::ValueText(ws),
                                             "expected min_m below max_m on every axis"));
      }
    }
    for (const Eigen::Vector3d& c : {command_.left_W, command_.right_W}) {
      if ((c.array() < ws_min_.array()).any() || (c.array() > ws_max_.array()).any()) {
        throw InputError(config::FormatIssue(
            ex_.cfg.doc, "/controller/workspace", config::ValueText(ws),
            "the start of the reference puts an upper corner at [" + std::to_string(c[0]) + ", " +
                std::to_string(c[1]) + ", " + std::to_string(c[2]) + "] m, outside the box"));
      }
    }
  }

  mpc::PlanRequest MakeRequest(int k) const {
    mpc::PlanRequest req;
    req.step = k;
    req.command_W = command_;
    req.u_prev_local = u_prev_local_;
    req.window_W = reference::Window(ex_.trajectory, k + ex_.lead, controller_->horizon() + 1);
    const Eigen::VectorXd est = ex_.observer->Estimate(est_grid_.state_size());
    req.x_com_W = mesh::ToGrid(est, est_grid_, com_grid_);
    if (!observer_is_estimator_) {
      // The COM's upper corners are its input: with a filter (or no observer) the measured
      // corners lag the command on a real arm, and the MPC would keep adding displacements
      // to a command that is already ahead (wind-up). The B-SOM holds them at the command by
      // construction (method-notes §2.3, u_bef), so here they are set to the command too.
      const int n = com_grid_.num_nodes();
      for (const auto& [node, p] : {std::pair<int, Eigen::Vector3d>{com_grid_.upper_left(), command_.left_W},
                                    std::pair<int, Eigen::Vector3d>{com_grid_.upper_right(), command_.right_W}}) {
        for (int a = 0; a < 3; ++a) req.x_com_W[a * n + node] = p[a];
      }
    }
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

  void Record(const SolveOutcome& s) {
    ++result_.kpis.solves;
    if (s.timed_out) ++result_.kpis.timeouts;
    if (!s.usable && !s.timed_out) ++result_.kpis.solver_failures;
    if (!s.error.empty() && result_.kpis.solver_errors++ == 0) result_.kpis.first_solver_error = s.error;
    if (s.invalid_estimate) ++result_.kpis.invalid_estimates;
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
    // Held: the last good sequence is used up, or every solve so far failed (the wall clock's
    // first steps, before any solve has finished, are not a fault).
    if (have_sequence_ ? h_ >= hp : result_.kpis.solves > 0) ++result_.kpis.held_steps;
    if (have_sequence_) {
      const int idx = std::min(h_, hp - 1);
      next = sequence_.absolute_W[idx];
      if (h_ < hp) u_local = sequence_.inputs_local[h_];
      row.sequence_id = sequence_.id;
      row.sequence_index = h_;
      ++h_;
    }
    // A non-finite corner (a broken sequence) holds the last command.
    if (!next.left_W.allFinite() || !next.right_W.allFinite()) next = command_;
    // Safety guard: never command more than max_step_m per local axis in one step, whatever
    // the sequence (late absolute sequences can jump; method-notes §7 item 16).
    const Eigen::Matrix3d R_WL = mesh::LocalFrame(command_);
    const double ub = ex_.problem_options.max_step_m;
    bool clamped = false;
    for (Eigen::Vector3d* corner : {&next.left_W, &next.right_W}) {
      const Eigen::Vector3d& from = corner == &next.left_W ? command_.left_W : command_.right_W;
      const Eigen::Vector3d d = R_WL.transpose() * (*corner - from);
      *corner = from + R_WL * d.cwiseMax(-ub).cwiseMin(ub);
      // The workspace box (/controller/workspace): the last command is inside it (checked at
      // the start, kept here), so shortening the step along its own direction keeps both the
      // box and the per-step bound; clamping each world axis could break the local bound.
      const Eigen::Vector3d step = *corner - from;
      double scale = 1.0;
      for (int a = 0; a < 3; ++a) {
        if (from[a] + step[a] > ws_max_[a]) scale = std::min(scale, (ws_max_[a] - from[a]) / step[a]);
        if (from[a] + step[a] < ws_min_[a]) scale = std::min(scale, (ws_min_[a] - from[a]) / step[a]);
      }
      if (scale < 1.0) {
        *corner = from + std::max(0.0, scale) * step;
        clamped = true;
      }
    }
    if (clamped) ++result_.kpis.workspace_clamped_steps;
    row.fallback = !fresh;
    if (!fresh) ++result_.kpis.fallback_steps;

    const double t_next = (k + 1) * ex_.ts_s;
    const clothmpc_robot_command cmd = RobotCommand(next, k * ex_.ts_s);
    ex_.robot->Command(cmd);
    if (options_.tap != nullptr) options_.tap->Command(cmd);
    ex_.robot->Advance(ex_.ts_s);
    const clothmpc_robot_state rs = ex_.robot->State();
    if (options_.tap != nullptr) options_.tap->RobotState(t_next, rs);
    if (wind_.ActiveAt(k * ex_.ts_s)) {
      ex_.som->SetExternalForce(wind_.Force(ex_.som->State(), som_grid_,
                                            ex_.cloth_width_m * ex_.cloth_width_m));
      wind_on_ = true;
    } else if (wind_on_) {
      ex_.som->SetExternalForce(Eigen::VectorXd::Zero(3 * som_grid_.num_nodes()));
      wind_on_ = false;
    }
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
      if (options_.tap != nullptr) options_.tap->Measurement(t_next, m);
      clothmpc_measurement world{};
      const clothmpc_measurement* feed = &m;
      if (vision_) {
        // The authors' update_som (method-notes §2.5): reorder, fill, camera -> world, velocity.
        const vision::VisionSample vs = vision_->Process(m);
        if (!vs.usable) {
          ++result_.kpis.vision_unusable;
          row.vision_outcome = CLOTHMPC_FEEDBACK_INVALID;
          continue;
        }
        world.struct_size = sizeof(world);
        world.positions = world_pos_.data();
        world.velocities = world_vel_.data();
        world.capacity_nodes = static_cast<uint32_t>(world_pos_.size() / 3);
        vision::VisionChain::Write(vs, world);
        feed = &world;
      }
      if (feed->frame == CLOTHMPC_FRAME_WORLD && feed->n_rows >= 2 && feed->n_cols >= 2) {
        const int nm = feed->n_rows * feed->n_cols;
        const Eigen::Map<const Eigen::VectorXd> pos(feed->positions, 3 * nm);
        for (int a = 0; a < 3; ++a) {
          last_vision_[2 * a] = pos[a * nm];
          last_vision_[2 * a + 1] = pos[a * nm + feed->n_cols - 1];
        }
        last_vision_capture_s_ = feed->capture_time_s;
        if (options_.tap != nullptr) options_.tap->WorldSample(t_next, *feed);
      }
      clothmpc_measurement f{};
      f.struct_size = sizeof(f);
      f.positions = filt_pos_.data();
      f.velocities = filt_vel_.data();
      f.capacity_nodes = static_cast<uint32_t>(filt_pos_.size() / 3);
      const int outcome = ex_.observer->Correct(*feed, t_next, &f);
      row.vision_outcome = outcome;
      switch (outcome) {
        case CLOTHMPC_FEEDBACK_ACCEPTED: ++result_.kpis.feedback_accepted; break;
        case CLOTHMPC_FEEDBACK_LATE: ++result_.kpis.feedback_late; break;
        case CLOTHMPC_FEEDBACK_FAR: ++result_.kpis.feedback_far; break;
        case CLOTHMPC_FEEDBACK_PASSED: ++result_.kpis.feedback_passed; break;
        default: ++result_.kpis.feedback_invalid; break;
      }
    }
    row.vision = last_vision_;
    row.vision_capture_s = last_vision_capture_s_;
    {
      const Eigen::VectorXd est = ex_.observer->Estimate(est_grid_.state_size());
      row.estimate = LowerCorners(est, est_grid_);
    }
    row.robot_clipped_total = rs.clipped_total;
    result_.kpis.robot_clipped = rs.clipped_total;
    row.robot_stale = rs.stale != 0;
    if (row.robot_stale) ++result_.kpis.robot_stale_steps;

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

  // The stop request of options_.interrupt, looked at before step k: the robot holds where it
  // is (its actual pose commanded: robot/wam_ros publishes it, the simulated WAM's servos stop
  // there) and the run ends with the k steps done.
  bool Interrupted(int k) {
    const int signal = options_.interrupt != nullptr ? options_.interrupt() : 0;
    if (signal == 0) return false;
    result_.kpis.interrupted_by = signal;
    result_.kpis.steps = k;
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

  void RunDeterministic() {
    started_ = Clock::now();
    result_.kpis.steps = result_.kpis.steps_planned = ex_.num_steps;
    for (int k = 0; k < ex_.num_steps; ++k) {
      if (Interrupted(k)) break;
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
    // The state shared with the optimiser thread lives on the heap, owned by both: a solver
    // that never returns (a hang past the hard limit) makes the loop abandon the thread
    // (kpis.solver_abandoned), which then must not find this frame gone.
    struct Shared {
      std::mutex mu;
      std::condition_variable cv;
      std::optional<mpc::PlanRequest> pending;
      std::optional<SolveOutcome> newest;
      std::vector<SolveOutcome> finished;  // for Record() on the loop thread
      std::atomic<bool> stop{false};
      std::exception_ptr failure;
      StopContext stop_ctx;
      bool done = false;
    };
    auto sh = std::make_shared<Shared>();
    sh->stop_ctx.abort = &sh->stop;

    std::thread optimiser([this, sh] {
      try {
        while (true) {
          mpc::PlanRequest req;
          {
            std::unique_lock<std::mutex> lock(sh->mu);
            sh->cv.wait(lock, [&] { return sh->stop.load() || sh->pending.has_value(); });
            if (sh->stop.load()) break;
            req = std::move(*sh->pending);
            sh->pending.reset();
          }
          SolveOutcome s = Solve(*controller_, req, hard_limit_s_, &sh->stop_ctx);
          std::lock_guard<std::mutex> lock(sh->mu);
          sh->finished.push_back(s);
          if (s.usable) sh->newest = std::move(s);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(sh->mu);
        sh->failure = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(sh->mu);
      sh->done = true;
      sh->cv.notify_all();
    });
    // Stops the optimiser; joins it if it returns within the grace time, else abandons it.
    auto finish = [&] {
      sh->stop = true;
      sh->cv.notify_all();
      const double grace_s = std::max(1.0, 10 * hard_limit_s_);
      std::unique_lock<std::mutex> lock(sh->mu);
      if (sh->cv.wait_for(lock, std::chrono::duration<double>(grace_s), [&] { return sh->done; })) {
        lock.unlock();
        optimiser.join();
      } else {
        optimiser.detach();
        result_.kpis.solver_abandoned = true;
      }
    };

    started_ = Clock::now();
    result_.kpis.steps = result_.kpis.steps_planned = ex_.num_steps;
    try {
      for (int k = 0; k < ex_.num_steps; ++k) {
        std::this_thread::sleep_until(
            started_ + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(k * ex_.ts_s)));
        if (Interrupted(k)) break;
        bool fresh = false;
        std::optional<SolveOutcome> last_finished;
        {
          std::lock_guard<std::mutex> lock(sh->mu);
          if (sh->failure) std::rethrow_exception(sh->failure);
          for (const SolveOutcome& s : sh->finished) Record(s);
          if (!sh->finished.empty()) last_finished = sh->finished.back();
          sh->finished.clear();
          if (sh->newest) {
            sequence_ = std::move(sh->newest->sequence);
            sh->newest.reset();
            have_sequence_ = true;
            fresh = true;
            h_ = time_align_ ? std::max(0, k - sequence_.made_at_step) : 0;
          }
          sh->pending = MakeRequest(k);  // the latest request replaces an untaken one
        }
        sh->cv.notify_one();
        Advance(k, fresh, last_finished ? &*last_finished : nullptr);
      }
    } catch (...) {
      finish();
      throw;
    }
    finish();
    std::lock_guard<std::mutex> lock(sh->mu);
    for (const SolveOutcome& s : sh->finished) Record(s);
    if (result_.kpis.solver_abandoned) {
      // The solve still running never reported: count it as a timeout.
      ++result_.kpis.solves;
      ++result_.kpis.timeouts;
    }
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
  std::vector<double> meas_pos_, meas_vel_, filt_pos_, filt_vel_, world_pos_, world_vel_;
  bool observer_is_estimator_ = false;
  std::unique_ptr<vision::VisionChain> vision_;
  Vec6 last_vision_ = Vec6::Constant(std::numeric_limits<double>::quiet_NaN());
  double last_vision_capture_s_ = std::numeric_limits<double>::quiet_NaN();
  Wind wind_;
  bool wind_on_ = false;
  Eigen::Vector3d ws_min_ = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  Eigen::Vector3d ws_max_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Clock::time_point started_;
  Vec6 initial_error_ = Vec6::Zero();
  RunResult result_;
};

}  // namespace

clothmpc_grasp ToSdkGrasp(const mesh::CornerPair& c) {
  clothmpc_grasp g{};
  g.struct_size = sizeof(g);
  for (int a = 0; a < 3; ++a) {
    g.left_W[a] = c.left_W[a];
    g.right_W[a] = c.right_W[a];
  }
  return g;
}

clothmpc_pose ToSdkPose(const Eigen::Isometry3d& X) {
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
  auto loop = std::make_unique<Loop>(ex, options);
  RunResult result = loop->Run();
  // An abandoned optimiser thread may still use the loop: keep it (see Kpis::solver_abandoned).
  if (result.kpis.solver_abandoned) loop.release();
  return result;
}

}  // namespace clothmpc::runner
