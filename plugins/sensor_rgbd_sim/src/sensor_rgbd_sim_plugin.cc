// sensor/rgbd_sim: the SDK adapter of RgbdSim (see rgbd_sim.h for the camera, the clocks and
// the segmentation; grid_recovery.h for the mesh; embree_renderer.h for the ray casting).
#include "clothmpc/sdk/plugin.h"
#include "rgbd_sim.h"

namespace clothmpc::rgbd_sim {
namespace {

class RgbdSimSensor final : public sdk::Sensor {
 public:
  RgbdSimSensor(const nlohmann::json& config, const sdk::Context& context)
      : sim_(ParseOptions(config), context.seed) {}

  clothmpc_sensor_info Info() const override {
    clothmpc_sensor_info info{};
    const Options& o = sim_.options();
    info.n_rows = o.n_rows;
    info.n_cols = o.n_cols > 0 ? o.n_cols : o.n_rows;
    info.frame = CLOTHMPC_FRAME_CAMERA_RAW;
    return info;
  }

  void Sense(const clothmpc_cloth_view& truth, const clothmpc_pose* /*X_WT*/) override {
    if (truth.state == nullptr) throw sdk::Error("sensor/rgbd_sim: sense: no state");
    sim_.Sense({truth.n_rows, truth.n_cols}, truth.state, truth.t_s);
  }

  bool Poll(double t_now_s, clothmpc_measurement& out) override {
    if (!sim_.Poll(t_now_s, frame_)) return false;
    const RecoveredMesh& m = frame_.mesh;
    const int n = m.n_rows * m.n_cols;
    if (out.capacity_nodes < static_cast<uint32_t>(n) || (n > 0 && out.positions == nullptr)) {
      throw sdk::Error("sensor/rgbd_sim: poll: measurement buffer holds " +
                       std::to_string(out.capacity_nodes) + " nodes, need " + std::to_string(n));
    }
    out.capture_time_s = frame_.stamp_s;  // what the mesh's header says (Options::stamp_at_publish)
    out.delivery_time_s = frame_.delivery_time_s;
    out.n_rows = m.n_rows;
    out.n_cols = m.n_cols;
    out.frame = CLOTHMPC_FRAME_CAMERA_RAW;
    out.has_velocity = 0;
    for (int k = 0; k < n; ++k) {
      for (int a = 0; a < 3; ++a) out.positions[a * n + k] = m.p_C(a, k);
    }
    return true;
  }

 private:
  RgbdSim sim_;
  Frame frame_;
};

}  // namespace
}  // namespace clothmpc::rgbd_sim

CLOTHMPC_EXPORT_SENSOR(clothmpc::rgbd_sim::RgbdSimSensor, "sensor/rgbd_sim", "0.1.0",
                       "simulated Kinect (Embree ray casting, depth noise, dropouts, occluders) + "
                       "cloth segmentation: raw vision mesh in the camera frame",
                       ::clothmpc::rgbd_sim::Schema())
