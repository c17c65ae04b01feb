// The cloth for RViz (docs/viewer.md "RViz"): one visualization_msgs/MarkerArray per step on
// kMarkersTopic, world frame, a namespace per layer, so that RViz (configs/ros/clothmpc.rviz)
// shows and hides them one by one. Shared by clothmpc_wam_sim_node, robot/wam_ros and
// `clothmpc view --ros`, so that the three draw the same things the same way.
#ifndef CLOTHMPC_ROS_MSGS_MARKERS_H_
#define CLOTHMPC_ROS_MSGS_MARKERS_H_

#include <string>
#include <vector>

#include <geometry_msgs/Point.h>
#include <ros/time.h>
#include <visualization_msgs/MarkerArray.h>

#include "clothmpc/ros_msgs/topics.h"

namespace clothmpc::ros_msgs {

/// visualization_msgs/MarkerArray: the cloth, the reference, the estimate, the TCP frame.
inline constexpr const char* kMarkersTopic = "/clothmpc/markers";

/// Marker namespaces (the layers).
inline constexpr const char* kClothNs = "cloth";        ///< TRIANGLE_LIST of the SOM's (or measured) mesh
inline constexpr const char* kReferenceNs = "reference";  ///< POINTS: the reference's lower corners
inline constexpr const char* kEstimateNs = "estimate";    ///< POINTS: the observer's estimate, every node
inline constexpr const char* kTcpNs = "tcp";              ///< ARROW x3: the TCP frame (x red, y green, z blue)

/// A marker of `ns` in the world frame, stamped `stamp`, identity pose, opaque `rgb`.
inline visualization_msgs::Marker MakeMarker(const std::string& ns, int id, int type, const ros::Time& stamp,
                                             float r, float g, float b) {
  visualization_msgs::Marker m;
  m.header.frame_id = kWorldFrame;
  m.header.stamp = stamp;
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = 1.0;
  m.color.r = r;
  m.color.g = g;
  m.color.b = b;
  m.color.a = 1.0f;
  return m;
}

inline geometry_msgs::Point MakePoint(double x, double y, double z) {
  geometry_msgs::Point p;
  p.x = x;
  p.y = y;
  p.z = z;
  return p;
}

/// The cloth as a TRIANGLE_LIST: two triangles per cell of the n_rows x n_cols mesh, positions
/// `p` in the SDK layout [x..; y..; z..] (canonical node order, world frame [m]).
inline visualization_msgs::Marker ClothMarker(const double* p, int n_rows, int n_cols, const ros::Time& stamp) {
  visualization_msgs::Marker m = MakeMarker(kClothNs, 0, visualization_msgs::Marker::TRIANGLE_LIST, stamp, 0.56f, 0.71f, 0.89f);
  const int n = n_rows * n_cols;
  auto node = [&](int k) { return MakePoint(p[k], p[n + k], p[2 * n + k]); };
  for (int r = 0; r + 1 < n_rows; ++r) {
    for (int c = 0; c + 1 < n_cols; ++c) {
      const int a = r * n_cols + c, b = a + 1, d = a + n_cols, e = d + 1;
      for (int k : {a, b, e, a, e, d}) m.points.push_back(node(k));
    }
  }
  return m;
}

/// Points of `ns` (size `size_m`) at `xyz`, three coordinates per point.
inline visualization_msgs::Marker PointsMarker(const std::string& ns, const std::vector<double>& xyz, double size_m,
                                               const ros::Time& stamp, float r, float g, float b) {
  visualization_msgs::Marker m = MakeMarker(ns, 0, visualization_msgs::Marker::POINTS, stamp, r, g, b);
  m.scale.x = m.scale.y = size_m;
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) m.points.push_back(MakePoint(xyz[i], xyz[i + 1], xyz[i + 2]));
  return m;
}

/// The TCP frame: three arrows of `length_m` along the pose's axes, from position p_W and unit
/// quaternion q_xyzw (ROS order).
inline std::vector<visualization_msgs::Marker> TcpFrameMarkers(const double p_W[3], const double q_xyzw[4], double length_m,
                                                               const ros::Time& stamp) {
  const double x = q_xyzw[0], y = q_xyzw[1], z = q_xyzw[2], w = q_xyzw[3];
  // The rotation's columns (the frame's axes in world).
  const double axes[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)},
                             {2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)},
                             {2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)}};
  std::vector<visualization_msgs::Marker> out;
  for (int a = 0; a < 3; ++a) {
    visualization_msgs::Marker m = MakeMarker(kTcpNs, a, visualization_msgs::Marker::ARROW, stamp, a == 0, a == 1, a == 2);
    m.scale.x = 0.006;  // shaft diameter
    m.scale.y = 0.012;  // head diameter
    m.scale.z = 0.02;   // head length
    m.points.push_back(MakePoint(p_W[0], p_W[1], p_W[2]));
    m.points.push_back(MakePoint(p_W[0] + length_m * axes[a][0], p_W[1] + length_m * axes[a][1], p_W[2] + length_m * axes[a][2]));
    out.push_back(m);
  }
  return out;
}

}  // namespace clothmpc::ros_msgs

#endif  // CLOTHMPC_ROS_MSGS_MARKERS_H_
