// The one exported symbol of solver/nlopt.
#include "nlopt_solver.h"

namespace {

// The component entry ("plugin" is stripped by the host before it validates).
constexpr const char kSchema[] = R"json({
  "type": "object",
  "description": "NLopt 2.7 on the condensed MPC problem. The rigid link makes it equality-constrained: slsqp, auglag, auglag_eq, cobyla and isres accept equalities; mma and ccsaq accept only inequalities and are rejected at solve time when the problem has equalities. con_lb == con_ub is an equality, otherwise each finite side is an inequality. The host's time_limit_s sets maxtime; should_stop() is polled at every objective evaluation. iterations = objective evaluations; multipliers are least-squares estimates at the returned point. The authors used Ipopt: for fidelity prefer solver/ipopt (method-notes §8).",
  "additionalProperties": false,
  "properties": {
    "algorithm": {
      "type": "string", "enum": ["slsqp", "auglag", "auglag_eq", "cobyla", "isres", "mma", "ccsaq"],
      "default": "slsqp",
      "description": "slsqp: SQP with BFGS (LD_SLSQP; equalities and inequalities). auglag: augmented Lagrangian for every constraint, sub-problems (bounds only) by local_algorithm. auglag_eq: augmented Lagrangian for the equalities, inequalities go to local_algorithm. cobyla: derivative-free linear approximations (LN_COBYLA; equalities as two inequalities; slow for 6·Hp variables). isres: global evolution strategy (GN_ISRES; needs finite bounds; seeded from the context seed). mma, ccsaq: inequality constraints only."
    },
    "local_algorithm": {
      "type": "string", "enum": ["slsqp", "lbfgs", "mma", "ccsaq", "tnewton", "cobyla", "bobyqa"],
      "default": "slsqp",
      "description": "Sub-problem optimiser of auglag/auglag_eq (ignored otherwise). All of these honour the bounds that AUGLAG passes on; for auglag_eq with inequality constraints it must be slsqp, mma, ccsaq or cobyla. On the MPC problem (Hp 15) slsqp needs more than the default 2000 evaluations (~1.4 s), lbfgs converges in ~400 (~20 ms); mma and ccsaq stall."
    },
    "xtol_rel": {
      "type": "number", "minimum": 0, "default": 1e-10,
      "description": "Stop when a step changes every variable by less than xtol_rel times its value (0: off)."
    },
    "ftol_rel": {
      "type": "number", "minimum": 0, "default": 1e-12,
      "description": "Stop when a step changes the objective by less than ftol_rel times its value (0: off)."
    },
    "ftol_abs": {
      "type": "number", "minimum": 0, "default": 0,
      "description": "Stop when a step changes the objective by less than ftol_abs (0: off; the MPC cost is ~1e-6..1e-3, so a relative tolerance suits it better)."
    },
    "constraint_tol": {
      "type": "number", "minimum": 0, "default": 1e-10,
      "description": "Absolute tolerance on each constraint handed to NLopt; a returned point counts as feasible within max(constraint_tol, 1e-9)."
    },
    "maxeval": {
      "type": "integer", "minimum": 0, "default": 2000,
      "description": "Limit on objective evaluations (status MAX_ITER when reached; 0: no limit)."
    }
  }
})json";

}  // namespace

CLOTHMPC_EXPORT_SOLVER(clothmpc::solver_nlopt::NloptSolver, "solver/nlopt", "0.1.0",
                       "NLopt algorithms (SLSQP by default) for the MPC problem",
                       kSchema)
