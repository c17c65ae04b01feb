// Validation of config values against a JSON schema (the subset clothmpc uses) that also
// fills every default, so the run can write its fully resolved config.
//
// Keywords: type (string or list), properties, required, additionalProperties (omitted =
// false: unknown keys are errors), default, minimum, maximum, exclusiveMinimum,
// exclusiveMaximum, enum, items, minItems, maxItems, description, unit (annotation),
// and two extensions:
//   "x-component": "<kind>"  the value is a component entry {"plugin": "<kind>/<name>", ...}
//                            validated against that plug-in's own schema (via the resolver);
//                            a "model" entry may also hold "effects": a list of "effect"
//                            entries, each validated against its plug-in's schema;
//   "x-file": true           the string is a path that must exist; relative paths resolve
//                            against the folder of the file that set it, and the resolved
//                            config holds the absolute path.
#ifndef CLOTHMPC_CONFIG_SCHEMA_H_
#define CLOTHMPC_CONFIG_SCHEMA_H_

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/config/config.h"

namespace clothmpc::config {

/// One validation failure, already formatted as `FILE: /pointer = value; allowed`.
struct Issue {
  std::string pointer;
  std::string message;
};

/// Returns the schema of plug-in `name` of `kind`, or throws InputError-free failure by
/// returning nullptr and writing `allowed` (e.g. the list of known plug-ins of that kind).
using ComponentResolver = std::function<const nlohmann::json*(
    const std::string& kind, const std::string& name, std::string* allowed)>;

class Validator {
 public:
  explicit Validator(ComponentResolver resolver) : resolver_(std::move(resolver)) {}

  /// Validates doc.value (at `pointer`, default the root) against `schema`, filling defaults
  /// in place. Returns every issue found (empty = valid).
  std::vector<Issue> Validate(Document& doc, const nlohmann::json& schema,
                              const std::string& pointer = "");

 private:
  void Check(Document& doc, nlohmann::json& value, const nlohmann::json& schema,
             const std::string& pointer, std::vector<Issue>& issues);
  void CheckComponent(Document& doc, nlohmann::json& value, const std::string& kind,
                      const std::string& pointer, std::vector<Issue>& issues);
  ComponentResolver resolver_;
};

/// Human text of what a schema allows, e.g. "expected an integer >= 1".
std::string DescribeAllowed(const nlohmann::json& schema);

}  // namespace clothmpc::config

#endif  // CLOTHMPC_CONFIG_SCHEMA_H_
