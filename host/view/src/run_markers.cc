#include "clothmpc/view/run_markers.h"

#include <algorithm>
#include <vector>

#include <ros/ros.h>

#include "clothmpc/common/error.h"
#include "clothmpc/ros_msgs/markers.h"

namespace clothmpc::view {

struct RunMarkers::Ros {
  ros::NodeHandle nh;
  ros::Publisher pub;
};

RunMarkers::RunMarkers(const reference::Trajectory& reference, runner::RunTap* next)
    : runner::ForwardingTap(next), reference_(reference) {
  if (!ros::isInitialized()) throw RuntimeError("the run's markers need roscpp, which robot/wam_ros starts; it has not");
  ros_ = std::make_unique<Ros>();
  ros_->pub = ros_->nh.advertise<visualization_msgs::MarkerArray>(ros_msgs::kMarkersTopic, 10);
}

RunMarkers::~RunMarkers() = default;

void RunMarkers::RobotState(double t_s, const clothmpc_robot_state& state) {
  tcp_ = state.X_WT;
  runner::ForwardingTap::RobotState(t_s, state);
}

void RunMarkers::Cloth(int k, double t_s, const Eigen::VectorXd& som, const mesh::Grid& som_grid,
                       const Eigen::VectorXd& estimate, const mesh::Grid& estimate_grid) {
  if (ros_->pub.getNumSubscribers() > 0) {
    const ros::Time stamp = ros::Time::now();
    visualization_msgs::MarkerArray a;
    const int n = estimate_grid.num_nodes();
    std::vector<double> xyz;
    for (int i = 0; i < n; ++i) {
      for (int ax = 0; ax < 3; ++ax) xyz.push_back(estimate[ax * n + i]);
    }
    a.markers.push_back(ros_msgs::PointsMarker(ros_msgs::kEstimateNs, xyz, 0.01, stamp, 0.1f, 0.62f, 0.1f));
    // The reference the step was controlled to (the row log.csv pairs with the state after it).
    const reference::Row& r = reference_.rows[std::min(k + 1, reference_.size() - 1)];
    a.markers.push_back(ros_msgs::PointsMarker(ros_msgs::kReferenceNs, {r[0], r[2], r[4], r[1], r[3], r[5]}, 0.015, stamp, 0, 0, 0));
    for (const visualization_msgs::Marker& m : ros_msgs::TcpFrameMarkers(tcp_.p_W, tcp_.q_xyzw, 0.08, stamp)) a.markers.push_back(m);
    ros_->pub.publish(a);
  }
  runner::ForwardingTap::Cloth(k, t_s, som, som_grid, estimate, estimate_grid);
}

}  // namespace clothmpc::view
