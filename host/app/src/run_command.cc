// `clothmpc run`, `validate`, `plugins` and `schema`: one experiment, its config and the plug-ins.
#include "commands.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/common/error.h"
#include "clothmpc/common/interrupt.h"
#include "clothmpc/config/schema.h"
#include "clothmpc/loader/registry.h"
#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/mesh_log.h"
#include "clothmpc/view/run_markers.h"
#include "rosbag_command.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string OneConfig(const ParsedArgs& a, const char* command) {
  if (a.positional().size() != 1) {
    throw InputError(std::string("clothmpc ") + command + " takes exactly one CONFIG; see --help");
  }
  return a.positional()[0];
}

int Run(const ParsedArgs& a) {
  const fs::path config = OneConfig(a, "run");
  const bool quiet = a.Has("--quiet");
  runner::ValidatedConfig cfg = runner::LoadAndValidate(config, a.All("--set"));
  std::unique_ptr<runner::Experiment> ex = runner::Build(std::move(cfg));
  const runner::OutputSpec& output = ex->spec.output;
  fs::path out = a.Get("--out");
  if (out.empty()) out = output.dir;
  if (out.empty()) out = fs::path("runs") / config.stem();
  using Progress = runner::OutputSpec::Progress;
  runner::RunOptions options;
  options.progress = !quiet && (output.progress == Progress::kOn || (output.progress == Progress::kAuto && ::isatty(2)));
  std::unique_ptr<RunBagRecorder> bag;  // /output/rosbag: run.bag beside log.csv
  if (output.rosbag) {
    bag = std::make_unique<RunBagRecorder>(out);
    bag->Settings(ex->spec);
    options.tap = bag->tap();
  }
  std::unique_ptr<view::RunMarkers> markers;  // robot/wam_ros: the estimate etc. for RViz (docs/viewer.md)
  if (ex->robot->name() == "robot/wam_ros") {
    markers = std::make_unique<view::RunMarkers>(ex->trajectory, options.tap);
    options.tap = markers.get();
  }
  std::unique_ptr<runner::MeshRecorder> meshes;  // /output/mesh_every_steps: mesh_log.json
  if (const int every = output.mesh_every_steps; every > 0) {
    meshes = std::make_unique<runner::MeshRecorder>(every, ex->ts_s, options.tap);
    options.tap = meshes.get();
  }
  // SIGINT / SIGTERM stop the loop at its next step and keep the record (docs/reliability.md,
  // "Stop safely"): installed only now, so that a signal while loading ends the command at once,
  // and before the header, which tells a supervisor that the run has begun.
  InstallInterruptHandlers();
  options.interrupt = &InterruptSignal;
  if (!quiet) {
    std::cout << "clothmpc run " << config.string() << "\n  " << ex->trajectory.name << " ("
              << ex->trajectory.size() << " rows), COM " << ex->com->name() << " "
              << ex->com->n_rows() << "x" << ex->com->n_cols() << ", SOM " << ex->som->name() << " "
              << ex->som->n_rows() << "x" << ex->som->n_cols() << ", solver " << ex->solver->name()
              << ", Ts " << ex->ts_s * 1e3 << " ms, Hp " << ex->problem_options.horizon_steps
              << ", clock " << (ex->spec.wall_clock ? "wall" : "deterministic") << std::endl;
  }
  const runner::RunResult result = runner::RunClosedLoop(*ex, options);
  if (meshes) runner::WriteMeshLog(out, meshes->log());  // before kpis.json, which marks a finished run
  runner::WriteRun(out, *ex, result);
  if (bag) bag->Finish();
  const runner::Kpis& k = result.kpis;
  if (k.interrupted_by != 0) {
    std::fprintf(stderr, "clothmpc run: stopped by %s after %d of %d steps; the robot was commanded to hold; "
                 "wrote %s/{config.resolved.json, log.csv, kpis.json%s%s} (kpis.json: \"interrupted\": true)\n",
                 InterruptSignalName(k.interrupted_by), k.steps, k.steps_planned, out.string().c_str(),
                 meshes ? ", mesh_log.json" : "", bag ? ", run.bag" : "");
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
  if (!quiet) {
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
    std::printf("  wrote %s/{config.resolved.json, log.csv, kpis.json%s%s}\n", out.string().c_str(),
                meshes ? ", mesh_log.json" : "", bag ? ", run.bag" : "");
  }
  return status;
}

int Validate(const ParsedArgs& a) {
  const fs::path config = OneConfig(a, "validate");
  runner::ValidatedConfig cfg = runner::LoadAndValidate(config, a.All("--set"));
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

int Plugins(const ParsedArgs& a) {
  if (!a.positional().empty()) throw InputError("clothmpc plugins takes no operand; see clothmpc plugins --help");
  if (a.Has("--load")) {
    const auto p = loader::LoadPluginFile(a.Get("--load"));
    std::cout << loader::KindName(p->kind) << "\t" << p->name << "\t" << p->version << "\tABI "
              << p->abi_major << "." << p->abi_minor << "\t" << p->file.string() << "\n";
    return 0;
  }
  loader::Registry registry;
  registry.Scan(loader::SearchPath());
  if (const std::string describe = a.Get("--describe"); !describe.empty()) {
    for (const auto& p : registry.plugins()) {
      if (p->name != describe) continue;
      std::cout << p->name << " " << p->version << " (" << loader::KindName(p->kind) << ", ABI "
                << p->abi_major << "." << p->abi_minor << ")\n  " << p->summary << "\n  file "
                << p->file.string() << "\nparameters (JSON pointer inside the entry):\n";
      std::ostringstream body;
      DescribeSchema(p->schema, "", body);
      std::cout << (body.str().empty() ? "  (none)\n" : body.str());
      return 0;
    }
    const int kind = loader::KindFromName(describe.substr(0, describe.find('/')));
    throw InputError("\"" + describe + "\" is not a known plug-in; " +
                     (kind ? registry.KnownText(kind) : std::string("names are kind/name")) + ".");
  }
  if (a.Has("--json")) {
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

int Schema(const ParsedArgs& a) {
  if (!a.positional().empty()) throw InputError("clothmpc schema takes no operand; see clothmpc schema --help");
  DescribeSchema(runner::ExperimentSchema(), "", std::cout);
  return 0;
}
}  // namespace

const CommandSpec& RunSpec() {
  static const CommandSpec spec = {
      "run",
      "one closed-loop experiment",
      {{"CONFIG"}},
      "Runs one closed-loop experiment. The config is validated completely before anything\n"
      "runs; nothing is written for a bad config (exit 2). DIR (default: /output/dir, else\n"
      "runs/<config name>) receives config.resolved.json, log.csv and kpis.json, each written\n"
      "atomically. --set overrides one value (JSON, or a bare string), e.g.\n"
      "  clothmpc run configs/default.json --set /controller/horizon_steps=20\n"
      "  clothmpc run configs/default.json --set /solver/plugin=solver/nlopt\n",
      {kSetFlag,
       {"--out", "DIR", "the run folder (default: /output/dir, else runs/<config name>)"},
       {"--quiet", "", "print nothing but faults", false, {"-q"}}},
      ""};
  return spec;
}

const CommandSpec& ValidateSpec() {
  static const CommandSpec spec = {
      "validate",
      "check a config and print it resolved",
      {{"CONFIG"}},
      "Checks a config as `run` would (schema, plug-ins, files, component creation) and\n"
      "prints the resolved config with every default filled. Writes nothing.\n",
      {kSetFlag},
      ""};
  return spec;
}

const CommandSpec& PluginsSpec() {
  static const CommandSpec spec = {
      "plugins",
      "the plug-ins on the search path",
      {{""}},
      "Lists every plug-in on the search path: kind, name, version, ABI, file.\n"
      "Files on the search path that fail to load are reported on stderr (exit 2).\n",
      {{"--json", "", "the list as JSON"},
       {"--describe", "NAME", "its parameters with defaults and units"},
       {"--load", "FILE", "load one file and check it (exit 2 with the reason if it is broken)"}},
      ""};
  return spec;
}

const CommandSpec& SchemaSpec() {
  static const CommandSpec spec = {"schema",
                                   "the config contract",
                                   {{""}},
                                   "Prints the config contract: every fixed path with its type, default and meaning.\n",
                                   {},
                                   ""};
  return spec;
}

int RunCommand(const ParsedArgs& args) { return Run(args); }
int ValidateCommand(const ParsedArgs& args) { return Validate(args); }
int PluginsCommand(const ParsedArgs& args) { return Plugins(args); }
int SchemaCommand(const ParsedArgs& args) { return Schema(args); }

}  // namespace clothmpc::app
