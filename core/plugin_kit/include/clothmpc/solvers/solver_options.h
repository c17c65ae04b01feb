// The option table every solver/* plug-in starts from: the solvers word their messages as
// sentences (ending with a full stop, an unknown key named first: "solver/sqp: unknown key
// /tol_x (did you mean "tol"?); known keys: ...") and their schemas refuse unknown keys.
#ifndef CLOTHMPC_SOLVERS_SOLVER_OPTIONS_H_
#define CLOTHMPC_SOLVERS_SOLVER_OPTIONS_H_

#include <string>
#include <utility>

#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::solvers {

/// The option table of the solver `name` ("solver/ipopt"), `description` the schema's.
inline sdk::OptionTable SolverOptions(std::string name, std::string description) {
  return sdk::OptionTable(std::move(name), std::move(description))
      .Style({".", false, true})
      .Closed();
}

}  // namespace clothmpc::solvers

/// Exports the solver CLASS whose options `DECLARE` declares (on SolverOptions): the plug-in's
/// name and schema come from sdk::TableOf<DECLARE>(), so the name is written once.
#define CLOTHMPC_EXPORT_KIT_SOLVER(CLASS, DECLARE, VERSION, SUMMARY)                        \
  CLOTHMPC_EXPORT_SOLVER(CLASS, ::clothmpc::sdk::TableOf<DECLARE>().plugin_name().c_str(),  \
                         VERSION, SUMMARY, ::clothmpc::sdk::TableOf<DECLARE>().schema_text())

#endif  // CLOTHMPC_SOLVERS_SOLVER_OPTIONS_H_
