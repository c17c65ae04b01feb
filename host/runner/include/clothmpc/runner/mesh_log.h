// The mesh log of a run (/output/mesh_every_steps, docs/viewer.md "File format"): the SOM's
// nodes and the observer's estimate every few steps, and every vision mesh as the observer
// received it with its capture time, written to mesh_log.json beside log.csv. A separate file,
// so that log.csv and kpis.json stay the same whether meshes are logged or not.
#ifndef CLOTHMPC_RUNNER_MESH_LOG_H_
#define CLOTHMPC_RUNNER_MESH_LOG_H_

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/mesh/mesh.h"
#include "clothmpc/runner/run_result.h"

namespace clothmpc::runner {

/// The file name inside a run folder.
inline constexpr const char* kMeshLogFile = "mesh_log.json";
/// Its "format".
inline constexpr const char* kMeshLogFormat = "clothmpc-mesh-log/1";

/// One layer of the log: frames of one mesh size, positions float32, node-major
/// (x, y, z of node 0, then node 1, ...; canonical node order, world frame [m]).
struct MeshLayer {
  mesh::Grid grid;
  std::vector<double> t_s;        ///< the time each frame shows (vision: delivery at the host)
  std::vector<double> capture_s;  ///< vision only: when the camera saw it
  std::vector<float> positions;   ///< frames x nodes x 3
  int dropped = 0;                ///< frames of another size, not logged
  int num_frames() const { return static_cast<int>(t_s.size()); }
  /// Appends the positions block of a 6N (or 3N) SDK state [x..; y..; z..; ...].
  void Append(double t, const double* state, const mesh::Grid& g);
};

/// The whole log: what a run records and what `clothmpc view` reads back.
struct MeshLog {
  double ts_s = 0;
  int every_steps = 0;
  MeshLayer som, estimate, vision;
};

/// A tap that records the log and hands every hook on to `next` (the bag recorder, or none).
class MeshRecorder final : public ForwardingTap {
 public:
  /// @pre every_steps >= 1.
  MeshRecorder(int every_steps, double ts_s, RunTap* next);
  void WorldSample(double t_now_s, const clothmpc_measurement& m) override;
  void Cloth(int k, double t_s, const Eigen::VectorXd& som, const mesh::Grid& som_grid,
             const Eigen::VectorXd& estimate, const mesh::Grid& estimate_grid) override;
  const MeshLog& log() const { return log_; }

 private:
  MeshLog log_;
};

/// One layer as the log stores it (and `clothmpc view` embeds it): n_rows, n_cols, frames,
/// t_s, positions_f32 and, when `with_capture`, capture_s.
nlohmann::json LayerToJson(const MeshLayer& layer, bool with_capture);

/// The log as JSON text (docs/viewer.md "File format").
std::string MeshLogJson(const MeshLog& log);

/// Writes `dir`/mesh_log.json atomically.
void WriteMeshLog(const std::filesystem::path& dir, const MeshLog& log);

/// Reads a mesh_log.json. @throws InputError "FILE: /pointer ...: what is wrong" for another
/// format, a missing key or a positions block that does not hold frames x nodes x 3 floats.
MeshLog ReadMeshLog(const std::filesystem::path& file);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_MESH_LOG_H_
