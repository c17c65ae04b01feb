#include "clothmpc/runner/feedback.h"

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "clothmpc/common/error.h"
#include "clothmpc/config/schema.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/vision/vision.h"

namespace clothmpc::runner {
namespace {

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

}  // namespace

clothmpc_measurement MeasurementBuffer::View() {
  clothmpc_measurement m{};
  m.struct_size = sizeof(m);
  m.positions = positions_.data();
  m.velocities = velocities_.data();
  m.capacity_nodes = static_cast<uint32_t>(positions_.size() / 3);
  return m;
}

Feedback::Feedback(Experiment& ex, const Eigen::VectorXd& x_som0, const mesh::Grid& som_grid,
                   const clothmpc_robot_command& init, double tcp_offset_m, RunTap* tap)
    : ex_(ex), tap_(tap) {
  // The estimate's size: the observer's own (B-SOM), else the sensor's, else the SOM's.
  const clothmpc_observer_info& oi = ex.observer->info();
  const clothmpc_sensor_info& si = ex.sensor->info();
  grid_ = oi.n_rows > 0   ? mesh::Grid{oi.n_rows, oi.n_cols}
          : si.n_rows > 0 ? mesh::Grid{si.n_rows, si.n_cols}
                          : som_grid;
  estimator_ = oi.role == CLOTHMPC_OBSERVER_ESTIMATOR;
  Eigen::VectorXd est0 = mesh::ToGrid(x_som0, som_grid, grid_);
  const int ne = grid_.num_nodes();
  for (int a = 0; a < 3; ++a) {
    est0.segment(a * ne, ne).array() += ex.spec.disturbances.observer_offset_m[a];
  }
  ex.observer->Reset(est0, grid_.n_rows, grid_.n_cols, 0.0);
  const int meas_nodes = si.n_rows > 0 ? si.n_rows * si.n_cols : som_grid.num_nodes();
  sensed_ = MeasurementBuffer(meas_nodes);
  world_ = MeasurementBuffer(meas_nodes);
  filtered_ = MeasurementBuffer(meas_nodes);
  if (si.frame != CLOTHMPC_FRAME_WORLD) SetUpVision(x_som0, som_grid, init, tcp_offset_m);
}

Feedback::~Feedback() = default;

void Feedback::Predict(const clothmpc_grasp& grasp, double t_s) { ex_.observer->Predict(grasp, t_s); }

Eigen::VectorXd Feedback::Estimate() const { return ex_.observer->Estimate(grid_.state_size()); }

// The camera's pose for the vision chain (docs/simulation.md): given, the authors' default,
// or calibrated as their calibration node does, from a second instance of the same sensor
// (without the disturbance schedule) looking at the cloth hanging at its start pose while
// the robot holds it, for /vision/calibration/duration_s.
void Feedback::SetUpVision(const Eigen::VectorXd& x_som0, const mesh::Grid& som_grid,
                           const clothmpc_robot_command& init, double tcp_offset_m) {
  const VisionSpec& vs = ex_.spec.vision;
  vision::VisionChainOptions o;
  o.calibration.gate = vs.calibration_gate;
  o.calibration.orthonormalise = vs.calibration_orthonormalise;
  o.tcp.tcp_offset_m = tcp_offset_m;
  o.tcp.offset_axis = vs.offset_along_cloth_z ? vision::OffsetAxis::kClothZ : vision::OffsetAxis::kCameraY;
  nlohmann::json info = {{"camera_pose", vs.camera_pose_as_given}};
  if (vs.camera_pose == VisionSpec::CameraPose::kGiven) {
    o.T_WC = vs.T_WC_given;
  } else if (vs.camera_pose == VisionSpec::CameraPose::kDefault) {
    o.T_WC = vision::DefaultT_WC();
  }
  vision_ = std::make_unique<vision::VisionChain>(o);
  if (vs.camera_pose == VisionSpec::CameraPose::kCalibrate) {
    nlohmann::json entry = ex_.spec.components.sensor;
    entry.erase("occluders");
    nlohmann::json context = ex_.context;
    context["role"] = "calibration";
    context["seed"] = ex_.spec.seed * 1000003ull + 7ull;
    auto camera = loader::Create<loader::SensorComponent>(ex_.cfg.registry, CLOTHMPC_KIND_SENSOR,
                                                          entry, context, ex_.host->api());
    const double duration = vs.calibration_duration_s;
    const int steps = static_cast<int>(std::ceil(duration / ex_.ts_s - 1e-9));
    ex_.robot->Reset(init);
    int accepted = 0, rejected = 0, unusable = 0;
    for (int k = 0; k <= steps; ++k) {
      const clothmpc_robot_state rs = ex_.robot->State();
      clothmpc_cloth_view view{};
      view.struct_size = sizeof(view);
      view.n_rows = som_grid.n_rows;
      view.n_cols = som_grid.n_cols;
      view.state = x_som0.data();
      view.t_s = k * ex_.ts_s;
      camera->Sense(view, &rs.X_WT);
      while (true) {
        clothmpc_measurement m = sensed_.View();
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
  vision_info_ = info;
  if (tap_ != nullptr) tap_->CameraPose(Eigen::Isometry3d(vision_->camera_pose()));
}

// docs/architecture.md, steps 6-7: each sample of the sensor, a camera's through the vision
// chain, corrected into the observer.
int Feedback::Correct(Plant& plant, double t_next, KpiAccumulator& kpis) {
  int last = -1;
  while (true) {
    clothmpc_measurement m = sensed_.View();
    if (!plant.Poll(t_next, m)) break;
    if (tap_ != nullptr) tap_->Measurement(t_next, m);
    clothmpc_measurement world{};
    const clothmpc_measurement* feed = &m;
    if (vision_) {
      // The authors' update_som: reorder, fill, camera -> world, velocity.
      const vision::VisionSample vs = vision_->Process(m);
      if (!vs.usable) {
        kpis.AddVisionUnusable();
        last = CLOTHMPC_FEEDBACK_INVALID;
        continue;
      }
      world = world_.View();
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
      if (tap_ != nullptr) tap_->WorldSample(t_next, *feed);
    }
    clothmpc_measurement f = filtered_.View();
    last = ex_.observer->Correct(*feed, t_next, &f);
    kpis.AddFeedback(last);
  }
  return last;
}

}  // namespace clothmpc::runner
