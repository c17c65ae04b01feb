// The data pack's closed-loop runs (data README §4: closed_loop/<session>/<experiment>/*.csv,
// each CSV one topic of the authors' bag) as a message source, so that `clothmpc import
// --closed-loop RUN_DIR` gives exactly what importing the bag they came from gives.
#ifndef CLOTHMPC_ROSBAG_IO_CLOSED_LOOP_CSV_H_
#define CLOTHMPC_ROSBAG_IO_CLOSED_LOOP_CSV_H_

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "clothmpc/rosbag_io/bag.h"

namespace clothmpc::rosbag_io {

/// The CSVs of one closed-loop run under the authors' topic names and types:
///   u_tcp.csv                -> /mpc_controller/u_TCP (geometry_msgs/PoseStamped)
///   tcp.csv                  -> /iri_wam_controller/libbarrett_link_tcp (PoseStamped)
///   joints.csv               -> /joint_states (sensor_msgs/JointState)
///   som_state_4x4.csv        -> /mpc_controller/state_SOM (mpc_vision/SOMstate, size 4)
///   mesh_camera.csv          -> /cloth_segmentation/cloth_mesh (ClothMesh)
///   mesh_filtered_camera.csv -> /cloth_segmentation/cloth_mesh_filtered (ClothMesh)
///   camera_pose.csv          -> /mpc_controller/camera_pose (geometry_msgs/Pose, no header)
/// Missing files are missing topics. rec_ns is the bag time, stamp_ns the header stamp (both
/// read as int64); the mesh and state values are rounded to float32, as in the messages.
class ClosedLoopCsvSource final : public MessageSource {
 public:
  /// @throws InputError "DIR: ..." when DIR holds none of the files, "FILE:LINE: ..." for a
  /// malformed row (wrong column count, a non-number, a stamp that is not an integer).
  explicit ClosedLoopCsvSource(const std::filesystem::path& dir);

  const std::vector<BagTopic>& topics() const override { return topics_; }
  std::vector<BagMessage> Read(const std::string& topic) const override;

 private:
  std::vector<BagTopic> topics_;
  std::map<std::string, std::vector<BagMessage>> messages_;
};

}  // namespace clothmpc::rosbag_io

#endif  // CLOTHMPC_ROSBAG_IO_CLOSED_LOOP_CSV_H_
