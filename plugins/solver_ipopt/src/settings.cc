#include "settings.h"

#include <string>
#include <vector>

#include "clothmpc/sdk/plugin.h"

namespace clothmpc::solver_ipopt {
namespace {

using nlohmann::json;

[[noreturn]] void Fail(const std::string& key, const json& value, const std::string& expected) {
  throw sdk::Error(std::string(kPluginName) + ": /" + key + " = " + value.dump() + "; expected " +
                   expected + ".");
}

}  // namespace

IpoptSettings IpoptSettings::FromJson(const json& config) {
  IpoptSettings s;
  if (!config.is_object()) {
    throw sdk::Error(std::string(kPluginName) + ": the component entry is " + config.dump() +
                     "; expected a JSON object.");
  }
  const std::vector<std::string> known = {"hessian_approximation", "max_iter", "options",
                                          "print_level", "tol", "warm_start"};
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
    if (key == "tol") {
      if (!value.is_number() || !(value.get<double>() > 0.0)) Fail(key, value, "a number > 0");
      s.tol = value.get<double>();
    } else if (key == "max_iter") {
      if (!value.is_number_integer() || value.get<long long>() < 0 ||
          value.get<long long>() > 2147483647LL) {
        Fail(key, value, "an integer >= 0");
      }
      s.max_iter = value.get<int>();
    } else if (key == "print_level") {
      if (!value.is_number_integer() || value.get<long long>() < 0 ||
          value.get<long long>() > 12) {
        Fail(key, value, "an integer in [0, 12]");
      }
      s.print_level = value.get<int>();
    } else if (key == "hessian_approximation") {
      if (!value.is_string() ||
          (value.get<std::string>() != "exact" && value.get<std::string>() != "limited-memory")) {
        Fail(key, value, "one of \"exact\", \"limited-memory\"");
      }
      s.hessian_approximation = value.get<std::string>();
    } else if (key == "warm_start") {
      if (!value.is_boolean()) Fail(key, value, "true or false");
      s.warm_start = value.get<bool>();
    } else if (key == "options") {
      if (!value.is_object()) Fail(key, value, "an object of Ipopt option name -> value");
      s.options = value;
    }
  }
  return s;
}

}  // namespace clothmpc::solver_ipopt
