// ROS 1 bags (librosbag_storage from Debian) of the authors' kind (data pack README §4):
// reading any topic by the definitions the bag embeds, importing a run into the canonical
// recording (core/recording), and writing a run with the same topics and types.
#ifndef CLOTHMPC_ROSBAG_IO_BAG_H_
#define CLOTHMPC_ROSBAG_IO_BAG_H_

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "clothmpc/recording/recording.h"

namespace clothmpc::rosbag_io {

struct BagTopic {
  std::string name, type;
  size_t count = 0;
};

struct BagMessage {
  int64_t bag_time_ns = 0;  ///< when the recorder received it
  nlohmann::json value;     ///< decoded by the connection's definition (MessageLayout)
};

/// Messages by topic, decoded to JSON by their definitions (field names as in the .msg; a
/// time is {"secs", "nsecs"}): a bag, or the data pack's CSV form of one (closed_loop_csv.h).
class MessageSource {
 public:
  virtual ~MessageSource() = default;
  virtual const std::vector<BagTopic>& topics() const = 0;
  /// Every message of `topic` in bag-time order. @throws InputError when one does not decode.
  virtual std::vector<BagMessage> Read(const std::string& topic) const = 0;
  /// The topic named `name`, else the only one whose last segment equals name's last
  /// segment (bags recorded under another namespace); "" when there is none.
  std::string Find(const std::string& name) const;
};

/// A bag opened for reading.
class BagReader final : public MessageSource {
 public:
  /// @throws InputError "FILE: ..." when it is not a readable ROS 1 bag.
  explicit BagReader(const std::filesystem::path& path);
  ~BagReader() override;
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  const std::vector<BagTopic>& topics() const override { return topics_; }
  std::vector<BagMessage> Read(const std::string& topic) const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::filesystem::path path_;
  std::vector<BagTopic> topics_;
};

/// What `clothmpc import --rosbag` does.
struct BagImportOptions {
  /// Where mesh.csv comes from: "auto" (state_SOM when the bag has it, else the raw mesh),
  /// "state_som" (the world-frame vision state, canonical order: what the B-SOM saw),
  /// "cloth_mesh" or "cloth_mesh_filtered" (the raw camera-frame mesh through the host's vision
  /// chain: reorder, NaN fill, camera -> world with the camera pose).
  std::string mesh_source = "auto";
  /// Topic overrides by role: mesh, mesh_filtered, state, tcp, joints, desired, camera_pose.
  std::map<std::string, std::string> topics;
  double width_m = 0.30;       ///< rigid piece, for the grasp from u_TCP
  double tcp_offset_m = 0.09;  ///< Δh
  /// T_WC for the raw mesh; default the last message on the camera pose topic.
  std::optional<Eigen::Isometry3d> camera_pose;
  /// state_SOM: keep consecutive identical states (the authors' node republishes the latest
  /// state every 50 ms with advancing stamps); default: keep the first of each.
  bool keep_duplicates = false;
  /// > 0: the mesh linearly resampled at this step (what `clothmpc diagnose` and `replay` need:
  /// a uniform step) from the first mesh at or after t0 to the last one before the command ends,
  /// and every time shifted so that frame 0 is at t = 0 (the tracks on the same clock; the TCP
  /// and joints kept from 1 s before the first frame to 1 s after the last).
  double resample_ts_s = 0.0;
  /// Resample at the command's median step (rounded to 1 ms): the run's Ts.
  bool resample_at_command_step = false;
};

struct BagImport {
  recording::Recording recording;  ///< mesh (world), grasp (from u_TCP), tcp (measured)
  std::optional<recording::Track> joints;  ///< q1..q7 [rad]
  nlohmann::json summary = nlohmann::json::object();  ///< topics used, counts, t0
};

/// Times are stamps relative to t0 = the first u_TCP stamp (the authors' step 0), else the
/// first measured TCP, else the first mesh. @throws InputError naming the bag and what is
/// missing (no mesh topic, no camera pose for a raw mesh, ...).
BagImport ImportBag(const std::filesystem::path& bag, const BagImportOptions& options);

/// The same from any message source; `label` names it in errors and in meta.json's source.
BagImport ImportMessages(const MessageSource& source, const std::string& label, const BagImportOptions& options);

/// What `clothmpc replay-closed-loop` needs of a run, in the data pack's layout of a closed-loop
/// run (data README §4), as CSV text by file name: "u_tcp.csv" (rec_ns, stamp_ns, seq, px..qw:
/// every commanded pose with its reception and header stamps and its orientation) and
/// "som_state_4x4.csv" (rec_ns, stamp_ns, seq, n_full, x0.., y.., z.., vx.., vy.., vz..: every
/// vision state with its reception and capture stamps; a finer nested mesh, such as the authors'
/// 13 x 13, by its 4 x 4 sub-mesh). Floats are written as their shortest decimal, as the pack
/// writes them; "settings.json" is the bag's /clothmpc/settings when it has them. A file is
/// missing when its topic is (or when the state mesh does not nest 4 x 4).
std::map<std::string, std::string> ReplayInputsCsv(const MessageSource& source, const BagImportOptions& options);

/// Writes the canonical recording and joints.csv (t_s, q1..q7) into `dir`.
void WriteBagImport(const std::filesystem::path& dir, const BagImport& import);

/// The last message on the camera pose topic of `bag` as T_WC. @throws InputError when absent.
Eigen::Isometry3d LastCameraPose(const std::filesystem::path& bag, const std::string& topic = "");

/// Writes a run as a bag with the authors' topics and types (docs/ros.md): ROS time = epoch + run time; header stamps as the authors' nodes set them (capture time
/// for meshes and vision states, the command's step time for u_TCP), bag time the moment the
/// host had the message. Messages are written as they come (any topic order).
class RunBagWriter {
 public:
  /// Opens `path` for writing (truncates). epoch_ns: ROS time of t = 0 [ns since the epoch].
  RunBagWriter(const std::filesystem::path& path, int64_t epoch_ns);
  ~RunBagWriter();
  RunBagWriter(const RunBagWriter&) = delete;
  RunBagWriter& operator=(const RunBagWriter&) = delete;

  /// /mpc_controller/camera_pose (geometry_msgs/Pose): T_WC.
  void CameraPose(double t_s, const Eigen::Isometry3d& X_WC);
  /// /mpc_controller/u_TCP (PoseStamped) and /iri_wam_controller/CartesianControllerNewGoal
  /// (cartesian_msgs/CartesianCommand, duration 0.01 s) at t_s: p [m], q (x, y, z, w).
  void DesiredTcp(double t_s, const double p[3], const double q[4]);
  /// /iri_wam_controller/libbarrett_link_tcp (PoseStamped).
  void ActualTcp(double t_s, const double p[3], const double q[4]);
  /// /joint_states (sensor_msgs/JointState, the authors' names).
  void Joints(double t_s, const double* q, int n);
  /// /cloth_segmentation/cloth_mesh (ClothMesh): a raw camera-frame mesh (3N, [x..; y..; z..]).
  void ClothMesh(double capture_s, double delivery_s, int n_rows, int n_cols, const double* positions);
  /// /mpc_controller/state_SOM (SOMstate): a world-frame state; velocities may be null (zero).
  void SomState(double capture_s, double delivery_s, int n_rows, int n_cols, const double* positions,
                const double* velocities);
  /// /clothmpc/settings (std_msgs/String): `settings`, a JSON object by config pointer, at t_s.
  void Settings(double t_s, const nlohmann::json& settings);
  /// Flushes and closes (the destructor does it too).
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace clothmpc::rosbag_io

#endif  // CLOTHMPC_ROSBAG_IO_BAG_H_
