// The one exported symbol of solver/ipopt.
#include "clothmpc/solvers/solver_options.h"
#include "ipopt_solver.h"

CLOTHMPC_EXPORT_KIT_SOLVER(clothmpc::solver_ipopt::IpoptSolver, clothmpc::solver_ipopt::Options,
    "0.1.0",
    "Ipopt interior-point NLP solver with the exact Hessian (the authors' "
    "solver)")
