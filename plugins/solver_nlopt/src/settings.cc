#include "settings.h"

#include "clothmpc/solvers/solver_options.h"

namespace clothmpc::solver_nlopt {

sdk::OptionTable Options() {
  return solvers::SolverOptions("solver/nlopt",
                                "NLopt 2.7 on the condensed MPC problem. The rigid link makes it "
                                "equality-constrained: slsqp, auglag, auglag_eq, cobyla and isres "
                                "accept equalities; mma and ccsaq accept only inequalities and are "
                                "rejected at solve time when the problem has equalities. con_lb == "
                                "con_ub is an equality, otherwise each finite side is an inequality. "
                                "The host's time_limit_s sets maxtime; should_stop() is polled at "
                                "every objective evaluation. iterations = objective evaluations; "
                                "multipliers are least-squares estimates at the returned point. The "
                                "authors used Ipopt: for fidelity prefer solver/ipopt "
                                "(docs/method.md §8).")
      .Enum("algorithm", "slsqp", {"slsqp", "auglag", "auglag_eq", "cobyla", "isres", "mma", "ccsaq"},
            "slsqp: SQP with BFGS (LD_SLSQP; equalities and inequalities). auglag: augmented "
            "Lagrangian for every constraint, sub-problems (bounds only) by local_algorithm. "
            "auglag_eq: augmented Lagrangian for the equalities, inequalities go to "
            "local_algorithm. cobyla: derivative-free linear approximations (LN_COBYLA; "
            "equalities as two inequalities; slow for 6·Hp variables). isres: global "
            "evolution strategy (GN_ISRES; needs finite bounds; seeded from the context "
            "seed). mma, ccsaq: inequality constraints only.")
      .Enum("local_algorithm", "slsqp", {"slsqp", "lbfgs", "mma", "ccsaq", "tnewton", "cobyla", "bobyqa"},
            "Sub-problem optimiser of auglag/auglag_eq (ignored otherwise). All of these "
            "honour the bounds that AUGLAG passes on; for auglag_eq with inequality "
            "constraints it must be slsqp, mma, ccsaq or cobyla. On the MPC problem (Hp 15) "
            "slsqp needs more than the default 2000 evaluations (~1.4 s), lbfgs converges in "
            "~400 (~20 ms); mma and ccsaq stall.")
      .Number("xtol_rel", 1e-10, "",
              "Stop when a step changes every variable by less than xtol_rel times its value "
              "(0: off).")
      .Min(0)
      .Number("ftol_rel", 1e-12, "",
              "Stop when a step changes the objective by less than ftol_rel times its value "
              "(0: off).")
      .Min(0)
      .Number("ftol_abs", 0, "",
              "Stop when a step changes the objective by less than ftol_abs (0: off; the MPC "
              "cost is ~1e-6..1e-3, so a relative tolerance suits it better).")
      .Min(0)
      .Number("constraint_tol", 1e-10, "",
              "Absolute tolerance on each constraint handed to NLopt; a returned point counts "
              "as feasible within max(constraint_tol, 1e-9).")
      .Min(0)
      .Integer("maxeval", 2000,
               "Limit on objective evaluations (status MAX_ITER when reached; 0: no limit).")
      .Min(0).Expect("an integer >= 0 (0: no limit)");
}

NloptSettings NloptSettings::FromJson(const nlohmann::json& config) {
  // Read in the order of the entry's keys, as the host lists them.
  const sdk::Entry read(sdk::TableOf<Options>(), config);
  // The algorithms' own messages list every known name (the registry is algorithms.cc).
  const auto name = [&](const std::string& key, auto find, const std::string& what,
                        const std::string& known) {
    if (read.Has(key)) {
      const nlohmann::json& v = read.Raw(key);
      if (!v.is_string() || find(v.get<std::string>()) == nullptr) {
        throw sdk::Error(read.table().plugin_name() + ": /" + key + " = " + v.dump() +
                         " is not a known " + what + "; known: " + known + ".");
      }
    }
    return read.String(key);
  };
  NloptSettings s;
  s.algorithm = name("algorithm", FindAlgorithm, "algorithm", AlgorithmNames());
  s.constraint_tol = read.Number("constraint_tol");
  s.ftol_abs = read.Number("ftol_abs");
  s.ftol_rel = read.Number("ftol_rel");
  s.local_algorithm =
      name("local_algorithm", FindLocalAlgorithm, "local algorithm", LocalAlgorithmNames());
  s.maxeval = read.Integer("maxeval");
  s.xtol_rel = read.Number("xtol_rel");
  if (s.xtol_rel == 0.0 && s.ftol_rel == 0.0 && s.ftol_abs == 0.0 && s.maxeval == 0) {
    throw sdk::Error(read.table().plugin_name() +
                     ": xtol_rel, ftol_rel, ftol_abs and maxeval are all 0, so NLopt would never "
                     "stop; set a tolerance > 0 or maxeval >= 1.");
  }
  return s;
}

}  // namespace clothmpc::solver_nlopt
