#include "sqp_entry.h"

#include "cpu_check.h"

namespace clothmpc::solver_sqp {

namespace {
SqpSolverPtr MakeChecked(const nlohmann::json& config, const sdk::Context& context) {
  RequireBuiltInstructions();
  return MakeSqpSolver(config, context);
}
}  // namespace

SqpSolverHandle::SqpSolverHandle(const nlohmann::json& config, const sdk::Context& context)
    : solver_(MakeChecked(config, context)) {}

const SolveStats& SqpSolverHandle::last_stats() const { return SqpStats(*solver_); }

void SqpSolverHandle::DoSolve(const clothmpc_problem& problem, clothmpc_solution& solution) {
  RunSqpSolver(*solver_, problem, solution);
}

}  // namespace clothmpc::solver_sqp
