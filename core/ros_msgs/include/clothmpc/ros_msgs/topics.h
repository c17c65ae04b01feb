// The topics of the authors' real setup (docs/method.md §2.3-2.5; data pack README §4), the
// defaults of robot/wam_ros, sensor/ros_mesh, clothmpc_wam_sim_node and the run bags.
#ifndef CLOTHMPC_ROS_MSGS_TOPICS_H_
#define CLOTHMPC_ROS_MSGS_TOPICS_H_

namespace clothmpc::ros_msgs {

/// geometry_msgs/PoseStamped: the MPC's desired TCP pose, world frame (mpc_rt_node u_TCP).
inline constexpr const char* kDesiredTcpTopic = "/mpc_controller/u_TCP";
/// cartesian_msgs/CartesianCommand: the same pose as the WAM Cartesian controller's goal.
inline constexpr const char* kCartesianGoalTopic = "/iri_wam_controller/CartesianControllerNewGoal";
/// geometry_msgs/PoseStamped: the measured TCP pose, world frame.
inline constexpr const char* kActualTcpTopic = "/iri_wam_controller/libbarrett_link_tcp";
/// sensor_msgs/JointState: the 7 WAM joints [rad].
inline constexpr const char* kJointStatesTopic = "/joint_states";
/// cloth_segmentation_msgs/ClothMesh: the raw vision mesh, camera frame.
inline constexpr const char* kClothMeshTopic = "/cloth_segmentation/cloth_mesh";
inline constexpr const char* kClothMeshFilteredTopic = "/cloth_segmentation/cloth_mesh_filtered";
/// mpc_vision/SOMstate: the vision state in world frame (update_som's output, the B-SOM input).
inline constexpr const char* kSomStateTopic = "/mpc_controller/state_SOM";
/// geometry_msgs/Pose: T_C^W from the calibration node.
inline constexpr const char* kCameraPoseTopic = "/mpc_controller/camera_pose";
/// geometry_msgs/PoseStamped (latched): the simulator node's true camera pose (not in the
/// authors' setup; for tests and for checking a calibration).
inline constexpr const char* kTrueCameraPoseTopic = "/clothmpc_sim/camera_pose_true";
/// clothmpc_msgs/SimStep (latched): clothmpc_wam_sim_node --mode lockstep's step barrier.
inline constexpr const char* kSimStepTopic = "/clothmpc_sim/step";
/// std_msgs/String, once per bag the project writes: a JSON object of the settings that a
/// replay of the bag needs, by config pointer ({"/controller/ts_s": 0.02, ...}); docs/recordings.md
/// "Replay of the real closed-loop runs".
inline constexpr const char* kSettingsTopic = "/clothmpc/settings";
/// The parameter robot/wam_ros sets at each reset: the ROS time of the run's t = 0, as
/// "sec.nsec" text (sensor/ros_mesh maps stamps with it).
inline constexpr const char* kRunEpochParam = "/clothmpc/run_epoch";

inline constexpr const char* kWorldFrame = "iri_wam_link_base";
inline constexpr const char* kCameraFrame = "camera_rgb_optical_frame";

/// The authors' joint names (iri_wam_description).
inline constexpr const char* kWamJointNames[7] = {"iri_wam_joint_1", "iri_wam_joint_2",
                                                  "iri_wam_joint_3", "iri_wam_joint_4",
                                                  "iri_wam_joint_5", "iri_wam_joint_6",
                                                  "iri_wam_joint_7"};

}  // namespace clothmpc::ros_msgs

#endif  // CLOTHMPC_ROS_MSGS_TOPICS_H_
