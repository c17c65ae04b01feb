// The one exported symbol of solver/ipopt.
#include "ipopt_solver.h"

CLOTHMPC_EXPORT_SOLVER(clothmpc::solver_ipopt::IpoptSolver, "solver/ipopt", "0.1.0",
                       "Ipopt interior-point NLP solver with the exact Hessian (the authors' "
                       "solver)",
                       clothmpc::solver_ipopt::SettingsTable().schema_text())
