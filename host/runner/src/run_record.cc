// A finished run folder read as a run reads its config (run_record.h).
#include "clothmpc/runner/run_record.h"

#include <algorithm>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/config/schema.h"
#include "clothmpc/loader/registry.h"
#include "clothmpc/runner/mesh_log.h"

namespace clothmpc::runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The recorded /plugin_path folders that are there: a relative one was resolved against the
// config the run was started with, which the record does not name.
std::vector<fs::path> RecordedPluginFolders(const config::Document& doc) {
  std::vector<fs::path> folders;
  const json& v = doc.value;
  if (!v.contains("plugin_path") || !v["plugin_path"].is_array()) return folders;
  for (const json& p : v["plugin_path"]) {
    std::error_code ec;
    if (p.is_string() && fs::is_directory(p.get<std::string>(), ec)) folders.emplace_back(p.get<std::string>());
  }
  return folders;
}

// kpis.json: the run's last file, so its absence means the run did not finish.
json ReadKpis(const fs::path& file) {
  const char* unfinished = "the run did not finish (kpis.json is written last)";
  std::string text;
  try {
    text = ReadInputFile(file, kMaxJsonFileBytes, "a JSON file");
  } catch (const InputError& e) {
    throw InputError(e.issues().front() + "; " + unfinished);
  }
  json kpis;
  try {
    kpis = json::parse(text);
  } catch (const json::parse_error& e) {
    // nlohmann reports a byte offset; a line for the one-line error.
    const size_t at = std::min<size_t>(e.byte, text.size());
    const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(at), '\n');
    throw InputError(file.string() + ":" + std::to_string(line) + ": not valid JSON");
  }
  if (!kpis.is_object()) throw InputError(file.string() + ": is " + std::string(kpis.type_name()) + "; expected a JSON object");
  return kpis;
}

}  // namespace

ValidatedConfig ValidateRecordedConfig(config::Document doc) {
  ValidatedConfig out;
  out.doc = std::move(doc);
  out.registry.Scan(loader::SearchPath(RecordedPluginFolders(out.doc)));
  // A plug-in on the search path checks its entry as in the run; one that is not (a real run's
  // robot built on the lab's machine) leaves it as recorded: its keys are its own, and no
  // reader of a record looks into them for a setting of the host's.
  static const json kAsRecorded = {{"type", "object"}, {"additionalProperties", true}};
  config::Validator validator([&](const std::string& kind, const std::string& name, std::string*) -> const json* {
    const loader::Plugin* p = out.registry.Find(loader::KindFromName(kind), name);
    return p != nullptr ? &p->schema : &kAsRecorded;
  });
  const std::vector<config::Issue> issues = validator.Validate(out.doc, ExperimentSchemaWithoutRequired());
  if (!issues.empty()) {
    std::vector<std::string> lines;
    for (const config::Issue& i : issues) lines.push_back(i.message);
    throw InputError(lines);
  }
  return out;
}

RunRecord ReadRunRecord(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": not a run folder (no such directory)");
  RunRecord r;
  r.dir = dir;
  r.config_file = dir / "config.resolved.json";
  r.log_file = dir / "log.csv";
  r.kpis_file = dir / "kpis.json";
  if (fs::exists(dir / kMeshLogFile, ec)) r.mesh_log_file = dir / kMeshLogFile;
  if (fs::exists(dir / "run.bag", ec)) r.bag_file = dir / "run.bag";
  try {
    CheckInputFile(r.config_file, kMaxJsonFileBytes, "a JSON file");
  } catch (const InputError& e) {
    throw InputError(e.issues().front() + "; a run folder holds config.resolved.json, log.csv, kpis.json");
  }
  r.cfg = ValidateRecordedConfig(config::Load(r.config_file));
  r.spec = ParseExperimentSpec(r.cfg.doc);
  r.kpis = ReadKpis(r.kpis_file);
  return r;
}

}  // namespace clothmpc::runner
