// The NLopt algorithms solver/nlopt offers, and what each can do with the MPC problem.
#ifndef CLOTHMPC_PLUGINS_SOLVER_NLOPT_ALGORITHMS_H_
#define CLOTHMPC_PLUGINS_SOLVER_NLOPT_ALGORITHMS_H_

#include <string>

#include <nlopt.h>

namespace clothmpc::solver_nlopt {

/// One selectable algorithm. `equality`/`inequality`: NLopt accepts constraints of that kind
/// (for AUGLAG_EQ the inequalities go to the local optimiser, which must accept them).
struct Algorithm {
  const char* name;
  nlopt_algorithm id;
  bool equality;
  bool inequality;
  bool uses_gradient;
  bool needs_local;          ///< AUGLAG family: the sub-problems go to `local_algorithm`
  bool needs_finite_bounds;  ///< global methods sample the box
};

/// Returns the algorithm called `name`, or nullptr.
const Algorithm* FindAlgorithm(const std::string& name);
/// Returns the local (sub-problem) algorithm called `name`, or nullptr. Every one of them
/// honours bound constraints, which the AUGLAG family passes to it unchanged.
const Algorithm* FindLocalAlgorithm(const std::string& name);
/// "slsqp, auglag, ..." in table order.
std::string AlgorithmNames();
std::string LocalAlgorithmNames();
/// The algorithms that accept equality constraints.
std::string EqualityAlgorithmNames();

}  // namespace clothmpc::solver_nlopt

#endif  // CLOTHMPC_PLUGINS_SOLVER_NLOPT_ALGORITHMS_H_
