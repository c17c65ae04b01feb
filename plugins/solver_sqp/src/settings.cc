#include "settings.h"

#include <string>
#include <vector>

#include "clothmpc/sdk/plugin.h"

namespace clothmpc::solver_sqp {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& key, const json& value, const std::string& expected) {
  throw sdk::Error(std::string(kPluginName) + ": /" + key + " = " + value.dump() + "; expected " +
                   expected + ".");
}

}  // namespace

SqpSettings SqpSettings::FromJson(const json& config) {
  SqpSettings s;
  if (!config.is_object()) {
    throw sdk::Error(std::string(kPluginName) + ": the component entry is " + config.dump() +
                     "; expected a JSON object.");
  }
  // The host validates against the schema first; these checks are the same rules, so that a
  // plug-in created directly through the C ABI (tests, third-party hosts) cannot get a typo in.
  const std::vector<std::string> known = {"active_set_warm_start", "hessian", "max_iter", "tol"};
  for (const auto& [key, value] : config.items()) {
    if (key == "plugin") continue;  // the host's selector, not a setting
    bool is_known = false;
    for (const std::string& k : known) is_known = is_known || k == key;
    if (!is_known) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw sdk::Error(std::string(kPluginName) + ": unknown key /" + key +
                       "; known keys: " + list + ".");
    }
    if (key == "tol") {
      if (!value.is_number() || !(value.get<double>() > 0.0) || !(value.get<double>() < 1.0)) {
        Fail(key, value, "a number in (0, 1)");
      }
      s.tol = value.get<double>();
    } else if (key == "max_iter") {
      if (!value.is_number_integer() || value.get<long long>() < 0 ||
          value.get<long long>() > 1000000LL) {
        Fail(key, value, "an integer in [0, 1000000]");
      }
      s.max_iter = value.get<int>();
    } else if (key == "hessian") {
      if (!value.is_string() ||
          (value.get<std::string>() != "exact" && value.get<std::string>() != "objective")) {
        Fail(key, value, "one of \"exact\", \"objective\"");
      }
      s.hessian =
          value.get<std::string>() == "exact" ? HessianMode::kExact : HessianMode::kObjective;
    } else if (key == "active_set_warm_start") {
      if (!value.is_boolean()) Fail(key, value, "true or false");
      s.active_set_warm_start = value.get<bool>();
    }
  }
  return s;
}

}  // namespace clothmpc::solver_sqp
