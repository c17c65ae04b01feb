// A finished run folder read as a run reads its config: config.resolved.json through the
// experiment's validation and ParseExperimentSpec, kpis.json, and the folder's files.
//
// The commands that take a run folder (`clothmpc report`, `clothmpc view`, `clothmpc
// replay-closed-loop`, `clothmpc sim-vs-real`) read its settings here, typed, and never by key
// from the document: the schema stays the one place of every default (experiment_spec.h,
// docs/architecture.md "The typed experiment").
#ifndef CLOTHMPC_RUNNER_RUN_RECORD_H_
#define CLOTHMPC_RUNNER_RUN_RECORD_H_

#include <filesystem>

#include <nlohmann/json.hpp>

#include "clothmpc/config/config.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/experiment_spec.h"

namespace clothmpc::runner {

/// A run folder as `clothmpc run` writes it (closed_loop.h, WriteRunOutput).
struct RunRecord {
  std::filesystem::path dir;
  std::filesystem::path config_file;    ///< config.resolved.json
  std::filesystem::path log_file;       ///< log.csv (its existence is its reader's to check)
  std::filesystem::path kpis_file;      ///< kpis.json
  std::filesystem::path mesh_log_file;  ///< mesh_log.json; empty when the run wrote none
  std::filesystem::path bag_file;       ///< run.bag; empty when the run wrote none
  /// The recorded document, validated: only written out (a copy of the folder) and naming
  /// places in messages, as Experiment::cfg.
  ValidatedConfig cfg;
  ExperimentSpec spec;  ///< what a command reads of the run's settings
  nlohmann::json kpis;  ///< kpis.json, an object
};

/// Reads the run folder `dir`: config.resolved.json as ValidateRecordedConfig validates it, parsed by
/// ParseExperimentSpec, then kpis.json.
/// @throws InputError one line naming the file (and the JSON pointer of a bad value): no such
///         folder, a config the schema refuses, "kpis.json: no such file; the run did not
///         finish (kpis.json is written last)".
RunRecord ReadRunRecord(const std::filesystem::path& dir);

/// Validates a recorded, already resolved config document as a run's config is validated, with
/// what a record needs relaxed: no key is required (a run of an older schema, or the form
/// `clothmpc sim-vs-real` gives a real run, states only what it knows; the schema fills the
/// rest), /disturbances are not handed to the components again (the record holds them there
/// already), a /plugin_path folder that is not there is skipped, and the entry of a plug-in
/// not on the search path is taken as recorded (a real run's robot, built elsewhere).
/// @throws InputError with one line per problem (`FILE:LINE: /pointer = value; allowed`).
ValidatedConfig ValidateRecordedConfig(config::Document doc);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_RUN_RECORD_H_
