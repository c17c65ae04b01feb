// The data of a run folder for the page (docs/viewer.md): log.csv's tracks by column name, the
// run's settings and kpis.json as runner::ReadRunRecord reads them, the camera of its sensor
// entry and mesh_log.json's meshes.
#include <fstream>
#include <map>
#include <sstream>

#include "clothmpc/common/base64.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/runner/mesh_log.h"
#include "clothmpc/runner/run_record.h"
#include "clothmpc/view/view.h"
#include "view_internal.h"

namespace clothmpc::view {
namespace fs = std::filesystem;
using nlohmann::json;

json ReadJsonFile(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot be read");
  std::stringstream text;
  text << in.rdbuf();
  try {
    return json::parse(text.str());
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": not JSON: " + e.what());
  }
}

namespace {

// The columns `names` of every row, as float32, row-major.
json Columns(const NumericTable& t, const fs::path& file, const std::vector<std::string>& names) {
  std::vector<size_t> idx;
  for (const std::string& n : names) {
    size_t i = 0;
    while (i < t.header.size() && t.header[i] != n) ++i;
    if (i == t.header.size()) throw InputError(file.string() + ":1: no column \"" + n + "\"; is it a clothmpc run's log?");
    idx.push_back(i);
  }
  std::vector<float> v;
  v.reserve(t.rows.size() * idx.size());
  for (const std::vector<double>& row : t.rows) {
    for (size_t i : idx) v.push_back(static_cast<float>(row[i]));
  }
  return {{"width", idx.size()}, {"f32", Base64Float32(v)}};
}

// Lower or upper corners as L (x, y, z) then R (x, y, z), from log.csv's interleaved columns.
std::vector<std::string> CornerColumns(const std::string& prefix) {
  std::vector<std::string> c;
  for (const char* side : {"L", "R"}) {
    for (const char* axis : {"x", "y", "z"}) c.push_back(prefix + axis + side + "_m");
  }
  return c;
}

std::vector<std::string> PoseColumns(const std::string& prefix) {
  std::vector<std::string> c;
  for (const char* k : {"x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"}) c.push_back(prefix + k);
  return c;
}

}  // namespace

json CameraOf(const json& sensor_entry) {
  for (const char* k : {"camera_position_m", "camera_rotation_rows", "fx_px", "fy_px", "cx_px", "cy_px", "width_px", "height_px"}) {
    if (!sensor_entry.contains(k)) return nullptr;
  }
  return {{"position_m", sensor_entry["camera_position_m"]}, {"rotation_rows", sensor_entry["camera_rotation_rows"]},
          {"fx_px", sensor_entry["fx_px"]}, {"fy_px", sensor_entry["fy_px"]}, {"cx_px", sensor_entry["cx_px"]},
          {"cy_px", sensor_entry["cy_px"]}, {"width_px", sensor_entry["width_px"]}, {"height_px", sensor_entry["height_px"]}};
}

json RunData(const fs::path& dir) {
  const runner::RunRecord run = runner::ReadRunRecord(dir);
  const fs::path& log_file = run.log_file;
  CsvOptions options;
  options.has_header = true;
  options.allow_nan = true;
  const NumericTable log = ReadNumericCsv(log_file, options);
  if (log.rows.empty()) throw InputError(log_file.string() + ": no rows; the run has no step to show");
  json d;
  d["kind"] = "run";
  d["title"] = "run " + dir.filename().string() + " (" + run.kpis.value("trajectory", std::string("?")) + ")";
  d["source"] = dir.string();
  d["ts_s"] = run.spec.controller.ts_s;
  d["tcp_offset_m"] = run.spec.controller.tcp_offset_m;
  std::vector<double> t;
  for (const std::vector<double>& row : log.rows) t.push_back(row[0]);
  d["t_s"] = t;
  d["tracks"] = {{"reference", Columns(log, log_file, CornerColumns("ref_"))},
                 {"output", Columns(log, log_file, CornerColumns("y_"))},
                 {"vision", Columns(log, log_file, CornerColumns("vis_"))},
                 {"estimate", Columns(log, log_file, CornerColumns("est_"))},
                 {"command", Columns(log, log_file, CornerColumns("cmd_"))},
                 {"tcp_actual", Columns(log, log_file, PoseColumns("tcp_act_"))},
                 {"tcp_desired", Columns(log, log_file, PoseColumns("tcp_des_"))}};
  d["kpis"] = run.kpis;
  const json& sensor = run.spec.components.sensor;
  d["camera"] = sensor.is_object() ? CameraOf(sensor) : json(nullptr);
  json meshes = json::object();
  if (!run.mesh_log_file.empty()) {
    const runner::MeshLog m = runner::ReadMeshLog(run.mesh_log_file);
    meshes["som"] = runner::LayerToJson(m.som, false);
    meshes["estimate"] = runner::LayerToJson(m.estimate, false);
    if (m.vision.num_frames() > 0) meshes["vision"] = runner::LayerToJson(m.vision, true);
  }
  d["meshes"] = meshes;
  return d;
}

json MeshLayerJson(int n_rows, int n_cols, const std::vector<double>& t_s, const std::vector<const double*>& frames) {
  const int n = n_rows * n_cols;
  std::vector<float> v;
  v.reserve(frames.size() * static_cast<size_t>(n) * 3);
  for (const double* f : frames) {
    for (int i = 0; i < n; ++i) {
      for (int a = 0; a < 3; ++a) v.push_back(static_cast<float>(f[a * n + i]));
    }
  }
  return {{"n_rows", n_rows}, {"n_cols", n_cols}, {"frames", frames.size()}, {"t_s", t_s}, {"positions_f32", Base64Float32(v)}};
}

}  // namespace clothmpc::view
