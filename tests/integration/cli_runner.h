// Runs the clothmpc binary as a user would and captures its exit status and output.
#ifndef CLOTHMPC_TESTS_INTEGRATION_CLI_RUNNER_H_
#define CLOTHMPC_TESTS_INTEGRATION_CLI_RUNNER_H_

#include <filesystem>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace clothmpc::testing {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs `clothmpc <args>` from the source directory (so configs/... resolve) with `env`
/// prefixed (e.g. "CLOTHMPC_PLUGIN_PATH=/x").
CliResult RunCli(const std::string& args, const std::string& env = "");

/// The same from `working_dir` (RunCli runs from the source folder).
CliResult RunCliIn(const std::filesystem::path& working_dir, const std::string& args, const std::string& env = "");

/// A fresh, empty temporary folder for one test; removed when the process exits with every test
/// passed, kept (and named on stderr) when one failed.
std::filesystem::path FreshDir(const std::string& name);

std::string ReadFile(const std::filesystem::path& p);
nlohmann::json ReadJson(const std::filesystem::path& p);
void WriteFile(const std::filesystem::path& p, const std::string& text);

/// The finished runs of a sweep folder (OUT/runs/<hash> holding kpis.json) and when their
/// kpis.json was written (a rerun changes it).
std::map<std::string, std::filesystem::file_time_type> FinishedRuns(const std::filesystem::path& out);

/// The authors' data pack ($CLOTHMPC_DATA, else <source>/../shared/data).
std::filesystem::path DataPack();

}  // namespace clothmpc::testing

#endif  // CLOTHMPC_TESTS_INTEGRATION_CLI_RUNNER_H_
