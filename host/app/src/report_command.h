// `clothmpc report RUN_DIR`: the error decomposition of the paper's Sec. V-F ("Error
// Analysis") over one run folder (config.resolved.json, log.csv, kpis.json), written to
// report.json and report.md, and the plot of Fig. new_exps_err (tools/plot/run_report.py).
#ifndef CLOTHMPC_APP_REPORT_COMMAND_H_
#define CLOTHMPC_APP_REPORT_COMMAND_H_

#include <filesystem>

#include <nlohmann/json.hpp>

namespace clothmpc::app {

/// The report of one run folder as `clothmpc report DIR --no-plot` writes it (report.json and
/// report.md, atomically), printing nothing; returns report.json's content.
/// @throws InputError (a missing or malformed run file, "FILE:LINE: ..."); RuntimeError when
///         writing fails.
nlohmann::json WriteRunReport(const std::filesystem::path& dir);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_REPORT_COMMAND_H_
