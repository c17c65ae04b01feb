// clothmpc: the command-line host. Exit status: 0 ok, 1 runtime failure, 2 bad input.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/common/interrupt.h"
#include "clothmpc/config/schema.h"
#include "clothmpc/loader/registry.h"
#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/horizon.h"
#include "clothmpc/runner/replay.h"
#include "clothmpc/recording/pack_import.h"
#include "clothmpc/sdk/abi.h"
#include "diagnose_command.h"
#include "learn_command.h"
#include "learn_util.h"
#include "plot_command.h"
#include "replay_closed_loop_command.h"
#include "rosbag_command.h"
#include "report_command.h"
#include "sim_vs_real_command.h"
#include "sweep_command.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace clothmpc {
namespace {

constexpr const char* kVersion = "0.1.0";

const char* kUsage =
    "clothmpc: model predictive control of robotic cloth manipulation\n"
    "\n"
    "usage:\n"
    "  clothmpc run CONFIG [--set /json/pointer=value]... [--out DIR] [--quiet]\n"
    "  clothmpc validate CONFIG [--set /json/pointer=value]...\n"
    "  clothmpc plugins [--json] [--describe NAME] [--load FILE]\n"
    "  clothmpc import SOURCE --out DIR [--ts S] [--resize N] [--smoothing K] [...]\n"
    "  clothmpc import --rosbag FILE.bag --out DIR [--mesh-source S] [--campose FILE] [...]\n"
    "  clothmpc replay CONFIG --recording DIR [--model /som] [--drive auto|mesh|command|tcp] [--set ...] [--out DIR]\n"
    "  clothmpc synth CONFIG --out DIR [--set ...] [--seed N] [--duration-s T] [--with-tcp] [--force]\n"
    "  clothmpc diagnose CONFIG --recording DIR [--recording DIR]... --out DIR [...]\n"
    "  clothmpc report RUN_DIR [--corner left|right|both] [--no-plot | --plot] [--json]\n"
    "  clothmpc replay-closed-loop RUN_DIR|--all [--config CONFIG] [--set ...] [--out DIR]\n"
    "  clothmpc sim-vs-real RUN...|--all [--cloth CONFIG] [--config CONFIG] [--set ...] [--out DIR] [-j N]\n"
    "  clothmpc learn model CONFIG|--all [--set ...] [-j N] [--out DIR] [--per-recording] [--quiet]\n"
    "  clothmpc learn controller CONFIG|--all [FOLDER] [--set ...] [-j N] [--out DIR] [--quiet]\n"
    "  clothmpc sweep MATRIX [-j N] [--resume] [--out DIR] [--time-limit-s S] [--dry-run]\n"
    "                [--backend local|slurm] [--wait] [--sbatch-arg ARG]...\n"
    "  clothmpc sweep MATRIX --collect [--out DIR]\n"
    "  clothmpc plot SWEEP_DIR [--out DIR] [--figure NAME]\n"
    "  clothmpc schema\n"
    "  clothmpc --version\n"
    "\n"
    "Each command takes --help. Exit status: 0 ok, 1 runtime failure, 2 bad input.\n"
    "Plug-ins are searched in <binary>/../lib/clothmpc/plugins, then $CLOTHMPC_PLUGIN_PATH,\n"
    "then the config's plugin_path. The authors' data pack is found at $CLOTHMPC_DATA, else\n"
    "../shared/data next to the project.\n";

const char* kRunHelp =
    "usage: clothmpc run CONFIG [--set /json/pointer=value]... [--out DIR] [--quiet]\n"
    "\n"
    "Runs one closed-loop experiment. The config is validated completely before anything\n"
    "runs; nothing is written for a bad config (exit 2). DIR (default: /output/dir, else\n"
    "runs/<config name>) receives config.resolved.json, log.csv and kpis.json, each written\n"
    "atomically. --set overrides one value (JSON, or a bare string), e.g.\n"
    "  clothmpc run configs/default.json --set /controller/horizon_steps=20\n"
    "  clothmpc run configs/default.json --set /solver/plugin=solver/nlopt\n";

const char* kValidateHelp =
    "usage: clothmpc validate CONFIG [--set /json/pointer=value]...\n"
    "\n"
    "Checks a config as `run` would (schema, plug-ins, files, component creation) and\n"
    "prints the resolved config with every default filled. Writes nothing.\n";

const char* kPluginsHelp =
    "usage: clothmpc plugins [--json] [--describe NAME] [--load FILE]\n"
    "\n"
    "Lists every plug-in on the search path: kind, name, version, ABI, file.\n"
    "  --describe NAME  its parameters with defaults and units\n"
    "  --load FILE      load one file and check it (exit 2 with the reason if it is broken)\n"
    "Files on the search path that fail to load are reported on stderr (exit 2).\n";

const char* kImportHelp =
    "usage: clothmpc import SOURCE --out DIR [options]\n"
    "\n"
    "Converts the authors' open-loop recordings (data pack cloth_id/<session>/<n>_traj<T>_<k>_mesh.csv:\n"
    "camera frame, raw vision order) into the canonical recording format (meta.json + mesh.csv).\n"
    "SOURCE is one mesh CSV, or a session folder: every file in it whose first line is the pack's\n"
    "mesh header (rec_ns,stamp_ns,seq,n,x0..,y0..,z0..), whatever its name, into DIR/<name>/\n"
    "(<name> = the file name without .csv and a trailing _mesh); the other files (tcp, joints,\n"
    "campose, ...) are skipped and listed in one line on stderr. The camera pose is the last row\n"
    "of n<n>_calibration_campose.csv (the same mesh size n) next to it; --campose FILE gives it\n"
    "for recordings named otherwise. Processing (the authors'), each step named and optional:\n"
    "  --no-reorder        keep the raw vision order\n"
    "  --no-nan-fill       keep NaN depths (the import then fails)\n"
    "  --no-transform      stay in the camera frame\n"
    "  --drop-swapped      drop frames whose corners the reorder rule swapped\n"
    "  --outliers          replace node jumps >= 4 cm between frames (unused by the authors); says\n"
    "                      on stderr how many node samples it replaced (and warns above 5 %:\n"
    "                      a fast motion moves more than 4 cm per frame)\n"
    "  --smoothing K       three_tap (default; reproduces the authors' rewards), gaussian, none\n"
    "  --ts S              resample to a uniform step S [s] (default 0: keep the camera times)\n"
    "  --resize N          bilinear resize to N x N\n"
    "  --no-trim           keep the still start and end (default: trim, pad 50 still samples;\n"
    "                      needs --ts)\n"
    "A ROS 1 bag (the authors' closed-loop bags, or a run with /output/rosbag): clothmpc import\n"
    "--rosbag FILE.bag --out DIR; see clothmpc import --rosbag --help.\n"
    "A canonical recording folder (meta.json; e.g. another simulator's or a camera's, with any\n"
    "frame times): clothmpc import REC_DIR --out DIR [--trim-s BEGIN:END] [--ts S] [--resize N]\n"
    "keeps the frames in [BEGIN, END] s, resamples them to a uniform step S (linear in time,\n"
    "from the first kept frame) and resizes the mesh to N x N, each only when asked and in that\n"
    "order; grasp.csv and tcp.csv are kept (trimmed to the same span); meta.json's processing\n"
    "lists what was done. clothmpc replay, diagnose and learn model also read such recordings\n"
    "as they are.\n";

const char* kReplayHelp =
    "usage: clothmpc replay CONFIG --recording DIR [--model /som] [--drive D] [--horizon-s H]\n"
    "                      [--horizon-every-s S] [--velocity V] [--horizon-start M] [--no-horizon]\n"
    "                      [--set ...] [--out DIR]\n"
    "\n"
    "First the prediction at the MPC's horizon, as the controller uses the model: from every\n"
    "frame (at least --horizon-every-s S apart; default 0.1 s, the camera's rate; 0 = every\n"
    "frame), the state estimated from\n"
    "the recording (that frame's positions; velocities by --velocity backward (default), central\n"
    "or zero differences), rolled H ahead (default the config's Hp Ts) driven as below, the\n"
    "lower corners scored at each frame of the window; beside it two no-model predictors on the\n"
    "same frames, rigid (the lower corners keep their offset to the upper ones) and constant\n"
    "velocity, and the skill 1 - model/baseline (horizon.csv: one row per start).\n"
    "--horizon-start: state (default: set_state, the rest shape stays that of the first\n"
    "reset), reset (the start frame also becomes the rest shape) or offset (the model's own\n"
    "open-loop trajectory moved by the lower-corner offset measured at the start: an output\n"
    "disturbance held over the window, as offset-free MPC does) or observer (the B-SOM's\n"
    "estimate: the model runs along the recording with every frame blended in at the config's\n"
    "/observer/vision_weight W_V, x <- (1 - W_V) x + W_V x_frame, and each window starts from it).\n"
    "\n"
    "Then the open-loop replay:\n"
    "Drives the model of the config entry --model (default /som) open loop from frame 0 at rest\n"
    "(the authors' sim_ol_theta_realcloth), at the recording's step, with --drive: mesh (the\n"
    "recorded upper corners, the authors'), command (grasp.csv, the commanded path), tcp\n"
    "(tcp.csv through the rigid piece), auto (default: command when grasp.csv exists, else\n"
    "mesh). Writes replay.json (the authors' row-weighted reward, lower-corner and whole-mesh\n"
    "RMSE, per-node RMSE, the drive), replay.csv (lower corners per frame) and\n"
    "node_error.csv (every node's error per frame) into DIR (default\n"
    "runs/replay_<recording name>).\n";

struct Args {
  std::vector<std::string> positional;
  std::string recording;
  std::string model = "/som";
  std::string drive = "auto";
  std::string campose;
  std::string smoothing = "three_tap";
  double ts = 0;
  int resize = 0;
  double trim_begin_s = 0, trim_end_s = -1;  // --trim-s A:B (end < 0: none)
  double horizon_s = -1;        // --horizon-s (< 0: the config's Hp Ts)
  double horizon_every_s = 0.1;  // --horizon-every-s: a window per camera frame, not per step
  std::string velocity = "backward";
  std::string horizon_start = "state";
  std::vector<std::string> switches;
  std::vector<std::string> sets;
  std::string out;
  std::string describe;
  std::string load;
  bool json = false;
  bool quiet = false;
  bool help = false;
};

Args Parse(int argc, char** argv, int first) {
  Args a;
  for (int i = first; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&](const std::string& flag) {
      if (i + 1 >= argc) throw InputError(flag + " needs a value; see --help");
      return std::string(argv[++i]);
    };
    if (s == "--help" || s == "-h") {
      a.help = true;
    } else if (s == "--set") {
      a.sets.push_back(value(s));
    } else if (s.rfind("--set=", 0) == 0) {
      a.sets.push_back(s.substr(6));
    } else if (s == "--out") {
      a.out = value(s);
    } else if (s == "--describe") {
      a.describe = value(s);
    } else if (s == "--load") {
      a.load = value(s);
    } else if (s == "--recording") {
      a.recording = value(s);
    } else if (s == "--model") {
      a.model = value(s);
    } else if (s == "--drive") {
      a.drive = value(s);
    } else if (s == "--campose") {
      a.campose = value(s);
    } else if (s == "--smoothing") {
      a.smoothing = value(s);
    } else if (s == "--ts") {
      const std::string v = value(s);
      char* end = nullptr;
      a.ts = std::strtod(v.c_str(), &end);
      if (*end != '\0' || !(a.ts >= 0) || a.ts > 1) throw InputError("--ts " + v + ": expected a step in [0, 1] s");
    } else if (s == "--trim-s") {
      const std::string v = value(s);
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
    } else if (s == "--horizon-s" || s == "--horizon-every-s") {
      const std::string v = value(s);
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      const bool every = s == "--horizon-every-s";
      if (*end != '\0' || !std::isfinite(x) || (every ? !(x >= 0) : !(x > 0)) || x > 60) {
        throw InputError(s + " " + v + (every ? ": expected a spacing in [0, 60] s" : ": expected a horizon in (0, 60] s"));
      }
      (every ? a.horizon_every_s : a.horizon_s) = x;
    } else if (s == "--velocity") {
      a.velocity = value(s);
    } else if (s == "--horizon-start") {
      a.horizon_start = value(s);
    } else if (s == "--resize") {
      const std::string v = value(s);
      char* end = nullptr;
      a.resize = static_cast<int>(std::strtol(v.c_str(), &end, 10));
      if (*end != '\0' || a.resize < 2 || a.resize > 100) throw InputError("--resize " + v + ": expected an integer in [2, 100]");
    } else if (s == "--no-reorder" || s == "--no-nan-fill" || s == "--no-transform" ||
               s == "--drop-swapped" || s == "--outliers" || s == "--no-trim" || s == "--no-horizon") {
      a.switches.push_back(s);
    } else if (s == "--json") {
      a.json = true;
    } else if (s == "--quiet" || s == "-q") {
      a.quiet = true;
    } else if (!s.empty() && s[0] == '-') {
      throw InputError("unknown option " + s + "; see --help");
    } else {
      a.positional.push_back(s);
    }
  }
  return a;
}

std::string OneConfig(const Args& a, const char* command) {
  if (a.positional.size() != 1) {
    throw InputError(std::string("clothmpc ") + command + " takes exactly one CONFIG; see --help");
  }
  return a.positional[0];
}

int Run(const Args& a) {
  if (a.help) {
    std::cout << kRunHelp;
    return 0;
  }
  const fs::path config = OneConfig(a, "run");
  runner::ValidatedConfig cfg = runner::LoadAndValidate(config, a.sets);
  std::unique_ptr<runner::Experiment> ex = runner::Build(std::move(cfg));
  const json& v = ex->cfg.doc.value;
  fs::path out = a.out;
  if (out.empty()) out = v["output"]["dir"].get<std::string>();
  if (out.empty()) out = fs::path("runs") / config.stem();
  const std::string progress = v["output"]["progress"];
  runner::RunOptions options;
  options.progress = !a.quiet && (progress == "on" || (progress == "auto" && ::isatty(2)));
  std::unique_ptr<app::RunBagRecorder> bag;  // /output/rosbag: run.bag beside log.csv
  if (v["output"]["rosbag"].get<bool>()) {
    bag = std::make_unique<app::RunBagRecorder>(out);
    bag->Settings(v);
    options.tap = bag->tap();
  }
  // SIGINT / SIGTERM stop the loop at its next step and keep the record (README "Reliability",
  // "Stop safely"): installed only now, so that a signal while loading ends the command at once,
  // and before the header, which tells a supervisor that the run has begun.
  InstallInterruptHandlers();
  options.interrupt = &InterruptSignal;
  if (!a.quiet) {
    std::cout << "clothmpc run " << config.string() << "\n  " << ex->trajectory.name << " ("
              << ex->trajectory.size() << " rows), COM " << ex->com->name() << " "
              << ex->com->n_rows() << "x" << ex->com->n_cols() << ", SOM " << ex->som->name() << " "
              << ex->som->n_rows() << "x" << ex->som->n_cols() << ", solver " << ex->solver->name()
              << ", Ts " << ex->ts_s * 1e3 << " ms, Hp " << ex->problem_options.horizon_steps
              << ", clock " << v["clock"].get<std::string>() << std::endl;
  }
  const runner::RunResult result = runner::RunClosedLoop(*ex, options);
  runner::WriteRun(out, *ex, result);
  if (bag) bag->Finish();
  const runner::Kpis& k = result.kpis;
  if (k.interrupted_by != 0) {
    std::fprintf(stderr, "clothmpc run: stopped by %s after %d of %d steps; the robot was commanded to hold; "
                 "wrote %s/{config.resolved.json, log.csv, kpis.json%s} (kpis.json: \"interrupted\": true)\n",
                 InterruptSignalName(k.interrupted_by), k.steps, k.steps_planned, out.string().c_str(),
                 bag ? ", run.bag" : "");
  }
  const int status = k.interrupted_by != 0 ? 128 + k.interrupted_by : 0;
  // Faults are reported whatever --quiet says: the run finished, but not as planned.
  if (k.solver_errors > 0 || k.invalid_estimates > 0 || k.held_steps > 0 || k.workspace_clamped_steps > 0) {
    std::fprintf(stderr, "clothmpc run: %d solver errors%s%s, %d non-finite estimates, %d fallback steps, %d held steps, "
                 "%d workspace-clamped steps\n",
                 k.solver_errors, k.solver_errors > 0 ? " (first: " : "",
                 k.solver_errors > 0 ? (k.first_solver_error + ")").c_str() : "", k.invalid_estimates, k.fallback_steps,
                 k.held_steps, k.workspace_clamped_steps);
  }
  if (k.solver_abandoned) {
    // The optimiser thread never returned: the results are written; end the process without
    // destroying the experiment the thread may still be using (closed_loop.h).
    std::fprintf(stderr, "clothmpc run: %s did not return within the grace time after its hard limit; "
                 "%s/kpis.json has solver_abandoned = true\n", ex->solver->name().c_str(), out.string().c_str());
    std::fflush(stdout);
    std::fflush(stderr);
    std::_Exit(1);
  }
  if (!a.quiet) {
    std::printf("  KPI1 %.4f mm   KPI2 %.3f ms mean, %.3f ms max   steps %d   timeouts %d   "
                "fallback steps %d   solver failures %d\n",
                k.kpi1_m * 1e3, k.kpi2_s * 1e3, k.kpi2_max_s * 1e3, k.steps, k.timeouts,
                k.fallback_steps, k.solver_failures);
    std::printf("  max link error %.3g m   max step %.4f m   %.1fx real time\n",
                k.max_link_error_m, k.max_step_m, k.real_time_factor);
    const int measurements = k.feedback_accepted + k.feedback_late + k.feedback_far +
                             k.feedback_invalid + k.feedback_passed + k.vision_unusable;
    if (measurements > 0 || k.robot_clipped > 0) {
      std::printf("  feedback: accepted %d   late %d   far %d   invalid %d   passed %d   "
                  "vision unusable %d   robot clipped %d\n",
                  k.feedback_accepted, k.feedback_late, k.feedback_far, k.feedback_invalid,
                  k.feedback_passed, k.vision_unusable, k.robot_clipped);
    }
    std::printf("  wrote %s/{config.resolved.json, log.csv, kpis.json%s}\n", out.string().c_str(),
                bag ? ", run.bag" : "");
  }
  return status;
}

int Validate(const Args& a) {
  if (a.help) {
    std::cout << kValidateHelp;
    return 0;
  }
  const fs::path config = OneConfig(a, "validate");
  runner::ValidatedConfig cfg = runner::LoadAndValidate(config, a.sets);
  std::unique_ptr<runner::Experiment> ex = runner::Build(std::move(cfg));
  std::cout << ex->cfg.doc.value.dump(2) << "\n";
  std::cerr << config.string() << ": valid\n";
  return 0;
}

void DescribeSchema(const json& schema, const std::string& prefix, std::ostream& out) {
  if (!schema.contains("properties")) return;
  for (auto it = schema["properties"].begin(); it != schema["properties"].end(); ++it) {
    const json& p = it.value();
    const std::string name = prefix + "/" + it.key();
    out << "  " << name;
    if (p.contains("x-component")) {
      out << "  (a " << p["x-component"].get<std::string>() << " entry {\"plugin\": ...})";
    } else {
      out << "  " << config::DescribeAllowed(p).substr(std::string("expected ").size());
    }
    if (p.contains("default") && !p["default"].is_object()) out << "; default " << p["default"].dump();
    out << "\n";
    if (p.contains("description")) out << "      " << p["description"].get<std::string>() << "\n";
    DescribeSchema(p, name, out);
  }
}

int Plugins(const Args& a) {
  if (a.help) {
    std::cout << kPluginsHelp;
    return 0;
  }
  if (!a.load.empty()) {
    const auto p = loader::LoadPluginFile(a.load);
    std::cout << loader::KindName(p->kind) << "\t" << p->name << "\t" << p->version << "\tABI "
              << p->abi_major << "." << p->abi_minor << "\t" << p->file.string() << "\n";
    return 0;
  }
  loader::Registry registry;
  registry.Scan(loader::SearchPath());
  if (!a.describe.empty()) {
    for (const auto& p : registry.plugins()) {
      if (p->name != a.describe) continue;
      std::cout << p->name << " " << p->version << " (" << loader::KindName(p->kind) << ", ABI "
                << p->abi_major << "." << p->abi_minor << ")\n  " << p->summary << "\n  file "
                << p->file.string() << "\nparameters (JSON pointer inside the entry):\n";
      std::ostringstream body;
      DescribeSchema(p->schema, "", body);
      std::cout << (body.str().empty() ? "  (none)\n" : body.str());
      return 0;
    }
    const int kind = loader::KindFromName(a.describe.substr(0, a.describe.find('/')));
    throw InputError("\"" + a.describe + "\" is not a known plug-in; " +
                     (kind ? registry.KnownText(kind) : std::string("names are kind/name")) + ".");
  }
  if (a.json) {
    json list = json::array();
    for (const auto& p : registry.plugins()) {
      list.push_back({{"kind", loader::KindName(p->kind)},
                      {"name", p->name},
                      {"version", p->version},
                      {"abi", std::to_string(p->abi_major) + "." + std::to_string(p->abi_minor)},
                      {"file", p->file.string()},
                      {"summary", p->summary}});
    }
    std::cout << list.dump(2) << "\n";
  } else {
    std::printf("%-9s %-24s %-8s %-5s %s\n", "KIND", "NAME", "VERSION", "ABI", "FILE");
    for (const auto& p : registry.plugins()) {
      std::printf("%-9s %-24s %-8s %d.%-3d %s\n", loader::KindName(p->kind).c_str(), p->name.c_str(),
                  p->version.c_str(), p->abi_major, p->abi_minor, p->file.string().c_str());
    }
  }
  for (const std::string& s : registry.shadowed()) std::cerr << "shadowed (a plug-in of the same name was found first): " << s << "\n";
  for (const auto& [file, why] : registry.failures()) std::cerr << why << "\n";
  return registry.failures().empty() ? 0 : 2;
}

bool Has(const Args& a, const char* flag) {
  return std::find(a.switches.begin(), a.switches.end(), flag) != a.switches.end();
}

// A canonical recording, explicitly: trim to a span, resample to a uniform step, resize.
int ImportCanonical(const Args& a, const fs::path& source) {
  recording::Recording r = recording::Read(source);
  json processing = r.meta.contains("processing") && r.meta["processing"].is_array() ? r.meta["processing"] : json::array();
  if (a.trim_end_s >= 0) {
    std::vector<int> keep;
    for (int t = 0; t < r.num_frames(); ++t) {
      if (r.t_s[static_cast<size_t>(t)] >= a.trim_begin_s - 1e-12 && r.t_s[static_cast<size_t>(t)] <= a.trim_end_s + 1e-12) keep.push_back(t);
    }
    if (keep.size() < 3) {
      throw InputError("--trim-s " + app::Num(a.trim_begin_s, "%g") + ":" + app::Num(a.trim_end_s, "%g") + ": keeps " + std::to_string(keep.size()) +
                       " frames of " + source.string() + " (its frames span " + app::Num(r.t_s.front(), "%g") + " to " + app::Num(r.t_s.back(), "%g") +
                       " s); expected at least 3");
    }
    recording::Recording t = r;
    t.t_s.clear();
    t.positions.resize(r.positions.rows(), static_cast<Eigen::Index>(keep.size()));
    for (size_t j = 0; j < keep.size(); ++j) {
      t.t_s.push_back(r.t_s[static_cast<size_t>(keep[j])]);
      t.positions.col(static_cast<Eigen::Index>(j)) = r.positions.col(keep[j]);
    }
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
  r.meta["processing"] = processing;
  r.meta["imported_from"] = source.string();
  recording::Write(a.out, r);
  std::cout << a.out << ": " << r.num_frames() << " frames, " << r.grid.n_rows << "x" << r.grid.n_cols
            << (r.UniformStep() > 0 ? ", step " + std::to_string(r.UniformStep()) + " s" : std::string(", camera times")) << "\n";
  return 0;
}

int Import(const Args& a) {
  if (a.help) {
    std::cout << kImportHelp;
    return 0;
  }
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

int Replay(const Args& a) {
  if (a.help) {
    std::cout << kReplayHelp;
    return 0;
  }
  const fs::path config = OneConfig(a, "replay");
  if (a.recording.empty()) throw InputError("clothmpc replay needs --recording DIR; see --help");
  const recording::Recording rec = recording::Read(a.recording);
  runner::ReplayOptions options;
  options.drive = runner::ParseDrive(a.drive);
  try {
    runner::ResolveDrive(rec, options.drive);
  } catch (const InputError& e) {
    throw InputError(a.recording + ": ", e);
  }
  runner::ValidatedConfig cfg = runner::LoadAndValidate(config, a.sets, false);
  // A config that states /controller/ts_s (a fitted model is discrete at its own step): the
  // model steps at it and is compared at each frame's time. Otherwise uniform frames give the
  // step (one model step per frame, the authors'), and camera frame times the default Ts.
  const double config_ts = cfg.doc.value["controller"]["ts_s"].get<double>();
  const double dt = cfg.doc.origin.count("/controller/ts_s") > 0 || !(rec.UniformStep() > 0) ? config_ts : rec.UniformStep();
  std::unique_ptr<loader::ModelComponent> model = runner::CreateModel(cfg, a.model, dt);
  // The horizon first: it is how the MPC uses the model (every Ts, Hp Ts ahead of the estimate).
  const bool horizon = !Has(a, "--no-horizon");
  runner::HorizonOptions hopt;
  hopt.replay = options;
  hopt.velocity = runner::ParseVelocityEstimate(a.velocity);
  hopt.every_s = a.horizon_every_s;
  hopt.start = runner::ParseHorizonStart(a.horizon_start);
  {
    const json& v = cfg.doc.value;
    hopt.vision_weight = v.contains("observer") && v["observer"].is_object() ? v["observer"].value("vision_weight", 0.2) : 0.2;
  }
  hopt.horizon_s = a.horizon_s > 0 ? a.horizon_s
                                   : cfg.doc.value["controller"]["horizon_steps"].get<double>() *
                                         cfg.doc.value["controller"]["ts_s"].get<double>();
  std::optional<runner::HorizonResult> hr;
  if (horizon) {
    try {
      hr = runner::HorizonReplay(*model, rec, hopt);
    } catch (const InputError& e) {
      throw InputError(a.recording + ": ", e);
    }
  }
  const runner::ReplayResult r = runner::Replay(*model, rec, options);
  const fs::path out = a.out.empty() ? fs::path("runs") / ("replay_" + fs::path(a.recording).filename().string()) : fs::path(a.out);
  json about = {{"config", config.string()}, {"model", model->name()}, {"recording", a.recording},
                {"ts_s", dt}, {"n_rows", r.grid.n_rows}, {"n_cols", r.grid.n_cols},
                {"drive", runner::DriveName(r.drive)}, {"model_steps", r.model_steps},
                {"frames_uniform_at_model_step", r.per_frame}};
  // Provenance: the recording as it was (grid, timing, the import's processing), what the
  // replay did to it, and the parameters the model ran with and where its entry came from.
  {
    const bool nested = (rec.grid.n_rows - 1) % std::max(1, r.grid.n_rows - 1) == 0 &&
                        (rec.grid.n_cols - 1) % std::max(1, r.grid.n_cols - 1) == 0;
    json recording_info = {{"n_rows", rec.grid.n_rows}, {"n_cols", rec.grid.n_cols}, {"frames", rec.num_frames()},
                           {"uniform_step_s", rec.UniformStep() > 0 ? json(rec.UniformStep()) : json(nullptr)},
                           {"processing", rec.meta.value("processing", json::array())}};
    if (rec.grid.n_rows != r.grid.n_rows || rec.grid.n_cols != r.grid.n_cols) {
      recording_info["brought_to_model_grid"] = nested ? "nested sub-mesh (every node is a recorded node)"
                                                       : "bilinear resampling over (row, col)";
    }
    about["recording_as_read"] = recording_info;
    json parameters = json::object();
    const std::vector<std::string> names = model->ParamNames();
    const Eigen::VectorXd values = model->Params();
    for (size_t i = 0; i < names.size(); ++i) parameters[names[i]] = values[static_cast<Eigen::Index>(i)];
    about["parameters"] = parameters;
    about["model_entry"] = cfg.doc.value.value(json::json_pointer(a.model), json());
    about["model_entry_from"] = cfg.doc.OriginOf(a.model);
    // The keys the config (or --set) gave; every other one is the plug-in's default, and a
    // parameter given by neither comes from the plug-in's own source (the linear COM's LUT row
    // for its n and Ts, the data pack's model/ThetaMdl_LUT.csv unless lut_file says otherwise).
    json given = json::array();
    for (const auto& [pointer, file] : cfg.doc.origin) {
      const std::string prefix = a.model + "/";
      if (pointer.rfind(prefix, 0) == 0 && pointer.find('/', prefix.size()) == std::string::npos) {
        given.push_back(pointer.substr(prefix.size()));
      }
    }
    about["model_entry_keys_given"] = given;
  }
  if (hr) {
    about["horizon"] = runner::HorizonJson(*hr);
    runner::WriteHorizonCsv(out, *hr);  // the folder exists after this; replay.json comes last
  }
  runner::WriteReplay(out, r, about);
  std::printf("%s on %s (%dx%d, %d frames, Ts %.0f ms)\n", model->name().c_str(), a.recording.c_str(), r.grid.n_rows,
              r.grid.n_cols, static_cast<int>(r.t_s.size()), dt * 1e3);
  if (hr) {
    std::printf("  at the horizon %.2f s (%zu starts, velocity %s): lower corners %.2f cm; rigid %.2f cm (skill %+.2f), "
                "constant velocity %.2f cm (skill %+.2f)%s\n",
                hr->horizon_s, hr->starts.size(), runner::VelocityEstimateName(hr->velocity), hr->model.at_horizon_m * 100,
                hr->rigid.at_horizon_m * 100, hr->skill_vs_rigid(), hr->constant_velocity.at_horizon_m * 100,
                hr->skill_vs_constant_velocity(), hr->skill_vs_rigid() > 0 ? "" : " (the model does NOT beat the rigid baseline)");
  }
  std::printf("  open loop from frame 0: reward %.4f cm^2, lower-corner RMSE %.2f cm\n", r.reward, r.lower_corner_rmse_m * 100);
  std::printf("  no-model baseline (lower corners rigid with the grasp): %.2f cm; skill %+.2f%s\n",
              r.rigid_lower_corner_rmse_m * 100, r.skill_vs_rigid,
              r.skill_vs_rigid > 0 ? "" : " (the model does NOT beat the baseline)");
  std::printf("  wrote %s/{replay.json, replay.csv, node_error.csv%s}\n", out.string().c_str(), hr ? ", horizon.csv" : "");
  return 0;
}

int Schema(const Args& a) {
  if (a.help) {
    std::cout << "usage: clothmpc schema\n\nPrints the config contract: every fixed path with "
                 "its type, default and meaning.\n";
    return 0;
  }
  DescribeSchema(runner::ExperimentSchema(), "", std::cout);
  return 0;
}

int Main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "-h" || command == "help") {
    std::cout << kUsage;
    return 0;
  }
  if (command == "--version") {
    std::cout << "clothmpc " << kVersion << " (plug-in ABI " << CLOTHMPC_ABI_MAJOR << "."
              << CLOTHMPC_ABI_MINOR << ")\n";
    return 0;
  }
  if (command == "report") return app::ReportCommand(argc, argv, 2);  // parses its own options
  if (command == "learn") return app::LearnCommand(argc, argv, 2);  // parses its own options
  if (command == "sweep") return app::SweepCommand(argc, argv, 2);  // parses its own options
  if (command == "plot") return app::PlotCommand(argc, argv, 2);  // parses its own options
  if (command == "replay-closed-loop") return app::ReplayClosedLoopCommand(argc, argv, 2);
  if (command == "sim-vs-real") return app::SimVsRealCommand(argc, argv, 2);  // parses its own options
  if (command == "synth") return app::SynthCommand(argc, argv, 2);        // parses its own options
  if (command == "diagnose") return app::DiagnoseCommand(argc, argv, 2);  // parses its own options
  if (command == "import" && app::WantsRosbagImport(argc, argv, 2)) return app::ImportRosbagCommand(argc, argv, 2);
  const Args args = Parse(argc, argv, 2);
  if (command == "run") return Run(args);
  if (command == "validate") return Validate(args);
  if (command == "plugins") return Plugins(args);
  if (command == "schema") return Schema(args);
  if (command == "import") return Import(args);
  if (command == "replay") return Replay(args);
  throw InputError("unknown command \"" + command + "\"; commands: run, validate, plugins, import, replay, synth, diagnose, replay-closed-loop, report, learn, sweep, plot, schema");
}

}  // namespace
}  // namespace clothmpc

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f) then fails the write with EFBIG, which the atomic writer
  // reports like a full disk, instead of killing the process mid-file.
  std::signal(SIGXFSZ, SIG_IGN);
  try {
    return clothmpc::Main(argc, argv);
  } catch (const clothmpc::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "clothmpc: " << e.what() << "\n";
    return 1;
  }
}
