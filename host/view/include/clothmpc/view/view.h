// `clothmpc view`: a run folder, a recording or a diagnosis folder as one self-contained HTML
// file with a 3D replay of the cloth (docs/viewer.md). The data is gathered here as one JSON
// document (ViewData); the page (resources/view.html, embedded at build time, with Debian's
// three.js inlined) draws it.
#ifndef CLOTHMPC_VIEW_VIEW_H_
#define CLOTHMPC_VIEW_VIEW_H_

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace clothmpc::view {

/// What a folder is, by the files in it.
enum class InputKind {
  kRun,        ///< log.csv + kpis.json + config.resolved.json (mesh_log.json when logged)
  kRecording,  ///< meta.json "clothmpc-recording/1" + mesh.csv
  kDiagnosis,  ///< diagnosis.json "clothmpc-diagnosis/1" + round*_heatmap.csv
};

/// The kind of `dir`. @throws InputError "DIR: is neither a run folder (...), a recording (...)
/// nor a diagnosis folder (...)" naming what each needs.
InputKind DetectInput(const std::filesystem::path& dir);

/// The page's data for a run folder: log.csv's tracks, kpis.json, the camera of the resolved
/// config and, when present, mesh_log.json's meshes. @throws InputError naming the file.
nlohmann::json RunData(const std::filesystem::path& dir);

/// The page's data for a recording: the measured mesh and its tracks; with a config
/// (`config` non-empty) the replay of its /som driven as `clothmpc replay` drives it, beside it.
nlohmann::json RecordingData(const std::filesystem::path& dir, const std::filesystem::path& config,
                             const std::vector<std::string>& sets);

/// The page's data for a diagnosis folder: the residual per node over time (the locate
/// step's heat map) of the first round (before any named effect) and of the last (after).
nlohmann::json DiagnosisData(const std::filesystem::path& dir);

/// The HTML page with `data` and three.js inlined. @throws RuntimeError when Debian's
/// three.js was not found at build time (never: the build needs it).
std::string RenderPage(const nlohmann::json& data);

/// One mesh layer as the page reads it: {n_rows, n_cols, frames, t_s, positions_f32} from
/// positions given frames x [x..; y..; z..] (3N per frame, canonical order).
nlohmann::json MeshLayerJson(int n_rows, int n_cols, const std::vector<double>& t_s,
                             const std::vector<const double*>& frames);

}  // namespace clothmpc::view

#endif  // CLOTHMPC_VIEW_VIEW_H_
