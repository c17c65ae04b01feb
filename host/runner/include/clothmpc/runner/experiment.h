// One experiment: a validated config, the plug-ins it names, the reference, the components.
// Everything that can be wrong with the input is found here, before anything is written.
#ifndef CLOTHMPC_RUNNER_EXPERIMENT_H_
#define CLOTHMPC_RUNNER_EXPERIMENT_H_

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/config/config.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/loader/host_services.h"
#include "clothmpc/loader/registry.h"
#include "clothmpc/mpc/controller.h"
#include "clothmpc/reference/trajectory.h"
#include "clothmpc/runner/experiment_spec.h"

namespace clothmpc::runner {

/// The host's schema of the config contract.
const nlohmann::json& ExperimentSchema();

/// ExperimentSchema with every "required" dropped, defaults and ranges kept: a replay's config
/// needs only its model entry (LoadAndValidate, require_closed_loop_keys = false), a run
/// record only what it states (run_record.h).
nlohmann::json ExperimentSchemaWithoutRequired();

/// A loaded, validated config with every default filled and the registry it was checked with.
struct ValidatedConfig {
  config::Document doc;
  loader::Registry registry;
};

/// The folders of the config's `/plugin_path`, each relative one resolved against the folder of
/// the file that set it. Entries that are not strings are left to the schema.
/// @throws InputError `FILE: /plugin_path/I = "x"; ...` for an entry that names no folder (a
///         file, or nothing): a plug-in folder that is not one would be searched in vain.
std::vector<std::filesystem::path> PluginFolders(const config::Document& doc);

/// Loads CONFIG, applies the --set overrides, scans the plug-in search path (including the
/// config's plugin_path) and validates everything.
/// @throws InputError with one line per problem (`FILE: /pointer = value; allowed`).
ValidatedConfig LoadAndValidate(const std::filesystem::path& config_path,
                                const std::vector<std::string>& sets,
                                bool require_closed_loop_keys = true);

/// The same with overrides that each name their origin (config::ApplySet), so that an error in a
/// value a recording carries names the recording's file and line, not --set.
ValidatedConfig LoadAndValidateOverrides(const std::filesystem::path& config_path,
                                         const std::vector<config::Override>& overrides,
                                         bool require_closed_loop_keys = true);

/// Removes from a validated experiment document what LoadAndValidate appended from
/// /disturbances (the camera blocks of /sensor/occluders, the pushes of /robot/pushes, the wind's
/// effect/wind of /som/effects), so that a config written from it and loaded again does not get
/// them twice (each push would act twice).
void StripInjectedDisturbances(nlohmann::json& resolved);

/// Creates the model of the experiment's component entry at `pointer` ("/som", "/com" or
/// "/bsom": spec.components) with Ts = ts_s and the experiment's /seed (for replays).
/// @throws InputError naming the entry.
std::unique_ptr<loader::ModelComponent> CreateModel(const ValidatedConfig& cfg, const ExperimentSpec& spec,
                                                    const std::string& pointer, double ts_s);

/// The same, parsing the experiment's spec first.
std::unique_ptr<loader::ModelComponent> CreateModel(const ValidatedConfig& cfg,
                                                    const std::string& pointer, double ts_s);

/// The model of `entry`, a model entry {"plugin": "model/<name>", ...} of any validated document
/// (an experiment's component, a learn config's /model, an entry with the effects `clothmpc
/// diagnose` added), with the document's seed `seed`; errors name `pointer` in `cfg`'s file.
std::unique_ptr<loader::ModelComponent> CreateModel(const ValidatedConfig& cfg,
                                                    const std::string& pointer, double ts_s,
                                                    const nlohmann::json& entry, uint64_t seed);

/// The host's services for plug-ins during create (nested components) over `registry`, with
/// the effect wrapper for a nested model entry with "effects" (effect_model.h).
std::unique_ptr<loader::HostServices> MakeHostServices(const loader::Registry* registry,
                                                       nlohmann::json context);

/// Everything a closed-loop run needs, created from a validated config.
struct Experiment {
  ValidatedConfig cfg;  ///< the document is only written out (config.resolved.json) and names places in messages
  ExperimentSpec spec;  ///< what the host reads of it (ParseExperimentSpec)
  std::unique_ptr<loader::HostServices> host;  ///< outlives every component
  reference::Trajectory trajectory;
  double ts_s = 0;  ///< spec.controller.ts_s
  double cloth_width_m = 0;
  nlohmann::json context;  ///< the base context handed to every plug-in
  mpc::ProblemOptions problem_options;
  mpc::WarmStart warm_start = mpc::WarmStart::kShifted;
  mpc::Parametrisation parametrisation = mpc::Parametrisation::kCorners;
  int lead = 0;       ///< reference alignment offset (matlab = 1)
  int num_steps = 0;  ///< control steps to run
  std::unique_ptr<loader::ModelComponent> com, som;
  std::unique_ptr<loader::SolverComponent> solver;
  std::unique_ptr<loader::ObserverComponent> observer;
  std::unique_ptr<loader::RobotComponent> robot;
  std::unique_ptr<loader::SensorComponent> sensor;

  /// The hard limit of one solve: /controller/timeout_s, else T_s H_p / 4 (paper Sec. III-C).
  double HardLimitS() const {
    return spec.controller.timeout_s > 0 ? spec.controller.timeout_s : ts_s * problem_options.horizon_steps / 4.0;
  }
};

/// Creates the components. Creation failures are input errors naming the config entry.
/// @throws InputError.
std::unique_ptr<Experiment> Build(ValidatedConfig cfg);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_EXPERIMENT_H_
