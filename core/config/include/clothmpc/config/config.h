// The config contract (docs/configuration.md): one JSON file wires one experiment.
// Loading resolves `/extends` chains (a base file whose values this file overrides,
// recursively), applies `--set /pointer=value` overrides, and remembers which file set each
// value so that every error can name it: `FILE: /json/pointer = value; what is allowed`.
#ifndef CLOTHMPC_CONFIG_CONFIG_H_
#define CLOTHMPC_CONFIG_CONFIG_H_

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace clothmpc::config {

/// A resolved config and where each value came from.
struct Document {
  nlohmann::json value;
  std::filesystem::path path;  ///< the top-level file
  /// JSON pointer -> the file (or "--set") that last wrote it; objects are recorded too.
  std::map<std::string, std::string> origin;

  /// The file that set `pointer`, or of its nearest recorded ancestor.
  std::string OriginOf(const std::string& pointer) const;
  /// Folder of the file that set `pointer` (relative paths in a value resolve there).
  std::filesystem::path DirOf(const std::string& pointer) const;
};

/// Reads `path`, following `/extends` (relative to the file that names it) and merging
/// objects recursively (arrays and scalars are replaced). The result has no `/extends`.
/// @throws InputError for a missing or unreadable file, a directory, invalid JSON or UTF-8
///         ("FILE:LINE:COL: ..."), a top level that is not an object, or a cyclic chain.
Document Load(const std::filesystem::path& path);

/// Reads one JSON file whose top level must be an object, with the loader's errors (no such
/// file, a directory, unreadable, empty, `FILE:LINE:COL` for bad JSON, not an object).
/// @throws InputError.
nlohmann::json ReadJsonObjectFile(const std::filesystem::path& path);

/// Applies one `--set /json/pointer=value` override. The value is parsed as JSON and taken
/// as a string when it is not valid JSON (so `--set /solver/plugin=solver/nlopt` works).
/// `origin` is where the value came from, as errors about it name it: "--set" for the user's,
/// or the file (and line) of a value that a recording carries (`clothmpc replay-closed-loop`).
/// @throws InputError for a malformed assignment.
void ApplySet(Document& doc, const std::string& assignment, const std::string& origin = "--set");

/// An override and where it came from (see ApplySet).
struct Override {
  std::string assignment;
  std::string origin = "--set";
};

/// Escapes one JSON-pointer token (RFC 6901: ~ -> ~0, / -> ~1).
std::string EscapeToken(const std::string& key);

/// Renders a value for an error message (compact, at most ~60 characters).
std::string ValueText(const nlohmann::json& value);

/// Formats the canonical one-line error for `pointer`.
std::string FormatIssue(const Document& doc, const std::string& pointer,
                        const std::string& value_text, const std::string& allowed);

}  // namespace clothmpc::config

#endif  // CLOTHMPC_CONFIG_CONFIG_H_
