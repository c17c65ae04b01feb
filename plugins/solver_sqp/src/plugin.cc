// The one exported symbol of solver/sqp.
#include "sqp_solver.h"

CLOTHMPC_EXPORT_SOLVER(clothmpc::solver_sqp::SqpSolver, "solver/sqp", "0.1.0",
                       "Structure-exploiting SQP (per-axis Cholesky, Schur-complement dual "
                       "active-set QP, warm start)",
                       clothmpc::solver_sqp::SettingsTable().schema_text())
