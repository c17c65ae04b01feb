// A run folder onto the marker topic at real time: log.csv's rows (reference, TCP, estimate
// corners) and mesh_log.json's meshes (the SOM as the cloth, the estimate's nodes).
#include "clothmpc/view/ros_player.h"

#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <ros/ros.h>

#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/interrupt.h"
#include "clothmpc/ros_msgs/markers.h"
#include "clothmpc/ros_msgs/node.h"
#include "clothmpc/runner/mesh_log.h"

namespace clothmpc::view {
namespace fs = std::filesystem;

namespace {

// Column indices of log.csv by name.
struct LogColumns {
  size_t t = 0, ref = 0, est = 0, tcp = 0;  // ref_xL_m.., est_xL_m.., tcp_act_x_m..
  explicit LogColumns(const NumericTable& log, const fs::path& file) {
    auto at = [&](const std::string& name) {
      for (size_t i = 0; i < log.header.size(); ++i) {
        if (log.header[i] == name) return i;
      }
      throw InputError(file.string() + ":1: no column \"" + name + "\"; is it a clothmpc run's log?");
    };
    t = at("t_s");
    ref = at("ref_xL_m");
    est = at("est_xL_m");
    tcp = at("tcp_act_x_m");
  }
};

// Both lower corners of the interleaved [xL xR yL yR zL zR] block at `first` as x, y, z twice.
std::vector<double> Corners(const std::vector<double>& row, size_t first) {
  return {row[first], row[first + 2], row[first + 4], row[first + 1], row[first + 3], row[first + 5]};
}

// The last frame of `layer` at or before t (0 before the first).
int FrameAt(const runner::MeshLayer& layer, double t) {
  int f = 0;
  while (f + 1 < layer.num_frames() && layer.t_s[static_cast<size_t>(f + 1)] <= t + 1e-9) ++f;
  return f;
}

std::vector<double> Blocks(const runner::MeshLayer& layer, int f) {
  const size_t n = static_cast<size_t>(layer.grid.num_nodes());
  std::vector<double> p(3 * n);
  for (size_t i = 0; i < n; ++i) {
    for (size_t a = 0; a < 3; ++a) p[a * n + i] = layer.positions[(static_cast<size_t>(f) * n + i) * 3 + a];
  }
  return p;
}

visualization_msgs::MarkerArray Markers(const std::vector<double>& row, const LogColumns& c, const runner::MeshLog* meshes,
                                        const ros::Time& stamp) {
  visualization_msgs::MarkerArray out;
  const double t = row[c.t];
  std::vector<double> estimate = Corners(row, c.est);
  if (meshes != nullptr && meshes->som.num_frames() > 0) {
    const std::vector<double> p = Blocks(meshes->som, FrameAt(meshes->som, t));
    out.markers.push_back(ros_msgs::ClothMarker(p.data(), meshes->som.grid.n_rows, meshes->som.grid.n_cols, stamp));
  }
  if (meshes != nullptr && meshes->estimate.num_frames() > 0) {
    estimate.clear();
    const int f = FrameAt(meshes->estimate, t);
    const size_t n = static_cast<size_t>(meshes->estimate.grid.num_nodes());
    for (size_t i = 0; i < 3 * n; ++i) estimate.push_back(meshes->estimate.positions[static_cast<size_t>(f) * 3 * n + i]);
  }
  out.markers.push_back(ros_msgs::PointsMarker(ros_msgs::kReferenceNs, Corners(row, c.ref), 0.015, stamp, 0, 0, 0));
  out.markers.push_back(ros_msgs::PointsMarker(ros_msgs::kEstimateNs, estimate, 0.01, stamp, 0.1f, 0.62f, 0.1f));
  const double p[3] = {row[c.tcp], row[c.tcp + 1], row[c.tcp + 2]};
  const double q[4] = {row[c.tcp + 3], row[c.tcp + 4], row[c.tcp + 5], row[c.tcp + 6]};
  for (const visualization_msgs::Marker& m : ros_msgs::TcpFrameMarkers(p, q, 0.08, stamp)) out.markers.push_back(m);
  return out;
}

}  // namespace

int PlayRunOnRos(const fs::path& dir, const RosPlayOptions& options) {
  CsvOptions csv;
  csv.has_header = true;
  csv.allow_nan = true;
  const NumericTable log = ReadNumericCsv(dir / "log.csv", csv);
  const LogColumns columns(log, dir / "log.csv");
  runner::MeshLog meshes;
  const bool have_meshes = fs::exists(dir / runner::kMeshLogFile);
  if (have_meshes) meshes = runner::ReadMeshLog(dir / runner::kMeshLogFile);
  try {
    ros_msgs::InitOnce("clothmpc_view", true, "clothmpc view --ros");
  } catch (const std::runtime_error& e) {
    throw RuntimeError(e.what());
  }
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<visualization_msgs::MarkerArray>(ros_msgs::kMarkersTopic, 10);
  InstallInterruptHandlers();
  using Clock = std::chrono::steady_clock;
  // A message published before a subscriber's connection is up is lost: wait a little for one.
  const Clock::time_point wait_end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                        std::chrono::duration<double>(options.wait_for_subscriber_s));
  while (pub.getNumSubscribers() == 0 && Clock::now() < wait_end && InterruptSignal() == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::printf("clothmpc view --ros: playing %s (%zu rows%s) on %s\n", dir.string().c_str(), log.rows.size(),
              have_meshes ? ", meshes" : ", no mesh_log.json: no cloth", ros_msgs::kMarkersTopic);
  std::fflush(stdout);
  const Clock::time_point start = Clock::now();
  const double t0 = log.rows.front()[columns.t];
  for (const std::vector<double>& row : log.rows) {
    const double due_s = (row[columns.t] - t0) / options.speed;
    std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(due_s)));
    if (InterruptSignal() != 0 || !ros::ok()) break;
    pub.publish(Markers(row, columns, have_meshes ? &meshes : nullptr, ros::Time::now()));
  }
  // Give the last messages time to leave before the node shuts down.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const int signal = InterruptSignal();
  return signal != 0 ? 128 + signal : 0;
}

}  // namespace clothmpc::view
