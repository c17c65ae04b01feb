#include "settings.h"

#include "clothmpc/solvers/solver_options.h"

namespace clothmpc::solver_ipopt {

sdk::OptionTable Options() {
  return solvers::SolverOptions("solver/ipopt",
                                "Ipopt 3.11 (interior point, MUMPS) with the host's exact Lagrangian "
                                "Hessian. Defaults are the authors' (docs/method.md §2.1): Ipopt's "
                                "defaults, silent. The host's time_limit_s sets max_cpu_time and a "
                                "wall-clock stop; should_stop() is polled every iteration.")
      .Number("tol", 1e-08, "",
              "Ipopt's tol: convergence tolerance of the scaled NLP error. It is absolute on "
              "the MPC cost (Ipopt never scales a small objective up): with costs of "
              "1e-6..1e-3 the barrier leaves up to ~(number of bounds) * tol / 11 of cost "
              "above the optimum, biasing the inputs towards the box centre. For the exact "
              "optimum scale the cost with options.obj_scaling_factor (1e6 reaches 1e-6 "
              "relative on the conformance problems).")
      .Above(0)
      .Integer("max_iter", 3000,
               "Ipopt's max_iter: iteration limit (status MAX_ITER when reached).")
      .Min(0)
      .Integer("print_level", 0, "Ipopt's console print_level (0: silent).")
      .Min(0).Max(12)
      .Enum("hessian_approximation", "exact", {"exact", "limited-memory"},
            "exact: the host's eval_hess_lag; limited-memory: Ipopt's L-BFGS (eval_hess_lag "
            "is not called).")
      .Boolean("warm_start", true,
               "When the host gives constraint multipliers, start Ipopt from them with "
               "warm_start_init_point = yes (bound multipliers start at zero, lifted by "
               "Ipopt).")
      .Object("options", nlohmann::json::object(),
              "Further Ipopt options, name -> number, integer or string, passed verbatim and "
              "checked against Ipopt's registry when the solver is created. tol, max_iter, "
              "print_level, hessian_approximation, warm_start_init_point and max_cpu_time are "
              "managed by the plug-in and rejected here.")
      .Schema({{"additionalProperties", true}})
      .Expect("an object of Ipopt option name -> value");
}

IpoptSettings IpoptSettings::FromJson(const nlohmann::json& config) {
  // Read in the order of the entry's keys, as the host lists them.
  const sdk::Entry read(sdk::TableOf<Options>(), config);
  IpoptSettings s;
  s.hessian_approximation = read.String("hessian_approximation");
  s.max_iter = read.Integer("max_iter");
  s.options = read.Object("options");
  s.print_level = read.Integer("print_level");
  s.tol = read.Number("tol");
  s.warm_start = read.Boolean("warm_start");
  return s;
}

}  // namespace clothmpc::solver_ipopt
