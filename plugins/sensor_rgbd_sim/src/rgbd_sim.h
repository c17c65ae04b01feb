// sensor/rgbd_sim: a simulated Kinect looking at the true cloth, followed by the cloth
// segmentation node that turns each published frame into a mesh of nodes in the camera frame
// (the paper's Vision Node, Sec. IV; docs/method.md §2.5). What it publishes is the raw vision
// mesh (CLOTHMPC_FRAME_CAMERA_RAW); the host's core/vision chain does the rest.
#ifndef CLOTHMPC_RGBD_SIM_RGBD_SIM_H_
#define CLOTHMPC_RGBD_SIM_RGBD_SIM_H_

#include <cstdint>
#include <deque>
#include <limits>
#include <future>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "camera.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/sdk/abi.h"
#include "embree_renderer.h"
#include "grid_recovery.h"

namespace clothmpc::rgbd_sim {

/// A person (or anything) between the camera and the cloth: an axis-aligned box in world
/// moving linearly from center_start_m to center_end_m over [t_start_s, t_end_s], absent
/// outside that window (paper Sec. V-E, "Blocking the camera").
struct Occluder {
  double t_start_s = 0.0, t_end_s = 0.0;
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d center_start_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d center_end_m = Eigen::Vector3d::Zero();

  bool ActiveAt(double t_s) const { return t_s >= t_start_s && t_s <= t_end_s; }
  Eigen::Vector3d CenterAt(double t_s) const;
};

/// Everything the component entry sets (see Schema() for meanings and units).
struct Options {
  Intrinsics camera;
  /// X_WC: pose of the camera optical frame in world. Default: the authors' T_RC.
  Eigen::Vector3d camera_position_m{0.1, -1.4, 0.2};
  Eigen::Matrix3d camera_rotation = (Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished();
  double frame_rate_hz = 30.0;
  double frame_phase_s = 0.0;
  double publish_rate_hz = 10.0;
  double publish_phase_s = 0.0;
  double latency_s = 0.1;
  bool noise = true;
  double depth_sigma_a_m = 0.0;
  double depth_sigma_b_per_m = 1.42e-3;
  double dropout_probability = 0.0;
  int n_rows = 0;  ///< 0 = the cloth's
  int n_cols = 0;  ///< 0 = n_rows (or the cloth's when both are 0)
  int depth_window_half_px = 2;
  int segmentation_erosion_px = 0;  ///< the mask's outline lost (grid_recovery.h ErodeClothMask)
  /// The mesh's header stamp: its acquisition time (the paper's vision node) or the time it is
  /// published (the authors' segmentation node as recorded: stamp = reception in every mesh of
  /// the pack's closed-loop runs), which the host then takes for the capture time.
  bool stamp_at_publish = false;
  /// The segmentation's wander: every published mesh moved as a whole by an offset (camera
  /// frame, σ per axis) that follows a first-order Gauss-Markov process in time with this
  /// correlation time (0: independent per mesh). Default none.
  Eigen::Vector3d segmentation_wander_m = Eigen::Vector3d::Zero();
  double segmentation_wander_correlation_s = 0.0;
  int roi_margin_px = 4;
  int ray_packet = 16;
  std::vector<Occluder> occluders;

  Eigen::Isometry3d X_WC() const;
};

/// The JSON schema of the component entry, generated from its option table (defaults: Options{}).
const char* Schema();

/// Reads and checks a component entry. @throws std::runtime_error (sdk::Error in the plug-in)
/// naming the key, the value and what is allowed; unknown keys are errors.
Options ParseOptions(const nlohmann::json& entry);

/// One published frame.
struct Frame {
  double capture_time_s = 0.0;
  double delivery_time_s = 0.0;
  double stamp_s = 0.0;  ///< the header stamp: capture_time_s, or delivery_time_s (stamp_at_publish)
  RecoveredMesh mesh;
};

/// The camera + segmentation node with its clocks.
///
/// Clocks: camera frame m is acquired at t_m = frame_phase_s + m / frame_rate_hz; the vision
/// node wakes at t_l = publish_phase_s + l / publish_rate_hz and takes the newest frame with
/// t_m <= t_l; the result is delivered at t_m + latency_s (capture_time_s = t_m, the
/// acquisition time the B-SOM delay must use). Only frames that will be published are
/// ray-cast. Frames before the first Sense are skipped (the camera starts with the run).
///
/// Quantisation to control steps: the truth arrives at the control steps only (Sense at
/// t_k = k T_s); a frame at t_m in (t_{k-1}, t_k] is rendered when the truth at t_k arrives,
/// from the node positions interpolated linearly between the two truths at t_m (exact for
/// the straight-line motion within a step, O(a T_s^2 / 8) otherwise: 0.05 mm at 1 m/s^2 and
/// T_s 20 ms), so capture times lie exactly on the camera clock. Poll hands a frame over at
/// the first poll with t_now >= delivery_time_s (the host polls at control steps, so it
/// receives it up to one T_s after delivery_time_s; the stamps stay exact).
///
/// Sense hands each frame's ray casting and segmentation to a worker thread and returns
/// (frames are rendered one after another, in capture order, from the one seeded generator,
/// so every frame is the same as when rendered in place); Poll waits for the frame it hands
/// over. A frame is delivered latency_s after its capture, so the loop's next steps run
/// while it renders, as with the real camera.
class RgbdSim {
 public:
  RgbdSim(const Options& options, uint64_t seed);
  ~RgbdSim();
  RgbdSim(const RgbdSim&) = delete;  // pending renders refer to this object
  RgbdSim& operator=(const RgbdSim&) = delete;

  const Options& options() const { return options_; }
  const Eigen::Isometry3d& X_WC() const { return X_WC_; }

  /// The truth (6N world state of `grid`) at time t_s; renders every published frame in
  /// (previous t, t_s].
  void Sense(const mesh::Grid& grid, const double* state, double t_s);
  /// Pops the oldest frame with delivery_time_s <= t_now_s.
  bool Poll(double t_now_s, Frame& frame);
  /// Renders one frame now: cloth node positions p_W (3 x N world, canonical order of `grid`)
  /// at time t_s (for the occluders). Used by Sense and by the benchmark.
  RecoveredMesh Capture(const mesh::Grid& grid, const Eigen::Matrix3Xd& p_W, double t_s);
  /// The last rendered image (for tests; waits for pending renders).
  const DepthImage& image() const {
    Wait();
    return image_;
  }
  /// Frame m's acquisition time.
  double FrameTime(long m) const;
  /// True when frame m is the newest one at some publication time.
  bool IsPublished(long m) const;
  size_t pending() const { return queue_.size(); }

 private:
  struct PendingFrame {
    double capture_time_s = 0.0;
    double delivery_time_s = 0.0;
    std::shared_future<RecoveredMesh> mesh;
  };
  RecoveredMesh Render(const mesh::Grid& grid, const Eigen::Matrix3Xd& p_W, double t_s);
  void Wait() const;

  Options options_;
  Eigen::Isometry3d X_WC_, X_CW_;
  std::mt19937_64 rng_;
  std::mt19937_64 wander_rng_;  // its own stream: the depth noise is the same with or without it
  Eigen::Vector3d wander_ = Eigen::Vector3d::Zero();
  double wander_t_s_ = std::numeric_limits<double>::quiet_NaN();
  std::unique_ptr<EmbreeRenderer> renderer_;
  mesh::Grid renderer_grid_;
  DepthImage image_;
  bool have_previous_ = false;
  double previous_t_s_ = 0.0;
  mesh::Grid previous_grid_;
  Eigen::Matrix3Xd previous_p_W_;
  long next_frame_ = 0;
  std::deque<PendingFrame> queue_;
  std::shared_future<RecoveredMesh> last_render_;  // the newest render handed to a worker
};

}  // namespace clothmpc::rgbd_sim

#endif  // CLOTHMPC_RGBD_SIM_RGBD_SIM_H_
