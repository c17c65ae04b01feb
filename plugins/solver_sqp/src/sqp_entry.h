// solver/sqp for code that must not see its kernels: the plug-in's entry, and tests whose
// translation units share Eigen objects with the host. With CLOTHMPC_SIMD the kernels
// (sqp_solver.cc, block_qp.cc) are compiled for AVX2 + FMA, and Eigen's heap alignment follows
// the instruction set (32 bytes there, 16 in a baseline translation unit), so an Eigen object
// must be made and freed on one side. SqpSolverHandle holds the solver by an opaque pointer and
// is compiled for the x86-64 baseline (sqp_entry.cc): the plug-in loads, describes itself and
// checks the processor on any x86-64 before one AVX2 instruction runs.
#ifndef CLOTHMPC_PLUGINS_SOLVER_SQP_SQP_ENTRY_H_
#define CLOTHMPC_PLUGINS_SOLVER_SQP_SQP_ENTRY_H_

#include <memory>

#include "clothmpc/sdk/plugin.h"
#include "solve_stats.h"

namespace clothmpc::solver_sqp {

class SqpSolver;
struct SqpSolverDeleter {
  void operator()(SqpSolver* solver) const;
};
using SqpSolverPtr = std::unique_ptr<SqpSolver, SqpSolverDeleter>;

/// The kernels' side (defined in sqp_solver.cc): new SqpSolver(config, context), its
/// DoSolve and its last_stats.
SqpSolverPtr MakeSqpSolver(const nlohmann::json& config, const sdk::Context& context);
void RunSqpSolver(SqpSolver& solver, const clothmpc_problem& problem, clothmpc_solution& solution);
const SolveStats& SqpStats(const SqpSolver& solver);

/// solver/sqp as the plug-in exports it.
class SqpSolverHandle final : public sdk::Solver {
 public:
  /// Checks the processor (RequireBuiltInstructions), then makes the solver.
  /// @throws sdk::Error for a processor without the kernels' instructions or a bad entry.
  SqpSolverHandle(const nlohmann::json& config, const sdk::Context& context);
  const SolveStats& last_stats() const;

 protected:
  void DoSolve(const clothmpc_problem& problem, clothmpc_solution& solution) override;

 private:
  SqpSolverPtr solver_;
};

}  // namespace clothmpc::solver_sqp

#endif  // CLOTHMPC_PLUGINS_SOLVER_SQP_SQP_ENTRY_H_
