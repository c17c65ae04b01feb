// The one exported symbol of solver/ipopt.
#include "ipopt_solver.h"

namespace {

// The component entry ("plugin" is stripped by the host before it validates).
constexpr const char kSchema[] = R"json({
  "type": "object",
  "description": "Ipopt 3.11 (interior point, MUMPS) with the host's exact Lagrangian Hessian. Defaults are the authors' (method-notes §2.1): Ipopt's defaults, silent. The host's time_limit_s sets max_cpu_time and a wall-clock stop; should_stop() is polled every iteration.",
  "additionalProperties": false,
  "properties": {
    "tol": {
      "type": "number", "exclusiveMinimum": 0, "default": 1e-8,
      "description": "Ipopt's tol: convergence tolerance of the scaled NLP error. It is absolute on the MPC cost (Ipopt never scales a small objective up): with costs of 1e-6..1e-3 the barrier leaves up to ~(number of bounds) * tol / 11 of cost above the optimum, biasing the inputs towards the box centre. For the exact optimum scale the cost with options.obj_scaling_factor (1e6 reaches 1e-6 relative on the conformance problems)."
    },
    "max_iter": {
      "type": "integer", "minimum": 0, "default": 3000,
      "description": "Ipopt's max_iter: iteration limit (status MAX_ITER when reached)."
    },
    "print_level": {
      "type": "integer", "minimum": 0, "maximum": 12, "default": 0,
      "description": "Ipopt's console print_level (0: silent)."
    },
    "hessian_approximation": {
      "type": "string", "enum": ["exact", "limited-memory"], "default": "exact",
      "description": "exact: the host's eval_hess_lag; limited-memory: Ipopt's L-BFGS (eval_hess_lag is not called)."
    },
    "warm_start": {
      "type": "boolean", "default": true,
      "description": "When the host gives constraint multipliers, start Ipopt from them with warm_start_init_point = yes (bound multipliers start at zero, lifted by Ipopt)."
    },
    "options": {
      "type": "object", "additionalProperties": true, "default": {},
      "description": "Further Ipopt options, name -> number, integer or string, passed verbatim and checked against Ipopt's registry when the solver is created. tol, max_iter, print_level, hessian_approximation, warm_start_init_point and max_cpu_time are managed by the plug-in and rejected here."
    }
  }
})json";

}  // namespace

CLOTHMPC_EXPORT_SOLVER(clothmpc::solver_ipopt::IpoptSolver, "solver/ipopt", "0.1.0",
                       "Ipopt interior-point NLP solver with the exact Hessian (the authors' "
                       "solver)",
                       kSchema)
