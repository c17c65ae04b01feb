// `clothmpc import SOURCE --out DIR`: the authors' open-loop recordings, or a canonical recording
// folder, into the canonical recording format (docs/recordings.md).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/common/error.h"
#include "clothmpc/recording/pack_import.h"
#include "clothmpc/recording/recording.h"
#include "commands.h"
#include "learn_util.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The import's options, read and checked from the command line.
struct Args {
  std::vector<std::string> positional;
  std::string out;
  std::string campose;
  std::string smoothing = "three_tap";
  double ts = 0;
  int resize = 0;
  double trim_begin_s = 0, trim_end_s = -1;  // --trim-s A:B (end < 0: none)
  double min_edge_m = 0;                      // --min-edge-m L (0: keep every frame)
  std::vector<std::string> switches;
};

const char* const kSwitches[] = {"--no-reorder", "--no-nan-fill", "--no-transform", "--drop-swapped", "--outliers",
                                 "--no-trim", "--with-tcp"};

Args ReadArgs(const ParsedArgs& p) {
  Args a;
  a.positional = p.positional();
  a.out = p.Get("--out");
  a.campose = p.Get("--campose");
  a.smoothing = p.Get("--smoothing", a.smoothing);
  for (const char* s : kSwitches) {
    if (p.Has(s)) a.switches.push_back(s);
  }
  if (p.Has("--ts")) {
    const std::string v = p.Get("--ts");
    char* end = nullptr;
    a.ts = std::strtod(v.c_str(), &end);
    if (*end != '\0' || !(a.ts >= 0) || a.ts > 1) throw InputError("--ts " + v + ": expected a step in [0, 1] s");
  }
  if (p.Has("--trim-s")) {
    const std::string v = p.Get("--trim-s");
    const size_t colon = v.find(':');
    char* e1 = nullptr;
    char* e2 = nullptr;
    const std::string lo = colon == std::string::npos ? v : v.substr(0, colon);
    const std::string hi = colon == std::string::npos ? std::string() : v.substr(colon + 1);
    a.trim_begin_s = std::strtod(lo.c_str(), &e1);
    a.trim_end_s = std::strtod(hi.c_str(), &e2);
    if (colon == std::string::npos || lo.empty() || hi.empty() || *e1 != '\0' || *e2 != '\0' ||
        !(a.trim_begin_s >= 0) || !(a.trim_end_s > a.trim_begin_s) || !std::isfinite(a.trim_end_s)) {
      throw InputError("--trim-s " + v + ": expected BEGIN:END in seconds with 0 <= BEGIN < END");
    }
  }
  if (p.Has("--min-edge-m")) {
    const std::string v = p.Get("--min-edge-m");
    char* end = nullptr;
    a.min_edge_m = std::strtod(v.c_str(), &end);
    if (*end != '\0' || !(a.min_edge_m > 0) || a.min_edge_m > 10) {
      throw InputError("--min-edge-m " + v + ": expected a length in (0, 10] m");
    }
  }
  if (p.Has("--resize")) {
    const std::string v = p.Get("--resize");
    char* end = nullptr;
    a.resize = static_cast<int>(std::strtol(v.c_str(), &end, 10));
    if (*end != '\0' || a.resize < 2 || a.resize > 100) throw InputError("--resize " + v + ": expected an integer in [2, 100]");
  }
  return a;
}

bool Has(const Args& a, const char* flag) {
  return std::find(a.switches.begin(), a.switches.end(), flag) != a.switches.end();
}

// The recording with only the frames `keep` (increasing indices); the tracks as they are.
recording::Recording KeepFrames(const recording::Recording& r, const std::vector<int>& keep) {
  recording::Recording t = r;
  t.t_s.clear();
  t.positions.resize(r.positions.rows(), static_cast<Eigen::Index>(keep.size()));
  for (size_t j = 0; j < keep.size(); ++j) {
    t.t_s.push_back(r.t_s[static_cast<size_t>(keep[j])]);
    t.positions.col(static_cast<Eigen::Index>(j)) = r.positions.col(keep[j]);
  }
  return t;
}

// The frames whose grasped edge (the top row's two corners: the last row of the canonical order)
// is at least min_edge_m long. The grasp holds those corners a fixed distance apart, so a frame
// much narrower than that is the camera's view of a cloth turned edge-on, or a folded mesh fit,
// not a shape of the cloth (docs/horizon.md, "Frames the camera got wrong").
std::vector<int> FramesWithWholeEdge(const recording::Recording& r, double min_edge_m) {
  const int n = r.grid.n_rows * r.grid.n_cols;
  const int left = n - r.grid.n_cols, right = n - 1;
  std::vector<int> keep;
  for (int t = 0; t < r.num_frames(); ++t) {
    const auto p = r.positions.col(t);
    const Eigen::Vector3d edge(p[right] - p[left], p[n + right] - p[n + left], p[2 * n + right] - p[2 * n + left]);
    if (edge.norm() >= min_edge_m) keep.push_back(t);
  }
  return keep;
}

// A canonical recording, explicitly: trim to a span, resample to a uniform step, resize, drop the
// frames whose grasped edge is narrower than --min-edge-m (last, so that nothing interpolates
// across them: the recording keeps the gaps, which every command reads).
int ImportCanonical(const Args& a, const fs::path& source) {
  recording::Recording r = recording::Read(source);
  json processing = r.meta.contains("processing") && r.meta["processing"].is_array() ? r.meta["processing"] : json::array();
  if (a.trim_end_s >= 0) {
    std::vector<int> keep;
    for (int t = 0; t < r.num_frames(); ++t) {
      if (r.t_s[static_cast<size_t>(t)] >= a.trim_begin_s - 1e-12 && r.t_s[static_cast<size_t>(t)] <= a.trim_end_s + 1e-12) keep.push_back(t);
    }
    if (keep.size() < 3) {
      throw InputError("--trim-s " + Num(a.trim_begin_s, "%g") + ":" + Num(a.trim_end_s, "%g") + ": keeps " + std::to_string(keep.size()) +
                       " frames of " + source.string() + " (its frames span " + Num(r.t_s.front(), "%g") + " to " + Num(r.t_s.back(), "%g") +
                       " s); expected at least 3");
    }
    recording::Recording t = KeepFrames(r, keep);
    for (std::optional<recording::Track>* track : {&t.grasp, &t.tcp}) {
      if (!*track) continue;
      recording::Track cut;
      std::vector<Eigen::Index> rows;
      for (size_t k = 0; k < (*track)->t_s.size(); ++k) {
        const double tk = (*track)->t_s[k];
        if (tk >= a.trim_begin_s - 1e-12 && tk <= a.trim_end_s + 1e-12) rows.push_back(static_cast<Eigen::Index>(k));
      }
      cut.values.resize(static_cast<Eigen::Index>(rows.size()), (*track)->values.cols());
      for (size_t k = 0; k < rows.size(); ++k) {
        cut.t_s.push_back((*track)->t_s[static_cast<size_t>(rows[k])]);
        cut.values.row(static_cast<Eigen::Index>(k)) = (*track)->values.row(rows[k]);
      }
      if (rows.empty()) track->reset();
      else **track = std::move(cut);
    }
    r = std::move(t);
    processing.push_back({{"step", "trim"}, {"begin_s", a.trim_begin_s}, {"end_s", a.trim_end_s}});
  }
  if (a.ts > 0) {
    r = recording::Resample(r, a.ts, r.t_s.front(), r.t_s.back());
    processing.push_back({{"step", "resample"}, {"ts_s", a.ts}, {"interpolation", "linear in time"}});
  }
  if (a.resize > 0) {
    r = recording::ToGrid(r, {a.resize, a.resize});
    processing.push_back({{"step", "resize"}, {"n_rows", a.resize}, {"n_cols", a.resize}});
  }
  if (a.min_edge_m > 0) {
    const std::vector<int> keep = FramesWithWholeEdge(r, a.min_edge_m);
    if (keep.size() < 3) {
      throw InputError("--min-edge-m " + Num(a.min_edge_m, "%g") + ": keeps " + std::to_string(keep.size()) + " frames of " +
                       source.string() + "; expected at least 3");
    }
    const int dropped = r.num_frames() - static_cast<int>(keep.size());
    r = KeepFrames(r, keep);
    processing.push_back({{"step", "drop_narrow_edge"}, {"min_edge_m", a.min_edge_m}, {"frames_dropped", dropped},
                          {"frames_kept", static_cast<int>(keep.size())}});
  }
  r.meta["processing"] = processing;
  r.meta["imported_from"] = source.string();
  recording::Write(a.out, r);
  std::cout << a.out << ": " << r.num_frames() << " frames, " << r.grid.n_rows << "x" << r.grid.n_cols
            << (r.UniformStep() > 0 ? ", step " + std::to_string(r.UniformStep()) + " s" : std::string(", camera times")) << "\n";
  return 0;
}

int Import(const Args& a) {
  if (a.positional.size() != 1 || a.out.empty()) throw InputError("clothmpc import takes one SOURCE and --out DIR; see --help");
  recording::PackProcessing steps;
  steps.reorder = !Has(a, "--no-reorder");
  steps.nan_fill = !Has(a, "--no-nan-fill");
  steps.transform = !Has(a, "--no-transform");
  steps.drop_swapped = Has(a, "--drop-swapped");
  steps.outliers = Has(a, "--outliers");
  steps.trim = !Has(a, "--no-trim");
  if (a.smoothing != "three_tap" && a.smoothing != "gaussian" && a.smoothing != "none") {
    throw InputError("--smoothing " + a.smoothing + ": expected three_tap, gaussian or none");
  }
  steps.smoothing = a.smoothing;
  steps.resample_ts_s = a.ts;
  steps.resize_n = a.resize;
  const fs::path source = a.positional[0];
  std::vector<std::pair<fs::path, fs::path>> jobs;  // mesh csv -> output folder
  std::error_code ec;
  if (fs::is_regular_file(source / "meta.json", ec)) return ImportCanonical(a, source);
  if (steps.trim && steps.resample_ts_s <= 0) throw InputError("trimming needs a uniform step: give --ts S, or --no-trim");
  if (a.trim_end_s >= 0) throw InputError("--trim-s: only for a canonical recording folder (meta.json); the pack's recordings trim with --ts");
  if (a.min_edge_m > 0) throw InputError("--min-edge-m: only for a canonical recording folder (meta.json); import the pack's recording first, then its folder");
  std::string skipped;  // the session's other files, said once the import has succeeded
  if (fs::is_directory(source, ec)) {
    // A mesh recording is known by its header, not its name: the other files of a session
    // (tcp, joints, campose, somstate, notes) are skipped and listed.
    const recording::PackSession session = recording::ScanPackSession(source);
    if (session.meshes.empty()) {
      throw InputError(source.string() + ": no pack mesh recordings in this folder (a mesh recording's first line is "
                       "rec_ns,stamp_ns,seq,n,x0,..,y0,..,z0,..)" +
                       (session.skipped.empty() ? std::string("; it is empty") : "; " + recording::SkippedText(session)));
    }
    std::map<std::string, fs::path> names;
    for (const fs::path& mesh : session.meshes) {
      const std::string name = recording::PackRecordingName(mesh);
      const auto [it, fresh] = names.emplace(name, mesh);
      if (!fresh) {
        throw InputError(source.string() + ": " + it->second.filename().string() + " and " + mesh.filename().string() +
                         " would both be imported into " + (fs::path(a.out) / name).string() + "; rename one");
      }
      jobs.emplace_back(mesh, fs::path(a.out) / name);
    }
    skipped = recording::SkippedText(session);
  } else {
    jobs.emplace_back(source, fs::path(a.out));
  }
  // Read and process everything first: a bad file stops the import before anything is written.
  std::vector<std::pair<fs::path, recording::Recording>> done;
  for (const auto& [mesh_csv, out] : jobs) {
    const recording::Recording raw = recording::ReadPackMesh(mesh_csv);
    fs::path campose = a.campose;
    if (campose.empty() && steps.transform) {
      try {
        campose = recording::CameraPoseFileFor(mesh_csv, raw.grid.n_rows);
      } catch (const InputError& e) {
        throw InputError(std::string(e.what()) + "; give the camera pose with --campose FILE");
      }
    }
    const Eigen::Isometry3d X_WC = steps.transform ? recording::ReadCameraPose(campose) : Eigen::Isometry3d::Identity();
    recording::Recording r = recording::Process(raw, X_WC, steps);
    if (!campose.empty()) r.meta["camera_pose_file"] = campose.string();
    if (Has(a, "--with-tcp")) {
      const fs::path tcp = recording::PackTcpFileFor(mesh_csv);
      if (tcp.empty() || !fs::is_regular_file(tcp, ec)) {
        throw InputError(mesh_csv.string() + ": --with-tcp: no " + (tcp.empty() ? std::string("<name>_tcp.csv (the mesh is not named <name>_mesh.csv)") : tcp.filename().string()) +
                         " beside it (the pack's measured TCP; the validation session has none)");
      }
      r.tcp = recording::ReadPackTcp(tcp, mesh_csv, r);
      r.meta["tcp_file"] = tcp.string();
    }
    done.emplace_back(out, std::move(r));
  }
  if (!skipped.empty()) std::cerr << "clothmpc import: " << source.string() << ": " << skipped << "\n";
  for (const auto& [out, r] : done) {
    recording::Write(out, r);
    std::cout << out.string() << ": " << r.num_frames() << " frames, " << r.grid.n_rows << "x" << r.grid.n_cols
              << (r.UniformStep() > 0 ? ", step " + std::to_string(r.UniformStep()) + " s" : std::string(", camera times")) << "\n";
    if (const std::optional<std::string> outliers = recording::OutlierReport(r.meta["processing"])) {
      std::cerr << out.string() << ": " << *outliers << "\n";
    }
  }
  return 0;
}

}  // namespace

const CommandSpec& ImportSpec() {
  static const CommandSpec spec = {
      "import",
      "recordings into the canonical format (a ROS 1 bag: import --rosbag)",
      {{"SOURCE --out DIR",
        {"--campose", "--no-reorder", "--no-nan-fill", "--no-transform", "--drop-swapped", "--outliers", "--smoothing",
         "--ts", "--resize", "--no-trim", "--with-tcp"},
        true},
       {"REC_DIR --out DIR", {"--trim-s", "--ts", "--resize", "--min-edge-m"}, true}},
      "Converts the authors' open-loop recordings (data pack cloth_id/<session>/<n>_traj<T>_<k>_mesh.csv:\n"
      "camera frame, raw vision order) into the canonical recording format (meta.json + mesh.csv).\n"
      "SOURCE is one mesh CSV, or a session folder: every file in it whose first line is the pack's\n"
      "mesh header (rec_ns,stamp_ns,seq,n,x0..,y0..,z0..), whatever its name, into DIR/<name>/\n"
      "(<name> = the file name without .csv and a trailing _mesh); the other files (tcp, joints,\n"
      "campose, ...) are skipped and listed in one line on stderr. The camera pose is the last row\n"
      "of n<n>_calibration_campose.csv (the same mesh size n) next to it; --campose FILE gives it\n"
      "for recordings named otherwise. Processing (the authors'), each step named and optional:\n"
      "--no-reorder, --no-nan-fill, --no-transform, --drop-swapped, --outliers, --smoothing, --ts,\n"
      "--resize, --no-trim (below); --with-tcp adds the measured TCP.\n"
      "A ROS 1 bag (the authors' closed-loop bags, or a run with /output/rosbag): clothmpc import\n"
      "--rosbag FILE.bag --out DIR; see clothmpc import --rosbag --help.\n"
      "A canonical recording folder (meta.json; e.g. another simulator's or a camera's, with any\n"
      "frame times): clothmpc import REC_DIR --out DIR [--trim-s BEGIN:END] [--ts S] [--resize N]\n"
      "[--min-edge-m L] keeps the frames in [BEGIN, END] s, resamples them to a uniform step S\n"
      "(linear in time, from the first kept frame), resizes the mesh to N x N and drops the frames\n"
      "whose grasped edge (the last row's two corners) is shorter than L (the grasp holds it at a\n"
      "fixed width: a narrower frame is a cloth seen edge-on or a folded mesh fit; the gaps stay),\n"
      "each only when asked and in that order; grasp.csv and tcp.csv are kept (trimmed to the\n"
      "same span); meta.json's processing lists what was done. clothmpc replay, diagnose and\n"
      "learn model also read such recordings as they are.\n",
      {{"--out", "DIR", "the recording folder (a session: one folder per recording in it)"},
       {"--campose", "FILE", "the camera pose (default: n<n>_calibration_campose.csv next to the recording)"},
       {"--no-reorder", "", "keep the raw vision order"},
       {"--no-nan-fill", "", "keep NaN depths (the import then fails)"},
       {"--no-transform", "", "stay in the camera frame"},
       {"--drop-swapped", "", "drop frames whose corners the reorder rule swapped"},
       {"--outliers", "",
        "replace node jumps >= 4 cm between frames (unused by the authors); says\n"
        "on stderr how many node samples it replaced (and warns above 5 %:\n"
        "a fast motion moves more than 4 cm per frame)"},
       {"--smoothing", "K", "three_tap (default; reproduces the authors' rewards), gaussian, none"},
       {"--ts", "S", "resample to a uniform step S [s] (default 0: keep the camera times)"},
       {"--resize", "N", "bilinear resize to N x N"},
       {"--no-trim", "",
        "keep the still start and end (default: trim, pad 50 still samples;\n"
        "needs --ts)"},
       {"--trim-s", "BEGIN:END", "a canonical recording folder only: keep the frames in [BEGIN, END] s"},
       {"--min-edge-m", "L",
        "a canonical recording folder only: drop the frames whose grasped edge is shorter\n"
        "than L [m] (e.g. 0.27: 90 % of the authors' 0.30 m grasp), after the other steps"},
       {"--with-tcp", "",
        "also the measured TCP: <name>_tcp.csv beside <name>_mesh.csv into tcp.csv, on\n"
        "the mesh's times (moved with the trim, held over its padding); 2021-06-23 only"}},
      ""};
  return spec;
}

int ImportCommand(const ParsedArgs& args) { return Import(ReadArgs(args)); }

}  // namespace clothmpc::app
