// sensor/ideal: exact node positions and velocities of the cloth, in world frame, at a
// configured period and latency (0 and 0: every step, at once). For tests and for the
// paper's simulations that feed the plant state straight back.
#include <cmath>
#include <deque>
#include <vector>

#include <Eigen/Core>

#include "clothmpc/mesh/mesh.h"
#include "clothmpc/sdk/plugin.h"

namespace {

using clothmpc::sdk::Error;

class IdealSensor final : public clothmpc::sdk::Sensor {
 public:
  IdealSensor(const nlohmann::json& config, const clothmpc::sdk::Context& /*context*/)
      : period_s_(config.value("period_s", 0.0)),
        latency_s_(config.value("latency_s", 0.0)),
        n_rows_(config.value("n_rows", 0)),
        n_cols_(config.value("n_cols", 0)) {
    if (period_s_ < 0 || latency_s_ < 0) throw Error("period_s and latency_s must be >= 0");
    if (n_cols_ == 0) n_cols_ = n_rows_;
  }

  clothmpc_sensor_info Info() const override {
    clothmpc_sensor_info info{};
    info.n_rows = n_rows_;
    info.n_cols = n_cols_;
    info.frame = CLOTHMPC_FRAME_WORLD;
    return info;
  }

  void Sense(const clothmpc_cloth_view& truth, const clothmpc_pose* /*X_WT*/) override {
    // Capture when a period has elapsed (with a little slack against round-off in t).
    if (have_last_ && truth.t_s < last_capture_s_ + period_s_ - 1e-9) return;
    have_last_ = true;
    last_capture_s_ = truth.t_s;
    const clothmpc::mesh::Grid from{truth.n_rows, truth.n_cols};
    const clothmpc::mesh::Grid to{n_rows_ > 0 ? n_rows_ : truth.n_rows,
                                  n_cols_ > 0 ? n_cols_ : truth.n_cols};
    const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(truth.state, from.state_size());
    Pending p;
    p.grid = to;
    p.state = clothmpc::mesh::ToGrid(x, from, to);
    p.capture_s = truth.t_s;
    p.delivery_s = truth.t_s + latency_s_;
    queue_.push_back(std::move(p));
  }

  bool Poll(double t_now_s, clothmpc_measurement& out) override {
    if (queue_.empty() || queue_.front().delivery_s > t_now_s + 1e-12) return false;
    const Pending& p = queue_.front();
    const int n = p.grid.num_nodes();
    if (out.capacity_nodes < static_cast<uint32_t>(n)) throw Error("measurement buffer too small");
    out.capture_time_s = p.capture_s;
    out.delivery_time_s = p.delivery_s;
    out.n_rows = p.grid.n_rows;
    out.n_cols = p.grid.n_cols;
    out.frame = CLOTHMPC_FRAME_WORLD;
    out.has_velocity = 1;
    for (int i = 0; i < 3 * n; ++i) {
      out.positions[i] = p.state[i];
      out.velocities[i] = p.state[3 * n + i];
    }
    queue_.pop_front();
    return true;
  }

 private:
  struct Pending {
    clothmpc::mesh::Grid grid;
    Eigen::VectorXd state;
    double capture_s = 0, delivery_s = 0;
  };
  double period_s_, latency_s_;
  int n_rows_, n_cols_;
  bool have_last_ = false;
  double last_capture_s_ = 0;
  std::deque<Pending> queue_;
};

}  // namespace

CLOTHMPC_EXPORT_SENSOR(IdealSensor, "sensor/ideal", "0.1.0",
                       "exact node positions and velocities (world), optional period and latency",
                       R"json({"type": "object", "properties": {
  "period_s": {"type": "number", "minimum": 0, "default": 0.0, "unit": "s",
    "description": "time between captures; 0 = every control step"},
  "latency_s": {"type": "number", "minimum": 0, "default": 0.0, "unit": "s",
    "description": "delay between capture and delivery"},
  "n_rows": {"type": "integer", "minimum": 0, "default": 0,
    "description": "mesh size delivered (sub-mesh or bilinear resampling); 0 = the cloth's"},
  "n_cols": {"type": "integer", "minimum": 0, "default": 0, "description": "0 = n_rows"}
}})json")
