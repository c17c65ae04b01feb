// Small pieces shared by `clothmpc learn model` and `clothmpc learn controller`.
#ifndef CLOTHMPC_APP_LEARN_UTIL_H_
#define CLOTHMPC_APP_LEARN_UTIL_H_

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/config/config.h"
#include "clothmpc/config/schema.h"
#include "command_line.h"
#include "python_script.h"

namespace clothmpc::app {

/// The issues' messages, one per line.
std::vector<std::string> IssueLines(const std::vector<config::Issue>& issues);

/// `FILE: /pointer = value; allowed` for the value at `pointer` of `doc`.
std::string Issue(const config::Document& doc, const std::string& pointer, const std::string& allowed);

/// The -j N of a learning command: 1 when not given.
/// @throws InputError for a value that is not an integer in [1, 256].
int JobsArg(const ParsedArgs& args);

/// printf-formatted number (the CSV and Markdown tables).
std::string Num(double v, const char* fmt = "%.15g");

/// A learning folder holds one config: writes `out/config.resolved.json`, or, when it exists,
/// checks that it is the same config (descriptions aside), so a resume continues the same run.
/// @throws InputError when the folder holds another config; RuntimeError on I/O failure.
void CheckOrWriteResolvedConfig(const nlohmann::json& resolved, const std::filesystem::path& out);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_LEARN_UTIL_H_
