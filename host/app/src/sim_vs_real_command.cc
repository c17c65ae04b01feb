// `clothmpc sim-vs-real RUN... | --all`: reads the flags, runs host/sim_vs_real's comparison of
// the authors' real closed-loop runs with their simulated twins (clothmpc/sim_vs_real/sim_vs_real.h,
// docs/recordings.md "Simulated against real"), then plots it (tools/plot/sim_vs_real_plot.py).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/sim_vs_real/sim_vs_real.h"
#include "commands.h"
#include "python_script.h"

namespace clothmpc::app {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const CommandSpec& SimVsRealSpec() {
  static const CommandSpec spec = {
      "sim-vs-real",
      "the simulated scheme run as each real closed-loop run, both errors the same way",
      {{"RUN... | --all"}},
      "Does the simulated scheme predict the real one? For each real closed-loop run of the data\n"
      "pack (closed_loop/index.csv; RUN is its experiment name, session/experiment, or its folder)\n"
      "the simulated scheme of CONFIG (default configs/default.json: a SOM as the cloth, the\n"
      "simulated WAM and RGB-D camera, the vision chain, EMA + B-SOM, the MPC with the linear COM)\n"
      "runs with the run's trajectory (the pack's ref_<k>), Ts, Hp and W_V, the COM and B-SOM n 4\n"
      "with the authors' LUT row for that Ts, and the cloth = /som of the --cloth config (default\n"
      "configs/validation/fem_som_n10.json: the paper's SOM, as configs/default.json has it), on\n"
      "the deterministic clock. The simulated camera (sensor/rgbd_sim) is placed at the run's\n"
      "calibrated pose (its camera_pose.csv, when the pack has one) and sees the cloth as the real\n"
      "one did, both measured on the pack's open-loop sessions: 6 px of the cloth's outline lost\n"
      "(segmentation_erosion_px), each mesh 0.29 s old when published and stamped then\n"
      "(latency_s, stamp \"publish\") and wandering by (12, 9, 6) mm over 0.12 s\n"
      "(segmentation_wander_m, segmentation_wander_correlation_s). --set overrides anything of\n"
      "the simulated run (after those). Both runs are then put in the same form: at each vision\n"
      "state as update_som published it (20 Hz, the latest sample; the simulated run's log\n"
      "sampled at 20 Hz), the reference row of that time, the commanded and the measured TCP.\n"
      "The tracking error of each is KPI1's formula on the vision, 1/2 (RMSE||ref - vis||_L +\n"
      "RMSE||ref - vis||_R), over the vision states from t = 0 (the first command) to the end of\n"
      "the reference (and of the shorter of the two runs): on a real run, the pack's naive_KPI1_m.\n"
      "Beside it, clothmpc report's decomposition of each: (a) MPC, (b) robot, (c) cloth + vision,\n"
      "(d) total, and for the simulated run (e) tracking and (f) vision error. How much of the\n"
      "gap is the real vision's constant offset: the simulated error again with its vision moved,\n"
      "after the fact, by the difference of the two runs' first seen offsets (vis - TCP); the\n"
      "controller did not react to it, so it splits the gap, it does not predict. And how late\n"
      "each run's commanded TCP follows the reference (the shift that best aligns it with the\n"
      "corners' midpoint), with the real error again against the reference that late.\n"
      "DIR (default runs/sim_vs_real) receives per run DIR/<experiment>/run (the simulated run),\n"
      "real/, sim/, sim_seen_offset/ and real_reference_late/ (the runs in the same form, with clothmpc report's\n"
      "report.json and report.md) and comparison.json, and for all DIR/report.md, report.csv and report.png\n"
      "(tools/plot/sim_vs_real_plot.py; --no-plot skips it). A simulated run already in DIR with\n"
      "the same resolved config is not run again. -j N runs N simulations at a time (default 1).\n",
      {{"--all", "", "every run of the data pack's closed_loop/index.csv"},
       {"--cloth", "CONFIG", "the cloth: /som of CONFIG (default configs/validation/fem_som_n10.json)"},
       {"--config", "CONFIG", "the simulated scheme (default configs/default.json)"},
       kSetFlag,
       {"--out", "DIR", "the output folder (default runs/sim_vs_real)"},
       {"-j", "N", "N simulations at a time (default 1)", false, {"--jobs"}},
       {"--no-plot", "", "no report.png"},
       {"--quiet", "", "print nothing", false, {"-q"}}},
      ""};
  return spec;
}

int SimVsRealCommand(const ParsedArgs& args) {
  const std::vector<std::string>& positional = args.positional();
  sim_vs_real::Request r;
  r.runs = positional;
  r.sets = args.All("--set");
  r.cloth = args.Get("--cloth", (ProjectDir() / "configs" / "validation" / "fem_som_n10.json").string());
  r.config = args.Get("--config", (ProjectDir() / "configs" / "default.json").string());
  r.out = args.Get("--out", (fs::path("runs") / "sim_vs_real").string());
  r.all = args.Has("--all");
  r.quiet = args.Has("--quiet");
  const bool plot = !args.Has("--no-plot");
  if (args.Has("-j")) {
    const std::string v = args.Get("-j");
    char* end = nullptr;
    const long n = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || n < 1 || n > 256) throw InputError("-j " + v + ": expected an integer in [1, 256]");
    r.threads = static_cast<int>(n);
  }
  if (r.all && !positional.empty()) throw InputError("clothmpc sim-vs-real: --all takes no RUN; see --help");
  if (!r.all && positional.empty()) throw InputError("clothmpc sim-vs-real takes RUN... or --all; see --help");
  const Clock::time_point t_start = Clock::now();

  const sim_vs_real::Result result = sim_vs_real::SimulateAndCompare(r);
  if (plot && result.compared > 0) {
    const std::string why = RunPythonScript(ProjectDir() / "tools" / "plot" / "sim_vs_real_plot.py", {r.out.string()});
    if (!why.empty()) std::fprintf(stderr, "clothmpc sim-vs-real: warning: plot skipped: %s\n", why.c_str());
  }
  if (!r.quiet) {
    std::fprintf(stderr, "sim-vs-real: %zu runs compared in %.0f s -> %s/report.{md,csv%s}\n", result.compared,
                 std::chrono::duration<double>(Clock::now() - t_start).count(), r.out.c_str(), plot ? ",png" : "");
  }
  for (const sim_vs_real::Failure& f : result.failures) {
    std::fprintf(stderr, "clothmpc sim-vs-real: %s: the simulated run failed (%s)\n", f.experiment.c_str(), f.why.c_str());
  }
  return result.failures.empty() ? 0 : 1;
}

}  // namespace clothmpc::app
