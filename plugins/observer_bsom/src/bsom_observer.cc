// observer/bsom: the paper's backup simulation-oriented model (B-SOM, Sec. IV-B and IV-C) with
// the vision feedback of Algorithm 1, as the authors coded it in the RT node
// (`somstateReceived`, docs/method.md §2.3, §2.4):
//   predict: one T_s step of the backup model with the applied grasp, which also enters a
//            ring buffer of the last `history_steps` commands;
//   correct: (optionally filter,) reduce the mesh to the model's size, s = floor(Δt/T_s)
//            (or ceil, as the paper writes), discard when s > max_delay_steps (LATE), bring the
//            sample forward with the last s commands, discard when the mean absolute position
//            difference exceeds max_distance_m (FAR), else blend with W_V (eq. 4_xsom_update).
#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <nlohmann/json.hpp>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/observers/measurement.h"
#include "clothmpc/observers/nested.h"
#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::observers {
namespace {

using sdk::NumberText;

constexpr const char* kName = "observer/bsom";

constexpr const char* kSummary =
    "the paper's backup model (B-SOM) with vision feedback, Algorithm 1: delay gate, "
    "bring-forward with the stored inputs, distance gate, W_V blend";

// The options of the component entry (the host strips "plugin" before validating).
const sdk::OptionTable& Table() {
  static const sdk::OptionTable table =
      sdk::OptionTable(kName,
                       "B-SOM observer (paper Sec. IV-C, Algorithm 1; docs/method.md §2.3, §2.4). "
                       "The estimate is the backup model's state at its own size.")
          .Component("model", "model", {{"plugin", "model/linear_com"}},
                     "the backup model; the host fills it from /bsom when absent. A linear "
                     "model is stepped with its own matrices (x+ = A x + B u + T_s f in the "
                     "local frame of the upper corners), any other model through reset and "
                     "step")
          .Number("vision_weight", 0.2, "",
                  "W_V of eq. (4_xsom_update): x_SOM <- (1 - W_V) x_SOM + W_V x_V on the whole "
                  "state; 0 = open loop")
          .Range(0, 1)
          .Integer("max_delay_steps", 12,
                   "Δt_max / T_s: a sample whose delay rounds to more steps is discarded "
                   "(LATE); 12 in mpc_rt_node, 10 in mpc_cl_node (docs/method.md §7 item 8)")
          .Range(0, 1000)
          .Number("max_distance_m", 0.03, "m",
                  "Δd_max: a sample whose mean absolute position difference to the B-SOM over "
                  "the 3N position entries exceeds it is discarded (FAR; docs/method.md §7 item "
                  "8)")
          .Above(0)
          .Number("max_node_distance_m", 0.0, "m",
                  "a second gate beyond the paper: a sample any node of which lies farther "
                  "(Euclidean) than this from the B-SOM's is discarded (FAR). The mean gate "
                  "lets a partly occluded mesh through when only a corner is wrong; 0 = off "
                  "(the authors')")
          .Min(0).Max(1e9)
          .Enum("delay_rounding", "floor", {"floor", "ceil"},
                "steps to bring a sample forward: floor(Δt/T_s) as the authors' code, or "
                "ceil(Δt/T_s) as the paper writes (docs/method.md §7 item 8)")
          .Schema({{"type", nullptr}})
          // Tri-state: null keeps resumes of older runs valid (read below).
          .Boolean("order_gate", nullptr,
                   "beyond the paper: true = a sample captured no later than the newest "
                   "accepted one (a duplicate, or one overtaken by a newer sample) is "
                   "discarded as LATE instead of being blended again; null or false = the "
                   "authors' (every sample within Δt_max is brought forward and blended; null "
                   "keeps resumes of older runs valid)")
          .Schema({{"type", {"boolean", "null"}}})
          .Integer("history_steps", 12,
                   "length of the ring buffer of applied commands used to bring samples "
                   "forward; at least max_delay_steps")
          .Range(1, 1000)
          .Component("filter", "observer", sdk::kNoDefault,
                     "optional filter observer (role FILTER, e.g. observer/ema) that every "
                     "measurement goes through first; absent = none");
  return table;
}

// A delay of exactly k T_s computed in floating point (0.3 - 0.2 = 0.0999...) must count k
// steps, as it does on the real clock's integer nanoseconds; the slack is in steps.
constexpr double kRoundingSlackSteps = 1e-9;

// Largest difference allowed between one step of a linear backup model and one step with its
// matrices (both O(1) numbers; the two differ only by the order of the sums).
constexpr double kLinearConsistencyTolerance = 1e-9;

class BsomObserver final : public sdk::Observer {
 public:
  /// Reads the entry (see Table()) and creates the backup model (and the filter) through the
  /// host. @throws sdk::Error naming the key and the value.
  BsomObserver(const nlohmann::json& config, const sdk::Context& context) {
    const sdk::Entry read(Table(), config);
    vision_weight_ = read.Number("vision_weight");
    max_delay_steps_ = read.Integer("max_delay_steps");
    max_distance_m_ = read.Number("max_distance_m");
    max_node_distance_m_ = read.Number("max_node_distance_m");
    ceil_ = read.String("delay_rounding") == "ceil";
    if (config.contains("order_gate") && !config["order_gate"].is_null()) {
      if (!config["order_gate"].is_boolean()) {
        throw sdk::Error(std::string(kName) + ": /order_gate = " + config["order_gate"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) +
                         "; expected true, false or null");
      }
      order_gate_ = config["order_gate"].get<bool>();
    }
    history_steps_ = read.Integer("history_steps");
    if (history_steps_ < max_delay_steps_) {
      throw sdk::Error(std::string(kName) + ": /history_steps = " +
                       std::to_string(history_steps_) + " is smaller than /max_delay_steps = " +
                       std::to_string(max_delay_steps_) +
                       "; expected history_steps >= max_delay_steps (a sample must be brought "
                       "forward with every input applied since its capture)");
    }
    const nlohmann::json model_entry =
        read.Component("model");
    model_ = std::make_unique<NestedModel>(context.host, model_entry,
                                           std::string(kName) + ": /model");
    const clothmpc_model_info& info = model_->info();
    grid_ = {info.n_rows, info.n_cols};
    if (grid_.n_rows < 2 || grid_.n_cols < 2) {
      throw sdk::Error(std::string(kName) + ": /model " + model_->name() + " is " +
                       std::to_string(grid_.n_rows) + "x" + std::to_string(grid_.n_cols) +
                       "; expected at least 2x2 nodes");
    }
    ts_s_ = info.ts_s > 0 ? info.ts_s : context.ts_s;
    if (!(ts_s_ > 0) || !std::isfinite(ts_s_)) {
      throw sdk::Error(std::string(kName) + ": neither /model nor the context gives T_s > 0");
    }
    if (context.ts_s > 0 && std::abs(ts_s_ - context.ts_s) > 1e-9) {
      throw sdk::Error(std::string(kName) + ": /model steps at T_s = " + NumberText(ts_s_) +
                       " s, the control loop at " + NumberText(context.ts_s) +
                       " s; the B-SOM steps once per control step, so they must match");
    }
    linear_ = model_->is_linear();
    if (!linear_) {
      // Bringing a sample forward starts from the measured state: a second instance, so that
      // the B-SOM's own model is reset only when a sample is blended in.
      forward_ = std::make_unique<NestedModel>(context.host, model_entry,
                                               std::string(kName) + ": /model (second instance)");
    }
    if (read.Has("filter")) {
      const nlohmann::json filter_entry = read.Component("filter");
      filter_ = std::make_unique<NestedObserver>(context.host, filter_entry,
                                                 std::string(kName) + ": /filter");
      if (filter_->info().role != CLOTHMPC_OBSERVER_FILTER) {
        read.Fail("filter", filter_entry,
                  "a filter observer (role FILTER, e.g. observer/ema); " + filter_->name() +
                      " is an estimator");
      }
    }
  }

  clothmpc_observer_info Info() const override {
    clothmpc_observer_info info{};
    info.role = CLOTHMPC_OBSERVER_ESTIMATOR;
    info.n_rows = grid_.n_rows;
    info.n_cols = grid_.n_cols;
    return info;
  }

  void Reset(const double* state, int n_rows, int n_cols, double t_s) override {
    const mesh::Grid given{n_rows, n_cols};
    const Eigen::VectorXd x_given = Eigen::Map<const Eigen::VectorXd>(state, given.state_size());
    const Eigen::VectorXd x0 = mesh::ToGrid(x_given, given, grid_);
    // The rest shape of a linear backup model is that of the initial state (docs/method.md
    // §1.3), for the whole run: its matrices are taken once, here.
    model_->Reset(x0);
    if (linear_) TakeMatrices(x0);
    x_som_ = x0;
    inputs_.clear();
    newest_accepted_s_ = -std::numeric_limits<double>::infinity();
    counts_ = Counts{};
    is_reset_ = true;
    if (filter_ != nullptr) filter_->Reset(x0, grid_.n_rows, grid_.n_cols, t_s);
  }

  void Predict(const clothmpc_grasp& applied, double /*t_s*/) override {
    RequireReset("predict");
    // The adapter has checked the grasp (struct size, finite).
    // mpc_rt_node step 4-5: push the applied command, step the B-SOM with it.
    inputs_.push_back(applied);
    if (static_cast<int>(inputs_.size()) > history_steps_) inputs_.pop_front();
    if (linear_) {
      x_som_ = StepLinear(x_som_, applied);
    } else {
      model_->Step(applied, ts_s_);
      x_som_ = model_->State();
    }
  }

  int Correct(const clothmpc_measurement& measurement, double t_now_s,
              clothmpc_measurement* /*filtered*/) override {
    RequireReset("correct");
    if (!std::isfinite(t_now_s)) {
      throw sdk::Error(std::string(kName) + ": correct: t_now_s = " + NumberText(t_now_s) +
                       "; expected a finite time");
    }
    const clothmpc_measurement* m = &measurement;
    clothmpc_measurement filtered{};
    if (filter_ != nullptr) {
      // Algorithm 1, line 3: the filter sees every measurement, whatever the gates decide.
      const size_t n3 = 3 * static_cast<size_t>(NumNodes(measurement));
      filter_positions_.resize(n3);
      filter_velocities_.resize(n3);
      filtered.struct_size = sizeof(filtered);
      filtered.positions = filter_positions_.data();
      filtered.velocities = filter_velocities_.data();
      filtered.capacity_nodes = static_cast<uint32_t>(n3 / 3);
      const int outcome = filter_->Correct(measurement, t_now_s, &filtered);
      if (outcome != CLOTHMPC_FEEDBACK_PASSED) return Count(outcome);
      m = &filtered;
    }
    // §2.4 step 1: the mesh is reduced (or resampled) to the B-SOM's size.
    if (m->frame != CLOTHMPC_FRAME_WORLD || !IsUsable(*m, 2, nullptr)) {
      return Count(CLOTHMPC_FEEDBACK_INVALID);
    }
    const Eigen::VectorXd x_measured =
        mesh::ToGrid(StateOf(*m), mesh::Grid{m->n_rows, m->n_cols}, grid_);
    if (!HasLocalFrame(x_measured)) return Count(CLOTHMPC_FEEDBACK_INVALID);

    // §2.4 step 2 (Algorithm 1, lines 9-13): s = floor(Δt/T_s) (the code) or ceil (the
    // paper), clamped >= 0; more than Δt_max/T_s steps is too late.
    const double delay_steps = (t_now_s - m->capture_time_s) / ts_s_;
    const double rounded = ceil_ ? std::ceil(delay_steps - kRoundingSlackSteps)
                                 : std::floor(delay_steps + kRoundingSlackSteps);
    const double s = std::max(0.0, rounded);
    if (s > max_delay_steps_) return Count(CLOTHMPC_FEEDBACK_LATE);
    // order_gate: nothing newer than what the B-SOM already took (a NaN stamp is not newer).
    if (order_gate_ && !(m->capture_time_s > newest_accepted_s_)) return Count(CLOTHMPC_FEEDBACK_LATE);

    // §2.4 step 3 (line 14): bring the sample forward with the last s applied commands,
    // oldest first; before s commands exist, with those there are (the authors skip unfilled
    // slots of their ring buffer).
    const Eigen::VectorXd x_v = BringForward(x_measured, static_cast<int>(s));

    // §2.4 step 4 (line 15): the mean absolute difference over the 3N position entries.
    const Eigen::Index n3 = 3 * static_cast<Eigen::Index>(grid_.num_nodes());
    const double distance = (x_v.head(n3) - x_som_.head(n3)).cwiseAbs().mean();
    if (distance > max_distance_m_) return Count(CLOTHMPC_FEEDBACK_FAR);
    if (max_node_distance_m_ > 0) {
      const int nn = n3 / 3;
      for (int k = 0; k < nn; ++k) {
        const double d = std::sqrt(std::pow(x_v[k] - x_som_[k], 2) +
                                   std::pow(x_v[nn + k] - x_som_[nn + k], 2) +
                                   std::pow(x_v[2 * nn + k] - x_som_[2 * nn + k], 2));
        if (d > max_node_distance_m_) return Count(CLOTHMPC_FEEDBACK_FAR);
      }
    }

    // §2.4 step 5 (line 19, eq. 4_xsom_update) on the whole state: positions, grasped corners
    // and velocities (docs/method.md §7 item 9).
    if (vision_weight_ > 0) {
      x_som_ = (1.0 - vision_weight_) * x_som_ + vision_weight_ * x_v;
      // A nonlinear model takes the blended state by reset, which for every model of the ABI
      // also redefines its reference shape; the ABI has no call that sets the state alone.
      if (!linear_) model_->Reset(x_som_);
    }
    newest_accepted_s_ = std::max(newest_accepted_s_, m->capture_time_s);
    return Count(CLOTHMPC_FEEDBACK_ACCEPTED);
  }

  void GetEstimate(double* state, size_t length) const override {
    RequireReset("get_estimate");
    if (length != static_cast<size_t>(x_som_.size())) {
      throw sdk::Error(std::string(kName) + ": get_estimate: buffer of " +
                       std::to_string(length) + " doubles, the B-SOM state has " +
                       std::to_string(x_som_.size()) + " (6 x " +
                       std::to_string(grid_.num_nodes()) + " nodes)");
    }
    std::copy(x_som_.data(), x_som_.data() + x_som_.size(), state);
  }

 private:
  struct Counts {
    int accepted = 0, late = 0, far = 0, invalid = 0;
  };

  void RequireReset(const char* call) const {
    if (!is_reset_) throw sdk::Error(std::string(kName) + ": " + call + " before reset");
  }

  int Count(int outcome) {
    switch (outcome) {
      case CLOTHMPC_FEEDBACK_ACCEPTED: ++counts_.accepted; break;
      case CLOTHMPC_FEEDBACK_LATE: ++counts_.late; break;
      case CLOTHMPC_FEEDBACK_FAR: ++counts_.far; break;
      default: ++counts_.invalid; break;
    }
    return outcome;
  }

  mesh::CornerPair UpperCorners(const Eigen::VectorXd& x) const {
    const int n = grid_.num_nodes();
    return {mesh::NodePosition(x, n, grid_.upper_left()),
            mesh::NodePosition(x, n, grid_.upper_right())};
  }

  // A cloth held by the gripper has distinct upper corners on a non-vertical line; a mesh
  // without a local frame cannot be stepped (and is no cloth in the gripper).
  bool HasLocalFrame(const Eigen::VectorXd& x) const {
    // The conditions of mesh::LocalFrame, checked instead of caught.
    const mesh::CornerPair c = UpperCorners(x);
    const Eigen::Vector3d d = c.right_W - c.left_W;
    return d.norm() > 1e-9 && std::hypot(d.x(), d.y()) > 1e-9;
  }

  // Takes the linear matrices of the reset backup model and checks, with one probe step of
  // the model itself (then undone by a reset), that they describe its step.
  void TakeMatrices(const Eigen::VectorXd& x0) {
    const NestedModel::Linear lin = model_->GetLinear();
    A_ = lin.A.sparseView();
    B_ = lin.B;
    ts_f_ = (lin.ts_s > 0 ? lin.ts_s : ts_s_) * lin.f;
    const mesh::CornerPair c = UpperCorners(x0);
    clothmpc_grasp probe{};
    probe.struct_size = sizeof(probe);
    const double left_move[3] = {1e-3, -2e-3, 1.5e-3};
    const double right_move[3] = {-0.5e-3, 1e-3, 2e-3};
    for (int a = 0; a < 3; ++a) {
      probe.left_W[a] = c.left_W[a] + left_move[a];
      probe.right_W[a] = c.right_W[a] + right_move[a];
    }
    const Eigen::VectorXd mine = StepLinear(x0, probe);
    model_->Step(probe, ts_s_);
    const double difference = (mine - model_->State()).cwiseAbs().maxCoeff();
    model_->Reset(x0);
    if (!(difference <= kLinearConsistencyTolerance)) {
      throw sdk::Error(std::string(kName) + ": the backup model " + model_->name() +
                       " steps differently from its linear matrices (max |difference| " +
                       NumberText(difference) +
                       " after one step); get_linear must describe its step in the local "
                       "frame of the upper corners (abi.h)");
    }
  }

  // One T_s of the linear backup model as the RT node steps it (docs/method.md §1.6, §2.4
  // step 3): R_WL from the state's own upper corners, u = R_WL^T (command - corners) per
  // corner, x+ = A x_L + B u + T_s f in the local frame, rotated back to world.
  Eigen::VectorXd StepLinear(const Eigen::VectorXd& x_W, const clothmpc_grasp& grasp) const {
    const int n = grid_.num_nodes();
    const mesh::CornerPair c = UpperCorners(x_W);
    const Eigen::Matrix3d R_WL = mesh::LocalFrame(c);
    const Eigen::Matrix3d R_LW = R_WL.transpose();
    const Eigen::Vector3d du_left_L = R_LW * (Eigen::Vector3d(grasp.left_W) - c.left_W);
    const Eigen::Vector3d du_right_L = R_LW * (Eigen::Vector3d(grasp.right_W) - c.right_W);
    Eigen::Matrix<double, 6, 1> u_L;
    u_L << du_left_L.x(), du_right_L.x(), du_left_L.y(), du_right_L.y(), du_left_L.z(),
        du_right_L.z();
    Eigen::VectorXd x_L = x_W;
    mesh::RotateState(x_L, n, R_LW);
    Eigen::VectorXd next = A_ * x_L;
    next += B_ * u_L;
    next += ts_f_;
    mesh::RotateState(next, n, R_WL);
    return next;
  }

  Eigen::VectorXd BringForward(const Eigen::VectorXd& x_measured, int s) {
    const int k = std::min<int>(s, static_cast<int>(inputs_.size()));
    if (k == 0) return x_measured;
    const size_t first = inputs_.size() - static_cast<size_t>(k);
    if (linear_) {
      Eigen::VectorXd x = x_measured;
      for (size_t i = first; i < inputs_.size(); ++i) x = StepLinear(x, inputs_[i]);
      return x;
    }
    forward_->Reset(x_measured);
    for (size_t i = first; i < inputs_.size(); ++i) forward_->Step(inputs_[i], ts_s_);
    return forward_->State();
  }

  // Configuration.
  double vision_weight_ = 0.2;
  int max_delay_steps_ = 12;
  double max_distance_m_ = 0.03;
  double max_node_distance_m_ = 0.0;  // 0 = off
  bool ceil_ = false;
  bool order_gate_ = false;
  int history_steps_ = 12;
  // The backup model.
  std::unique_ptr<NestedModel> model_;
  std::unique_ptr<NestedModel> forward_;  // nonlinear models only
  std::unique_ptr<NestedObserver> filter_;
  mesh::Grid grid_;
  double ts_s_ = 0;
  bool linear_ = false;
  Eigen::SparseMatrix<double> A_;
  Eigen::MatrixXd B_;
  Eigen::VectorXd ts_f_;
  // The run.
  bool is_reset_ = false;
  Eigen::VectorXd x_som_;
  std::deque<clothmpc_grasp> inputs_;  // the ring buffer, oldest first
  double newest_accepted_s_ = -std::numeric_limits<double>::infinity();  // order_gate
  // Outcomes since the last reset. The ABI has no call that reads them: a host counts the
  // outcomes that correct() returns instead.
  Counts counts_;
  std::vector<double> filter_positions_, filter_velocities_;
};

}  // namespace
}  // namespace clothmpc::observers

CLOTHMPC_EXPORT_OBSERVER(clothmpc::observers::BsomObserver, "observer/bsom", "0.1.0",
                         clothmpc::observers::kSummary,
                         clothmpc::observers::Table().schema_text())
