// The one exported symbol of solver/sqp.
#include "clothmpc/solvers/solver_options.h"
#include "sqp_solver.h"

CLOTHMPC_EXPORT_KIT_SOLVER(clothmpc::solver_sqp::SqpSolver, clothmpc::solver_sqp::Options,
    "0.1.0",
    "Structure-exploiting SQP (per-axis Cholesky, Schur-complement dual "
    "active-set QP, warm start)")
