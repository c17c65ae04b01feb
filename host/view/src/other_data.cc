// What a folder is, and the page's data for a recording (with a model's replay beside it) and
// for a diagnosis (the residual per node before and after the named effects).
#include <algorithm>
#include <cmath>
#include <memory>

#include "clothmpc/common/base64.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/experiment_spec.h"
#include "clothmpc/runner/replay.h"
#include "clothmpc/view/view.h"
#include "view_internal.h"

namespace clothmpc::view {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string FormatOf(const fs::path& file) {
  try {
    const json j = ReadJsonFile(file);
    return j.is_object() ? j.value("format", std::string()) : std::string();
  } catch (const InputError&) {
    return "";
  }
}

// Lower (or upper) corners of each column of `positions` (3N x T) as L xyz, R xyz rows.
json CornerTrack(const Eigen::MatrixXd& positions, const mesh::Grid& g, bool upper) {
  const int n = g.num_nodes();
  const int left = upper ? g.upper_left() : g.lower_left(), right = upper ? g.upper_right() : g.lower_right();
  std::vector<float> v;
  for (Eigen::Index t = 0; t < positions.cols(); ++t) {
    for (int node : {left, right}) {
      for (int a = 0; a < 3; ++a) v.push_back(static_cast<float>(positions(a * n + node, t)));
    }
  }
  return {{"width", 6}, {"f32", Base64Float32(v)}};
}

json Layer(const Eigen::MatrixXd& positions, const mesh::Grid& g, const std::vector<double>& t_s) {
  std::vector<const double*> frames;
  for (Eigen::Index t = 0; t < positions.cols(); ++t) frames.push_back(positions.col(t).data());
  return MeshLayerJson(g.n_rows, g.n_cols, t_s, frames);
}

}  // namespace

InputKind DetectInput(const fs::path& dir) {
  if (fs::is_directory(dir)) {
    if (fs::is_regular_file(dir / "log.csv") && fs::is_regular_file(dir / "kpis.json") &&
        fs::is_regular_file(dir / "config.resolved.json")) {
      return InputKind::kRun;
    }
    if (fs::is_regular_file(dir / "mesh.csv") && FormatOf(dir / "meta.json") == "clothmpc-recording/1") {
      return InputKind::kRecording;
    }
    if (FormatOf(dir / "diagnosis.json") == "clothmpc-diagnosis/1" && fs::is_regular_file(dir / "round1_heatmap.csv")) {
      return InputKind::kDiagnosis;
    }
  }
  throw InputError(dir.string() + ": is neither a run folder (log.csv, kpis.json, config.resolved.json), a recording "
                   "(meta.json \"clothmpc-recording/1\", mesh.csv) nor a diagnosis folder (diagnosis.json, round1_heatmap.csv)");
}

json RecordingData(const fs::path& dir, const fs::path& config, const std::vector<std::string>& sets) {
  const recording::Recording rec = recording::Read(dir);
  json d;
  d["kind"] = "recording";
  d["title"] = "recording " + dir.filename().string();
  d["source"] = dir.string();
  d["ts_s"] = rec.UniformStep();
  json meshes = json::object(), kpis = json::object();
  std::vector<double> t = rec.t_s;
  mesh::Grid grid = rec.grid;
  Eigen::MatrixXd measured = rec.positions;
  if (!config.empty()) {
    runner::ValidatedConfig cfg = runner::LoadAndValidate(config, sets, false);
    // As `clothmpc replay` steps it: the config's Ts when it states one or the frames are not
    // uniform, else the recording's step (docs/recordings.md).
    const runner::ExperimentSpec spec = runner::ParseExperimentSpec(cfg.doc);
    const double dt = spec.controller.ts_s_stated || !(rec.UniformStep() > 0) ? spec.controller.ts_s : rec.UniformStep();
    std::unique_ptr<loader::ModelComponent> model = runner::CreateModel(cfg, spec, "/som", dt);
    const runner::ReplayResult r = runner::Replay(*model, rec);
    t = r.t_s;
    grid = r.grid;
    measured = r.real;
    meshes["model"] = Layer(r.model, grid, t);
    d["tracks"]["model_output"] = CornerTrack(r.model, grid, false);
    kpis = {{"model plug-in", model->name()}, {"drive", runner::DriveName(r.drive)},
            {"lower_corner_rmse_m", r.lower_corner_rmse_m}, {"rigid_lower_corner_rmse_m", r.rigid_lower_corner_rmse_m},
            {"skill_vs_rigid", r.skill_vs_rigid}};
  }
  meshes["measured"] = Layer(measured, grid, t);
  d["t_s"] = t;
  d["meshes"] = meshes;
  d["tracks"]["output"] = CornerTrack(measured, grid, false);
  d["tracks"]["command"] = CornerTrack(measured, grid, true);
  if (rec.tcp) {
    const Eigen::MatrixXd tcp = runner::SampleTrack(*rec.tcp, t);
    std::vector<float> v;
    for (Eigen::Index i = 0; i < tcp.rows(); ++i) {
      for (Eigen::Index c = 0; c < 7; ++c) v.push_back(static_cast<float>(tcp(i, c)));
    }
    d["tracks"]["tcp_actual"] = {{"width", 7}, {"f32", Base64Float32(v)}};
  }
  kpis["frames"] = rec.num_frames();
  d["kpis"] = kpis;
  d["camera"] = nullptr;
  return d;
}

namespace {

json Heatmap(const fs::path& file, int* nodes) {
  CsvOptions o;
  o.has_header = true;
  o.allow_nan = true;
  const NumericTable t = ReadNumericCsv(file, o);
  if (t.rows.empty() || t.num_cols() < 2) throw InputError(file.string() + ": no residual rows");
  *nodes = static_cast<int>(t.num_cols()) - 1;
  std::vector<double> ts;
  std::vector<float> v;
  for (const std::vector<double>& row : t.rows) {
    ts.push_back(row[0]);
    for (size_t i = 1; i < row.size(); ++i) v.push_back(static_cast<float>(row[i]));
  }
  return {{"t_s", ts}, {"f32", Base64Float32(v)}};
}

// The cloth the residual is drawn on: the diagnosed recording's measured mesh at the heat
// map's times when it is found (diagnosis.json names it; looked for beside the diagnosis
// folder, then as given), else the cloth hanging flat at the diagnosis' cloth width. Where on
// the cloth the model misses is what the colour says.
json ResidualGeometry(const fs::path& dir, const json& diag, const mesh::Grid& g, const std::vector<double>& t) {
  const json& recs = diag.contains("recordings") ? diag["recordings"] : json::array();
  if (recs.size() == 1 && recs[0].contains("recording")) {
    const std::string name = recs[0]["recording"].get<std::string>();
    for (const fs::path& c : {dir.parent_path() / name, fs::path(name)}) {
      if (!fs::is_regular_file(c / "mesh.csv") || FormatOf(c / "meta.json") != "clothmpc-recording/1") continue;
      const recording::Recording rec = recording::ToGrid(recording::Read(c), g);
      std::vector<const double*> frames;
      for (double ti : t) {
        const auto it = std::upper_bound(rec.t_s.begin(), rec.t_s.end(), ti + 1e-9);
        frames.push_back(rec.positions.col(std::max<long>(0, (it - rec.t_s.begin()) - 1)).data());
      }
      return MeshLayerJson(g.n_rows, g.n_cols, t, frames);
    }
  }
  const int nodes = g.num_nodes(), n = g.n_cols;
  const double w = diag.contains("cloth_scales") ? diag["cloth_scales"].value("width_m", 0.3) : 0.3;
  Eigen::MatrixXd flat(3 * nodes, 1);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const int k = r * n + c;
      flat(k, 0) = w * c / (n - 1);
      flat(nodes + k, 0) = 0;
      flat(2 * nodes + k, 0) = w * r / (n - 1);
    }
  }
  return Layer(flat, g, {t.front()});
}

}  // namespace

json DiagnosisData(const fs::path& dir) {
  const json diag = ReadJsonFile(dir / "diagnosis.json");
  int last = 1;
  while (fs::exists(dir / ("round" + std::to_string(last + 1) + "_heatmap.csv"))) ++last;
  int nodes = 0, nodes_after = 0;
  json d;
  d["kind"] = "diagnosis";
  d["title"] = "diagnosis " + dir.filename().string() + ": " + diag.value("verdict", std::string());
  d["source"] = dir.string();
  json residual = {{"before", Heatmap(dir / "round1_heatmap.csv", &nodes)}, {"before_label", "before: the base model (round 1)"}};
  if (last > 1) {
    residual["after"] = Heatmap(dir / ("round" + std::to_string(last) + "_heatmap.csv"), &nodes_after);
    residual["after_label"] = "after: with the named effects (round " + std::to_string(last) + ")";
    if (nodes_after != nodes) throw InputError((dir / "round1_heatmap.csv").string() + ": " + std::to_string(nodes) +
                                               " nodes, but the last round's heat map has " + std::to_string(nodes_after));
  }
  const int n = static_cast<int>(std::lround(std::sqrt(nodes)));
  if (n * n != nodes) throw InputError((dir / "round1_heatmap.csv").string() + ": " + std::to_string(nodes) + " node columns; expected a square mesh");
  const std::vector<double> t = residual["before"]["t_s"].get<std::vector<double>>();
  d["t_s"] = t;
  d["ts_s"] = t.size() > 1 ? t[1] - t[0] : 0.0;
  d["meshes"] = {{"residual_mesh", ResidualGeometry(dir, diag, {n, n}, t)}};
  d["residual"] = residual;
  d["tracks"] = json::object();
  json kpis = {{"verdict", diag.value("verdict", std::string())}};
  for (const char* when : {"before", "after"}) {
    const std::string key = std::string("heldout_rmse_") + when + "_m";
    if (!diag.contains(key) || !diag[key].is_object()) continue;
    for (const char* what : {"mesh", "lower_corners"}) {
      if (diag[key].contains(what)) kpis[std::string("held-out RMSE ") + when + ", " + what + "_m"] = diag[key][what];
    }
  }
  d["kpis"] = kpis;
  d["camera"] = nullptr;
  return d;
}

}  // namespace clothmpc::view
