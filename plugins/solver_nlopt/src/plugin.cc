// The one exported symbol of solver/nlopt.
#include "clothmpc/solvers/solver_options.h"
#include "nlopt_solver.h"

CLOTHMPC_EXPORT_KIT_SOLVER(clothmpc::solver_nlopt::NloptSolver, clothmpc::solver_nlopt::Options,
    "0.1.0",
    "NLopt algorithms (SLSQP by default) for the MPC problem")
