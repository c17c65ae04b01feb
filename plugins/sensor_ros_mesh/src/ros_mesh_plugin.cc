// sensor/ros_mesh: the cloth mesh of a ROS 1 vision node (docs/ros.md),
// so that the host's vision chain and the B-SOM observer run on real feedback unchanged.
//   "message": "cloth_mesh"  cloth_segmentation_msgs/ClothMesh (x[], y[], z[] float32, size):
//                            the segmentation node's raw mesh, camera frame, its own order, NaN
//                            depth (CLOTHMPC_FRAME_CAMERA_RAW; the host reorders, fills and
//                            calibrates as the authors' update_som);
//   "message": "som_state"   mpc_vision/SOMstate (size, float32 states[6 n^2]): a world-frame
//                            state from an external update_som (CLOTHMPC_FRAME_WORLD, with
//                            velocities).
// The truth handed to Sense is not used (there is none on a real setup); Sense only fixes the
// run's time origin: the parameter robot/wam_ros publishes at its reset (/clothmpc/run_epoch),
// else ROS time minus the host's time at the first call. A measurement's capture time is its
// header stamp, its delivery time its reception, both in run time.
// "sync": "lockstep" (with robot/wam_ros "sync": "lockstep" and clothmpc_wam_sim_node --mode
// lockstep): the first poll of a step waits until the simulator's step barrier
// (clothmpc_msgs/SimStep) for that step is in and so is the last mesh it names; the meshes
// then count as delivered at the poll, as in process. Without it a mesh could still be on
// its way (another connection than the robot state's) and the run would differ.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include "cloth_segmentation_msgs/ClothMesh.h"
#include "clothmpc/ros_msgs/node.h"
#include "clothmpc/ros_msgs/topics.h"
#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"
#include "clothmpc_msgs/SimStep.h"
#include "mpc_vision/SOMstate.h"

namespace clothmpc::ros_mesh {
namespace {

constexpr const char* kName = "sensor/ros_mesh";

// The options of the component entry (the defaults of the topics and parameters are the
// ros_msgs constants that the other ROS nodes use).
const sdk::OptionTable& Table() {
  static const sdk::OptionTable table =
      sdk::OptionTable(kName)
          .Closed()
          .String("node_name", "clothmpc",
                  "ROS node name (the first ROS plug-in of the process names the node)")
          .Boolean("anonymous", true, "append a unique suffix to the node name")
          .Enum("message", "cloth_mesh", {"cloth_mesh", "som_state"},
                "cloth_mesh: cloth_segmentation_msgs/ClothMesh, the raw camera-frame mesh (the "
                "host's vision chain runs); som_state: mpc_vision/SOMstate, a world-frame state "
                "with velocities")
          .Schema({{"type", nullptr}})
          .String("topic", "",
                  "the topic; empty = /cloth_segmentation/cloth_mesh (cloth_mesh) or "
                  "/mpc_controller/state_SOM (som_state)")
          .Integer("n_rows", 10,
                   "mesh size the messages carry (size x size for ClothMesh); other sizes are "
                   "dropped and reported")
          .Min(2).Max(200)
          .Integer("n_cols", 0, "0 = n_rows")
          .Min(0).Max(200)
          .Integer("queue_size", 100, "meshes kept between polls (the oldest are dropped)")
          .Min(1).Max(10000)
          .String("epoch_param", ros_msgs::kRunEpochParam,
                  "parameter with the ROS time of t = 0 (robot/wam_ros sets it); empty or absent: "
                  "ROS time minus the host's time at the first sense")
          .Enum("sync", "free", {"free", "lockstep"},
                "free: report the meshes received so far (a real camera); lockstep: with "
                "clothmpc_wam_sim_node --mode lockstep, wait at each step for the simulator's "
                "step barrier and the last mesh it names, so nothing is late")
          .Schema({{"type", nullptr}})
          .String("step_topic", ros_msgs::kSimStepTopic,
                  "lockstep: clothmpc_msgs/SimStep, the simulator's step barrier")
          .Number("timeout_s", 5.0, "s",
                  "lockstep: the longest wait (wall clock) for a step's barrier and meshes; past "
                  "it the poll goes on without them, warns and counts")
          .Above(0).Max(600);
  return table;
}
struct Pending {
  ros::Time stamp;
  ros::Time received;  // ROS time at reception
  int n = 0;           // nodes
  std::vector<double> positions, velocities;  // 3N each ([x..; y..; z..])
};

class RosMeshSensor final : public sdk::Sensor {
 public:
  RosMeshSensor(const nlohmann::json& config, const sdk::Context& context)
      : RosMeshSensor(sdk::Entry(Table(), config), context, 0) {}

  RosMeshSensor(const sdk::Entry& c, const sdk::Context& /*context*/, int /*filled*/)
      : som_state_(c.String("message") == "som_state"),
        n_rows_(c.Integer("n_rows")),
        n_cols_(c.Integer("n_cols") > 0 ? c.Integer("n_cols") : n_rows_),
        queue_size_(c.Integer("queue_size")),
        epoch_param_(c.String("epoch_param")),
        lockstep_(c.String("sync") == "lockstep"),
        timeout_s_(c.Number("timeout_s")) {
    std::string topic = c.String("topic");
    if (topic.empty()) topic = som_state_ ? ros_msgs::kSomStateTopic : ros_msgs::kClothMeshTopic;
    nh_ = ros_msgs::NodeHandleOn(&queue_, c.String("node_name"), c.Boolean("anonymous"), kName);
    const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
    sub_ = som_state_ ? nh_->subscribe(topic, queue_size_, &RosMeshSensor::OnState, this, hints)
                      : nh_->subscribe(topic, queue_size_, &RosMeshSensor::OnMesh, this, hints);
    if (lockstep_) {
      const std::string step_topic = c.String("step_topic");
      if (step_topic.empty()) throw sdk::Error(std::string(kName) + ": step_topic must not be empty with sync lockstep");
      sub_step_ = nh_->subscribe(step_topic, 100, &RosMeshSensor::OnStep, this, hints);
    }
  }

  ~RosMeshSensor() override {
    if (barrier_timeouts_ > 0) {
      ROS_WARN_STREAM(kName << ": " << barrier_timeouts_ << " lockstep steps went on without their meshes");
    }
    sub_step_.shutdown();
    sub_.shutdown();
    nh_.reset();
  }

  clothmpc_sensor_info Info() const override {
    clothmpc_sensor_info info{};
    info.n_rows = n_rows_;
    info.n_cols = n_cols_;
    info.frame = som_state_ ? CLOTHMPC_FRAME_WORLD : CLOTHMPC_FRAME_CAMERA_RAW;
    return info;
  }

  void Sense(const clothmpc_cloth_view& truth, const clothmpc_pose* /*X_WT*/) override {
    if (!epoch_set_) SetEpoch(truth.t_s);
  }

  bool Poll(double t_now_s, clothmpc_measurement& out) override {
    if (!epoch_set_) SetEpoch(t_now_s);
    queue_.callAvailable();
    if (lockstep_ && t_now_s != barrier_t_s_) {
      WaitForStep(t_now_s);
      barrier_t_s_ = t_now_s;
    }
    while (!pending_.empty()) {
      Pending p = std::move(pending_.front());
      pending_.pop_front();
      const double capture = ros_msgs::SecondsSince(p.stamp, epoch_);
      // Meshes seen before the run started (a calibration, a driver that was already
      // publishing) are not part of it.
      if (capture < -1e-6) {
        ++before_run_;
        continue;
      }
      const int n = n_rows_ * n_cols_;
      if (out.capacity_nodes < static_cast<uint32_t>(n) || out.positions == nullptr ||
          (som_state_ && out.velocities == nullptr)) {
        throw sdk::Error("measurement buffer holds " +
                         std::to_string(out.capacity_nodes) + " nodes, need " + std::to_string(n));
      }
      out.capture_time_s = capture;
      // Lockstep: reception on sim time depends on which of /clock and the mesh came first;
      // the step's poll is the delivery, as in process.
      out.delivery_time_s = lockstep_ ? t_now_s : std::min(t_now_s, ros_msgs::SecondsSince(p.received, epoch_));
      out.n_rows = n_rows_;
      out.n_cols = n_cols_;
      out.frame = som_state_ ? CLOTHMPC_FRAME_WORLD : CLOTHMPC_FRAME_CAMERA_RAW;
      out.has_velocity = som_state_ ? 1 : 0;
      std::copy(p.positions.begin(), p.positions.end(), out.positions);
      if (som_state_) std::copy(p.velocities.begin(), p.velocities.end(), out.velocities);
      return true;
    }
    return false;
  }

 private:
  // The lockstep barrier of the step ending at t_now: the simulator's SimStep stamped there and
  // the last mesh it names (meshes captured before the run do not count: they are dropped).
  void WaitForStep(double t_now_s) {
    const ros::Time step_end = ros_msgs::AtRunTime(epoch_, t_now_s - 1e-6);
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                                  std::chrono::duration<double>(timeout_s_));
    while (true) {
      const bool step_in = have_step_ && step_stamp_ >= step_end;
      const bool meshes_in = step_in && (step_last_mesh_.isZero() ||
                                         ros_msgs::SecondsSince(step_last_mesh_, epoch_) < -1e-6 ||
                                         (have_mesh_ && newest_mesh_ >= step_last_mesh_));
      if (step_in && meshes_in) return;
      if (std::chrono::steady_clock::now() > give_up) {
        if (barrier_timeouts_++ == 0) {
          ROS_WARN_STREAM(kName << ": lockstep: " << (step_in ? "the last mesh of the step" : "the step barrier")
                                << " at t = " << t_now_s << " s did not arrive within timeout_s = " << timeout_s_
                                << " s on " << (step_in ? sub_.getTopic() : sub_step_.getTopic())
                                << "; going on without (the run is no longer in lockstep)");
        }
        return;
      }
      queue_.callAvailable(ros::WallDuration(0.0002));
    }
  }

  void OnStep(const clothmpc_msgs::SimStep::ConstPtr& m) {
    step_stamp_ = m->header.stamp;
    step_last_mesh_ = m->last_mesh_capture;
    have_step_ = true;
  }

  void SetEpoch(double t_host_s) {
    if (lockstep_ && !ros::Time::isSimTime()) {
      throw sdk::Error(std::string(kName) + ": sync = \"lockstep\" needs ROS sim time (clothmpc_wam_sim_node --mode "
                       "lockstep sets /use_sim_time before the run starts); with a real camera or a realtime "
                       "simulator use sync \"free\"");
    }
    std::string text;
    ros::Time e;
    const ros::Time fallback = ros_msgs::AtRunTime(ros::Time::now(), -t_host_s);
    if (!epoch_param_.empty() && ros::param::get(epoch_param_, text) && ros_msgs::ParseTimeText(text, &e) &&
        std::abs(ros_msgs::SecondsSince(e, fallback)) < 5.0) {
      epoch_ = e;
    } else {
      epoch_ = fallback;
    }
    epoch_set_ = true;
  }

  // A message of another size than configured is dropped, counted and reported once.
  bool SizeOk(bool ok, int size, size_t values, const char* what) {
    if (ok) return true;
    ++wrong_size_;
    if (!warned_size_) {
      ROS_WARN_STREAM(kName << ": dropping a " << what << " of size " << size << " with " << values
                            << " values on " << sub_.getTopic() << "; expected " << n_rows_ << " x " << n_cols_
                            << " nodes (n_rows, n_cols)");
      warned_size_ = true;
    }
    return false;
  }

  bool SizeMatches(int size) const { return size == 0 || (n_rows_ == n_cols_ ? size == n_rows_ : true); }

  void Push(Pending p) {
    p.received = ros::Time::now();
    pending_.push_back(std::move(p));
    while (static_cast<int>(pending_.size()) > queue_size_) pending_.pop_front();
  }

  // Every mesh that arrives counts for the lockstep barrier, also one dropped below.
  void Arrived(const ros::Time& stamp) {
    if (!have_mesh_ || stamp > newest_mesh_) newest_mesh_ = stamp;
    have_mesh_ = true;
  }

  void OnMesh(const cloth_segmentation_msgs::ClothMesh::ConstPtr& m) {
    Arrived(m->header.stamp);
    const size_t n = static_cast<size_t>(n_rows_) * n_cols_;
    if (!SizeOk(m->x.size() == n && m->y.size() == n && m->z.size() == n && SizeMatches(m->size), m->size,
                m->x.size(), "ClothMesh")) {
      return;
    }
    Pending p;
    p.stamp = m->header.stamp;
    p.n = static_cast<int>(m->x.size());
    p.positions.resize(3 * p.n);
    for (int k = 0; k < p.n; ++k) {
      p.positions[k] = m->x[k];
      p.positions[p.n + k] = m->y[k];
      p.positions[2 * p.n + k] = m->z[k];
    }
    Push(std::move(p));
  }

  void OnState(const mpc_vision::SOMstate::ConstPtr& m) {
    Arrived(m->header.stamp);
    const size_t n = static_cast<size_t>(n_rows_) * n_cols_;
    if (!SizeOk(m->states.size() == 6 * n && SizeMatches(m->size), m->size, m->states.size(), "SOMstate")) return;
    Pending p;
    p.stamp = m->header.stamp;
    p.n = static_cast<int>(n);
    p.positions.assign(m->states.begin(), m->states.begin() + 3 * n);
    p.velocities.assign(m->states.begin() + 3 * n, m->states.end());
    Push(std::move(p));
  }

  const bool som_state_;
  const int n_rows_, n_cols_, queue_size_;
  const std::string epoch_param_;
  const bool lockstep_;
  const double timeout_s_;
  ros::CallbackQueue queue_;
  std::unique_ptr<ros::NodeHandle> nh_;
  ros::Subscriber sub_, sub_step_;
  bool have_step_ = false, have_mesh_ = false;
  ros::Time step_stamp_, step_last_mesh_, newest_mesh_;
  double barrier_t_s_ = -1.0;
  int barrier_timeouts_ = 0;
  std::deque<Pending> pending_;
  ros::Time epoch_;
  bool epoch_set_ = false;
  bool warned_size_ = false;
  int before_run_ = 0, wrong_size_ = 0;
};

}  // namespace
}  // namespace clothmpc::ros_mesh

CLOTHMPC_EXPORT_SENSOR(clothmpc::ros_mesh::RosMeshSensor, "sensor/ros_mesh", "0.1.0",
                       "the cloth mesh of a ROS 1 vision node (cloth_segmentation_msgs/ClothMesh, camera frame; "
                       "or mpc_vision/SOMstate, world frame) for the host's vision chain and observer",
                       ::clothmpc::ros_mesh::Table().schema_text())
