// The component entry of solver/ipopt, read and checked (Options() also gives the schema).
#ifndef CLOTHMPC_PLUGINS_SOLVER_IPOPT_SETTINGS_H_
#define CLOTHMPC_PLUGINS_SOLVER_IPOPT_SETTINGS_H_

#include <string>

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/options.h"

namespace clothmpc::solver_ipopt {

/// The options of the component entry (sdk::TableOf<Options>() builds the table once): the
/// descriptor's name and schema, FromJson's checks, and the name every message starts with.
sdk::OptionTable Options();

/// Settings of one solver/ipopt instance. Defaults are the authors' (docs/method.md §2.1):
/// Ipopt's own defaults, silent.
struct IpoptSettings {
  double tol = 1e-8;
  int max_iter = 3000;
  int print_level = 0;
  std::string hessian_approximation = "exact";  ///< "exact" | "limited-memory"
  bool warm_start = true;
  /// Further Ipopt options, name -> number/integer/string, passed verbatim (checked later,
  /// against Ipopt's registry, by the solver).
  nlohmann::json options = nlohmann::json::object();

  /// Reads a component entry; "plugin" is ignored, missing keys keep their defaults.
  /// @throws sdk::Error naming the key, its value and what is allowed.
  static IpoptSettings FromJson(const nlohmann::json& config);
};

}  // namespace clothmpc::solver_ipopt

#endif  // CLOTHMPC_PLUGINS_SOLVER_IPOPT_SETTINGS_H_
