// `clothmpc view`: registers the command; the page and the ROS replay are host/view's.
#include <cstdio>
#include <filesystem>
#include <string>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/view/ros_player.h"
#include "clothmpc/view/view.h"
#include "commands.h"

namespace clothmpc::app {
namespace fs = std::filesystem;

const CommandSpec& ViewSpec() {
  static const CommandSpec spec = {
      "view",
      "a run, recording or diagnosis as a 3D replay in one HTML file (or onto RViz's topics)",
      {{"RUN_DIR|RECORDING|DIAGNOSE_DIR", {"--out", "--config", "--set", "--ros"}, true}},
      "Writes one self-contained HTML file (three.js inlined; it opens from disk, offline, in any\n"
      "browser): for a run folder the SOM's mesh over time, the vision mesh as received and the\n"
      "B-SOM's estimate (from mesh_log.json, written when /output/mesh_every_steps > 0), the\n"
      "reference and the lower corners' trails, the TCP and the rigid piece, the camera frustum,\n"
      "the KPIs and the current errors; for a recording the measured mesh and, with --config, the\n"
      "replay of its /som beside it; for a diagnosis folder the residual per node as colour,\n"
      "before and after the named effects. Play, pause, a time slider, speed and layer toggles;\n"
      "the URL query selects time, layers and view (docs/viewer.md).\n"
      "--ros plays a run folder onto the RViz marker topic at real time instead (a ROS master must\n"
      "be running; configs/ros/clothmpc.rviz shows it).\n",
      {{"--out", "FILE.html", "the page (default DIR/view.html)"},
       {"--config", "CFG", "a recording: replay this config's /som beside the measured mesh"},
       kSetFlag,
       {"--ros", "", "a run folder: publish its markers at real time instead of writing a page"}},
      ""};
  return spec;
}

int ViewCommand(const ParsedArgs& a) {
  if (a.positional().size() != 1) throw InputError("clothmpc view takes exactly one RUN_DIR, RECORDING or DIAGNOSE_DIR; see --help");
  const fs::path dir = a.positional()[0];
  const view::InputKind kind = view::DetectInput(dir);
  const bool with_config = a.Has("--config");
  if (with_config && kind != view::InputKind::kRecording) throw InputError("--config " + a.Get("--config") + ": only a recording is replayed with a config; " + dir.string() + " is not one");
  if (!with_config && a.Has("--set")) throw InputError("--set changes the --config of a recording; none was given");
  if (a.Has("--ros")) {
    if (kind != view::InputKind::kRun) throw InputError(dir.string() + ": --ros plays a run folder; this is not one");
    if (a.Has("--out")) throw InputError("--out: --ros publishes markers and writes no page");
    return view::PlayRunOnRos(dir, view::RosPlayOptions{});
  }
  nlohmann::json data;
  if (kind == view::InputKind::kRun) data = view::RunData(dir);
  if (kind == view::InputKind::kRecording) data = view::RecordingData(dir, with_config ? fs::path(a.Get("--config")) : fs::path(), a.All("--set"));
  if (kind == view::InputKind::kDiagnosis) data = view::DiagnosisData(dir);
  const fs::path out = a.Has("--out") ? fs::path(a.Get("--out")) : dir / "view.html";
  const std::string page = view::RenderPage(data);
  WriteFileAtomically(out, page);
  std::printf("clothmpc view %s: %s, %zu frames; wrote %s (%.1f MB)\n", dir.string().c_str(), data["kind"].get<std::string>().c_str(),
              data["t_s"].size(), out.string().c_str(), page.size() / 1e6);
  return 0;
}

}  // namespace clothmpc::app
