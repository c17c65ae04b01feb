// solver/ipopt: the condensed MPC problem (docs/method.md §2.1) solved by Ipopt's interior-point
// method with the host's exact Hessian, as the authors did through CasADi.
#ifndef CLOTHMPC_PLUGINS_SOLVER_IPOPT_IPOPT_SOLVER_H_
#define CLOTHMPC_PLUGINS_SOLVER_IPOPT_IPOPT_SOLVER_H_

#include <vector>

#include <IpIpoptApplication.hpp>
#include <IpSmartPtr.hpp>

#include "clothmpc/sdk/plugin.h"
#include "dense_tnlp.h"
#include "settings.h"

namespace clothmpc::solver_ipopt {

/// Maps Ipopt's outcome to the ABI status. `stop` says why the intermediate callback stopped
/// (only read for User_Requested_Stop).
clothmpc_solve_status ToSolveStatus(Ipopt::ApplicationReturnStatus status, StopReason stop);

/// Solves clothmpc problems with one IpoptApplication, created and initialised once per
/// instance and reused by every solve. Called from one thread at a time (ABI contract).
class IpoptSolver final : public sdk::Solver {
 public:
  /// Reads the settings and hands every option to Ipopt, then runs a tiny probe problem so
  /// that an option Ipopt accepts by name but cannot honour (a linear solver that is not
  /// built in, say) fails here rather than at the first MPC step.
  /// @throws sdk::Error naming the offending key or Ipopt option.
  IpoptSolver(const nlohmann::json& config, const sdk::Context& context);

  /// The exact Hessian is evaluated unless hessian_approximation is "limited-memory".
  bool NeedsHessian() const override { return settings_.hessian_approximation == "exact"; }

 protected:
  /// Fills every field of `solution`. A solve that does not converge is a status; throws
  /// sdk::Error only for a malformed problem/solution or a failing host callback.
  void DoSolve(const clothmpc_problem& problem, clothmpc_solution& solution) override;

 private:
  IpoptSettings settings_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  Ipopt::SmartPtr<DenseTnlp> tnlp_;
  std::vector<double> g_;  // constraint values at the returned point, reused
};

}  // namespace clothmpc::solver_ipopt

#endif  // CLOTHMPC_PLUGINS_SOLVER_IPOPT_IPOPT_SOLVER_H_
