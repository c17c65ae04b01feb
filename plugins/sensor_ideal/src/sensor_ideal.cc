// sensor/ideal: exact node positions and velocities of the cloth, in world frame, at a
// configured period and latency (0 and 0: every step, at once). For tests and for the
// paper's simulations that feed the plant state straight back.
#include <cmath>
#include <deque>
#include <vector>

#include <Eigen/Core>

#include "clothmpc/mesh/mesh.h"
#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace {

using clothmpc::sdk::Error;

const clothmpc::sdk::OptionTable& Table() {
  static const clothmpc::sdk::OptionTable table =
      clothmpc::sdk::OptionTable("sensor/ideal")
          .Number("period_s", 0.0, "s", "time between captures; 0 = every control step").Min(0)
          .Number("latency_s", 0.0, "s", "delay between capture and delivery").Min(0)
          .Integer("n_rows", 0,
                   "mesh size delivered (sub-mesh or bilinear resampling); 0 = the cloth's")
          .Min(0)
          .Integer("n_cols", 0, "0 = n_rows").Min(0);
  return table;
}

class IdealSensor final : public clothmpc::sdk::Sensor {
 public:
  IdealSensor(const nlohmann::json& config, const clothmpc::sdk::Context& /*context*/)
      : IdealSensor(clothmpc::sdk::Entry(Table(), config)) {}
  explicit IdealSensor(const clothmpc::sdk::Entry& read)
      : period_s_(read.Number("period_s")),
        latency_s_(read.Number("latency_s")),
        n_rows_(read.Integer("n_rows")),
        n_cols_(read.Integer("n_cols")) {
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
                       Table().schema_text())
