#include "settings.h"

#include <vector>

#include "clothmpc/sdk/plugin.h"

namespace clothmpc::solver_nlopt {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& key, const json& value, const std::string& expected) {
  throw sdk::Error(std::string(kPluginName) + ": /" + key + " = " + value.dump() + "; expected " +
                   expected + ".");
}

double NonNegative(const std::string& key, const json& value, bool strictly_positive) {
  const bool ok = value.is_number() &&
                  (strictly_positive ? value.get<double>() > 0.0 : value.get<double>() >= 0.0);
  if (!ok) Fail(key, value, strictly_positive ? "a number > 0" : "a number >= 0");
  return value.get<double>();
}

}  // namespace

NloptSettings NloptSettings::FromJson(const json& config) {
  NloptSettings s;
  if (!config.is_object()) {
    throw sdk::Error(std::string(kPluginName) + ": the component entry is " + config.dump() +
                     "; expected a JSON object.");
  }
  const std::vector<std::string> known = {"algorithm", "constraint_tol", "ftol_abs", "ftol_rel",
                                          "local_algorithm", "maxeval", "xtol_rel"};
  for (const auto& [key, value] : config.items()) {
    if (key == "plugin") continue;  // the host's selector, not a setting
    bool is_known = false;
    for (const std::string& k : known) is_known = is_known || k == key;
    if (!is_known) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw sdk::Error(std::string(kPluginName) + ": unknown key /" + key + "; known keys: " +
                       list + ".");
    }
    if (key == "algorithm") {
      if (!value.is_string() || FindAlgorithm(value.get<std::string>()) == nullptr) {
        throw sdk::Error(std::string(kPluginName) + ": /algorithm = " + value.dump() +
                         " is not a known algorithm; known: " + AlgorithmNames() + ".");
      }
      s.algorithm = value.get<std::string>();
    } else if (key == "local_algorithm") {
      if (!value.is_string() || FindLocalAlgorithm(value.get<std::string>()) == nullptr) {
        throw sdk::Error(std::string(kPluginName) + ": /local_algorithm = " + value.dump() +
                         " is not a known local algorithm; known: " + LocalAlgorithmNames() +
                         ".");
      }
      s.local_algorithm = value.get<std::string>();
    } else if (key == "xtol_rel") {
      s.xtol_rel = NonNegative(key, value, false);
    } else if (key == "ftol_rel") {
      s.ftol_rel = NonNegative(key, value, false);
    } else if (key == "ftol_abs") {
      s.ftol_abs = NonNegative(key, value, false);
    } else if (key == "constraint_tol") {
      s.constraint_tol = NonNegative(key, value, false);
    } else if (key == "maxeval") {
      if (!value.is_number_integer() || value.get<long long>() < 0 ||
          value.get<long long>() > 2147483647LL) {
        Fail(key, value, "an integer >= 0 (0: no limit)");
      }
      s.maxeval = value.get<int>();
    }
  }
  if (s.xtol_rel == 0.0 && s.ftol_rel == 0.0 && s.ftol_abs == 0.0 && s.maxeval == 0) {
    throw sdk::Error(std::string(kPluginName) +
                     ": xtol_rel, ftol_rel, ftol_abs and maxeval are all 0, so NLopt would never "
                     "stop; set a tolerance > 0 or maxeval >= 1.");
  }
  return s;
}

}  // namespace clothmpc::solver_nlopt
