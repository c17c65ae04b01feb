// The closed loop of the paper's control scheme (Fig. "closed-loop control scheme"), one
// control step in the order of docs/architecture.md: reference window ->
// estimate -> controller -> robot -> grasp -> SOM -> sensor -> observer -> log.
#ifndef CLOTHMPC_RUNNER_CLOSED_LOOP_H_
#define CLOTHMPC_RUNNER_CLOSED_LOOP_H_

#include <filesystem>

#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/run_result.h"

namespace clothmpc::runner {

/// Runs the experiment to the end of its reference, or until options.interrupt asks it to stop.
/// @throws RuntimeError on plug-in failure.
RunResult RunClosedLoop(Experiment& ex, const RunOptions& options);

/// Writes config.resolved.json, log.csv and kpis.json into `dir` (created), each atomically.
void WriteRun(const std::filesystem::path& dir, const Experiment& ex, const RunResult& result);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_CLOSED_LOOP_H_
