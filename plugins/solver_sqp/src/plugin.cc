// The one exported symbol of solver/sqp: SqpSolverHandle, which checks the processor before the
// solver (whose kernels may be built for AVX2 + FMA) is made. Compiled for the x86-64 baseline.
#include "clothmpc/solvers/solver_options.h"
#include "settings.h"
#include "sqp_entry.h"

CLOTHMPC_EXPORT_KIT_SOLVER(clothmpc::solver_sqp::SqpSolverHandle, clothmpc::solver_sqp::Options,
    "0.1.0",
    "Structure-exploiting SQP (per-axis Cholesky, Schur-complement dual "
    "active-set QP, warm start)")
