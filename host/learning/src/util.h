// Small pieces shared by the model and the controller learning (host/learning).
#ifndef CLOTHMPC_LEARNING_UTIL_H_
#define CLOTHMPC_LEARNING_UTIL_H_

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/config/config.h"
#include "clothmpc/config/schema.h"

namespace clothmpc::learning {

/// The issues' messages, one per line.
std::vector<std::string> IssueLines(const std::vector<config::Issue>& issues);

/// `FILE: /pointer = value; allowed` for the value at `pointer` of `doc`.
std::string Issue(const config::Document& doc, const std::string& pointer, const std::string& allowed);

/// printf-formatted number (the CSV and Markdown tables).
std::string Num(double v, const char* fmt = "%.15g");

/// A learning folder holds one config: writes `out/config.resolved.json`, or, when it exists,
/// checks that it is the same config (descriptions aside), so a resume continues the same run.
/// @throws InputError when the folder holds another config; RuntimeError on I/O failure.
void CheckOrWriteResolvedConfig(const nlohmann::json& resolved, const std::filesystem::path& out);

}  // namespace clothmpc::learning

#endif  // CLOTHMPC_LEARNING_UTIL_H_
