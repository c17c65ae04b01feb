#include "clothmpc/runner/mesh_log.h"

#include <fstream>
#include <sstream>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/base64.h"
#include "clothmpc/common/error.h"

namespace clothmpc::runner {
namespace fs = std::filesystem;
using nlohmann::json;

void MeshLayer::Append(double t, const double* state, const mesh::Grid& g) {
  if (grid.num_nodes() == 0) grid = g;
  if (!(grid == g)) {
    ++dropped;
    return;
  }
  const int n = g.num_nodes();
  t_s.push_back(t);
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) positions.push_back(static_cast<float>(state[a * n + i]));
  }
}

MeshRecorder::MeshRecorder(int every_steps, double ts_s, RunTap* next) : ForwardingTap(next) {
  log_.every_steps = every_steps;
  log_.ts_s = ts_s;
}

void MeshRecorder::WorldSample(double t_now_s, const clothmpc_measurement& m) {
  // Every sample, whatever the step rate: the camera's 10 Hz is what the viewer shows as it was.
  const int before = log_.vision.num_frames();
  log_.vision.Append(t_now_s, m.positions, {m.n_rows, m.n_cols});
  if (log_.vision.num_frames() > before) log_.vision.capture_s.push_back(m.capture_time_s);
  ForwardingTap::WorldSample(t_now_s, m);
}

void MeshRecorder::Cloth(int k, double t_s, const Eigen::VectorXd& som, const mesh::Grid& som_grid,
                         const Eigen::VectorXd& estimate, const mesh::Grid& estimate_grid) {
  if (k % log_.every_steps == 0) {
    log_.som.Append(t_s, som.data(), som_grid);
    log_.estimate.Append(t_s, estimate.data(), estimate_grid);
  }
  ForwardingTap::Cloth(k, t_s, som, som_grid, estimate, estimate_grid);
}

json LayerToJson(const MeshLayer& l, bool with_capture) {
  json j = {{"n_rows", l.grid.n_rows}, {"n_cols", l.grid.n_cols}, {"frames", l.num_frames()},
            {"t_s", l.t_s}, {"positions_f32", Base64Float32(l.positions)}};
  if (with_capture) j["capture_s"] = l.capture_s;
  if (l.dropped > 0) j["dropped_other_size"] = l.dropped;
  return j;
}

namespace {

MeshLayer LayerFrom(const json& doc, const std::string& key, const std::string& where, bool with_capture) {
  const std::string at = where + ": /" + key;
  if (!doc.contains(key) || !doc[key].is_object()) throw InputError(at + " is missing; expected a mesh layer object");
  const json& j = doc[key];
  MeshLayer l;
  try {
    l.grid = {j.at("n_rows").get<int>(), j.at("n_cols").get<int>()};
    l.t_s = j.at("t_s").get<std::vector<double>>();
    if (with_capture) l.capture_s = j.at("capture_s").get<std::vector<double>>();
    l.positions = Base64ToFloat32(j.at("positions_f32").get<std::string>(), at + "/positions_f32");
  } catch (const json::exception& e) {
    throw InputError(at + ": " + e.what());
  }
  const size_t expected = l.t_s.size() * static_cast<size_t>(l.grid.num_nodes()) * 3;
  if (l.positions.size() != expected || (with_capture && l.capture_s.size() != l.t_s.size())) {
    throw InputError(at + "/positions_f32 holds " + std::to_string(l.positions.size()) + " floats; expected " +
                     std::to_string(expected) + " (frames " + std::to_string(l.t_s.size()) + " x nodes " +
                     std::to_string(l.grid.num_nodes()) + " x 3) and one capture time per frame");
  }
  return l;
}

}  // namespace

std::string MeshLogJson(const MeshLog& log) {
  const json j = {{"format", kMeshLogFormat},
                  {"ts_s", log.ts_s},
                  {"every_steps", log.every_steps},
                  {"layout", "positions_f32: base64 of little-endian float32, frames x nodes x (x, y, z), world frame [m]"},
                  {"som", LayerToJson(log.som, false)},
                  {"estimate", LayerToJson(log.estimate, false)},
                  {"vision", LayerToJson(log.vision, true)}};
  return j.dump() + "\n";
}

void WriteMeshLog(const fs::path& dir, const MeshLog& log) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeError(dir.string() + ": cannot create the run folder: " + ec.message());
  WriteFileAtomically(dir / kMeshLogFile, MeshLogJson(log));
}

MeshLog ReadMeshLog(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot be read");
  std::stringstream text;
  text << in.rdbuf();
  json doc;
  try {
    doc = json::parse(text.str());
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": not JSON: " + e.what());
  }
  const std::string where = file.string();
  if (!doc.is_object() || doc.value("format", std::string()) != kMeshLogFormat) {
    throw InputError(where + ": /format = " + (doc.is_object() && doc.contains("format") ? doc["format"].dump() : "missing") +
                     "; expected \"" + kMeshLogFormat + "\"");
  }
  MeshLog log;
  log.ts_s = doc.value("ts_s", 0.0);
  log.every_steps = doc.value("every_steps", 0);
  log.som = LayerFrom(doc, "som", where, false);
  log.estimate = LayerFrom(doc, "estimate", where, false);
  log.vision = LayerFrom(doc, "vision", where, true);
  return log;
}

}  // namespace clothmpc::runner
