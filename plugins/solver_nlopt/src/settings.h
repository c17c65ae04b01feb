// The component entry of solver/nlopt, read and checked (Options() also gives the schema).
#ifndef CLOTHMPC_PLUGINS_SOLVER_NLOPT_SETTINGS_H_
#define CLOTHMPC_PLUGINS_SOLVER_NLOPT_SETTINGS_H_

#include <string>

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/options.h"

#include "algorithms.h"

namespace clothmpc::solver_nlopt {

/// The options of the component entry (sdk::TableOf<Options>() builds the table once): the
/// descriptor's name and schema, FromJson's checks, and the name every message starts with.
sdk::OptionTable Options();

/// Settings of one solver/nlopt instance.
struct NloptSettings {
  std::string algorithm = "slsqp";
  std::string local_algorithm = "slsqp";  ///< AUGLAG family only
  double xtol_rel = 1e-10;
  double ftol_rel = 1e-12;
  double ftol_abs = 0.0;
  double constraint_tol = 1e-10;  ///< absolute, per constraint, handed to NLopt
  int maxeval = 2000;             ///< objective evaluations; 0: no limit

  /// Reads a component entry; "plugin" is ignored, missing keys keep their defaults.
  /// @throws sdk::Error naming the key, its value and what is allowed.
  static NloptSettings FromJson(const nlohmann::json& config);
};

}  // namespace clothmpc::solver_nlopt

#endif  // CLOTHMPC_PLUGINS_SOLVER_NLOPT_SETTINGS_H_
