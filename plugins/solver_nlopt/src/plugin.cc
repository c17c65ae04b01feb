// The one exported symbol of solver/nlopt.
#include "nlopt_solver.h"

CLOTHMPC_EXPORT_SOLVER(clothmpc::solver_nlopt::NloptSolver, "solver/nlopt", "0.1.0",
                       "NLopt algorithms (SLSQP by default) for the MPC problem",
                       clothmpc::solver_nlopt::SettingsTable().schema_text())
