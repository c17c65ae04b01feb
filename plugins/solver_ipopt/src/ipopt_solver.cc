#include "ipopt_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <IpRegOptions.hpp>
#include <IpoptConfig.h>

#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/problem_view.h"

namespace clothmpc::solver_ipopt {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

// Ipopt's own default of max_cpu_time, restored when the host gives no limit.
constexpr double kIpoptDefaultMaxCpuTime = 1e6;

std::string Prefix() { return sdk::TableOf<Options>().plugin_name() + ": "; }

// 17 significant digits, as the SDK words the problem's numbers (ProblemView::Number).
std::string FormatNumber(double v) { return sdk::ProblemView::Number(v); }

const char* StatusName(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "unknown Ipopt status";
}

// ---------------------------------------------------------------------------------------------
// Options.
// ---------------------------------------------------------------------------------------------

// Keys of `options` that the plug-in sets itself, with the reason given to the user.
struct Reserved {
  const char* name;
  const char* use_instead;
};
constexpr Reserved kReserved[] = {
    {"tol", "set it with /tol"},
    {"max_iter", "set it with /max_iter"},
    {"print_level", "set it with /print_level"},
    {"hessian_approximation", "set it with /hessian_approximation"},
    {"warm_start_init_point", "it follows /warm_start and the host's multipliers"},
    {"max_cpu_time", "it follows the host's time_limit_s for every solve"},
};

std::string Suggestion(Ipopt::IpoptApplication& app, const std::string& name) {
  std::vector<std::string> known;
  for (const auto& entry : app.RegOptions()->RegisteredOptionsList()) known.push_back(entry.first);
  const std::string best = sdk::ClosestName(name, known);
  return best.empty() ? "" : " (did you mean " + best + "?)";
}

std::string DescribeRange(const Ipopt::RegisteredOption& option) {
  const bool integer = option.Type() == Ipopt::OT_Integer;
  std::string lower = "-inf", upper = "+inf";
  const char* open = "(";
  const char* close = ")";
  if (option.HasLower()) {
    lower = integer ? std::to_string(option.LowerInteger()) : FormatNumber(option.LowerNumber());
    open = (!integer && option.LowerStrict()) ? "(" : "[";
  }
  if (option.HasUpper()) {
    upper = integer ? std::to_string(option.UpperInteger()) : FormatNumber(option.UpperNumber());
    close = (!integer && option.UpperStrict()) ? ")" : "]";
  }
  return std::string(integer ? "an integer in " : "a number in ") + open + lower + ", " + upper +
         close;
}

// Checks one user option against Ipopt's registry (silently: Ipopt's own setters print to the
// console on failure) and sets it.
void SetUserOption(Ipopt::IpoptApplication& app, const std::string& name, const json& value) {
  const std::string where = Prefix() + "/options/" + name;
  for (const Reserved& r : kReserved) {
    if (name == r.name) {
      throw sdk::Error(where + " is managed by the plug-in; " + r.use_instead + ".");
    }
  }
  Ipopt::SmartPtr<const Ipopt::RegisteredOption> option = app.RegOptions()->GetOption(name);
  if (Ipopt::IsNull(option)) {
    throw sdk::Error(where + " is not an Ipopt " IPOPT_VERSION " option" + Suggestion(app, name) + ".");
  }
  Ipopt::OptionsList& options = *app.Options();
  bool ok = false;
  switch (option->Type()) {
    case Ipopt::OT_Number: {
      if (!value.is_number()) {
        throw sdk::Error(where + " = " + value.dump() + "; Ipopt expects a number.");
      }
      const double v = value.get<double>();
      if (!option->IsValidNumberSetting(v)) {
        throw sdk::Error(where + " = " + value.dump() + " is rejected by Ipopt; expected " +
                         DescribeRange(*option) + ".");
      }
      ok = options.SetNumericValue(name, v);
      break;
    }
    case Ipopt::OT_Integer: {
      if (!value.is_number_integer()) {
        throw sdk::Error(where + " = " + value.dump() + "; Ipopt expects an integer.");
      }
      const long long wide = value.get<long long>();
      if (wide < std::numeric_limits<Ipopt::Index>::min() ||
          wide > std::numeric_limits<Ipopt::Index>::max() ||
          !option->IsValidIntegerSetting(static_cast<Ipopt::Index>(wide))) {
        throw sdk::Error(where + " = " + value.dump() + " is rejected by Ipopt; expected " +
                         DescribeRange(*option) + ".");
      }
      ok = options.SetIntegerValue(name, static_cast<Ipopt::Index>(wide));
      break;
    }
    case Ipopt::OT_String: {
      if (!value.is_string()) {
        throw sdk::Error(where + " = " + value.dump() + "; Ipopt expects a string.");
      }
      const std::string v = value.get<std::string>();
      if (!option->IsValidStringSetting(v)) {
        std::string allowed;
        for (const auto& s : option->GetValidStrings()) {
          allowed += (allowed.empty() ? "\"" : ", \"") + s.value_ + "\"";
        }
        throw sdk::Error(where + " = " + value.dump() + " is rejected by Ipopt; expected one of " +
                         allowed + ".");
      }
      ok = options.SetStringValue(name, v);
      break;
    }
    default:
      break;
  }
  if (!ok) throw sdk::Error(where + " = " + value.dump() + " is rejected by Ipopt.");
}

// Creates an application with the plug-in's settings, `user` options and Initialize()d.
Ipopt::SmartPtr<Ipopt::IpoptApplication> MakeApplication(const IpoptSettings& s,
                                                         const json& user) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication();
  // A failing host callback throws sdk::Error: let it out with its message instead of
  // NonIpopt_Exception_Thrown.
  app->RethrowNonIpoptException(true);
  Ipopt::OptionsList& o = *app->Options();
  o.SetNumericValue("tol", s.tol);
  o.SetIntegerValue("max_iter", s.max_iter);
  o.SetIntegerValue("print_level", s.print_level);
  o.SetStringValue("hessian_approximation", s.hessian_approximation);
  o.SetStringValue("sb", "yes");  // no banner (the authors' C++ node, docs/method.md §2.1)
  for (const auto& [name, value] : user.items()) SetUserOption(*app, name, value);
  // Initialise from an empty stream: Initialize() without arguments would read ./ipopt.opt,
  // so the result would depend on the working directory of the host.
  std::istringstream no_options_file;
  const Ipopt::ApplicationReturnStatus status = app->Initialize(no_options_file);
  if (status != Ipopt::Solve_Succeeded) {
    throw sdk::Error(Prefix() + "Ipopt failed to initialise with these options (" +
                     StatusName(status) + ").");
  }
  return app;
}

// ---------------------------------------------------------------------------------------------
// The probe: min (w0 - 1)^2 + (w1 - 2)^2  s.t.  w0 + w1 = 1,  -10 <= w <= 10.
// ---------------------------------------------------------------------------------------------

int32_t ProbeF(void*, const double* w, double* f) {
  *f = (w[0] - 1) * (w[0] - 1) + (w[1] - 2) * (w[1] - 2);
  return 0;
}
int32_t ProbeGrad(void*, const double* w, double* g) {
  g[0] = 2 * (w[0] - 1);
  g[1] = 2 * (w[1] - 2);
  return 0;
}
int32_t ProbeG(void*, const double* w, double* g) {
  g[0] = w[0] + w[1];
  return 0;
}
int32_t ProbeJac(void*, const double*, double* jac) {
  jac[0] = 1;
  jac[1] = 1;
  return 0;
}
int32_t ProbeHess(void*, const double*, double obj_factor, const double*, double* h) {
  h[0] = 2 * obj_factor;
  h[1] = 0;
  h[2] = 0;
  h[3] = 2 * obj_factor;
  return 0;
}

// True when Ipopt could not even run with the application's options. The probe's log is kept
// off the console (print_level applies to the MPC solves).
bool ProbeRejects(Ipopt::IpoptApplication& app, int print_level,
                  Ipopt::ApplicationReturnStatus* status) {
  static const double lb[2] = {-10, -10}, ub[2] = {10, 10}, c[1] = {1}, x0[2] = {0, 0};
  clothmpc_problem p{};
  p.struct_size = sizeof(p);
  p.num_vars = 2;
  p.num_constraints = 1;
  p.var_lb = lb;
  p.var_ub = ub;
  p.con_lb = c;
  p.con_ub = c;
  p.initial_guess = x0;
  p.eval_f = ProbeF;
  p.eval_grad_f = ProbeGrad;
  p.eval_g = ProbeG;
  p.eval_jac_g = ProbeJac;
  p.eval_hess_lag = ProbeHess;
  const sdk::ProblemView view(p);
  Ipopt::SmartPtr<DenseTnlp> tnlp = new DenseTnlp();
  tnlp->Bind(view, false, Clock::now(), 0.0);
  // Ipopt re-reads print_level for the console at every optimisation.
  app.Options()->SetIntegerValue("print_level", 0);
  try {
    *status = app.OptimizeTNLP(Ipopt::GetRawPtr(tnlp));
  } catch (const std::exception&) {
    *status = Ipopt::NonIpopt_Exception_Thrown;
  }
  app.Options()->SetIntegerValue("print_level", print_level);
  switch (*status) {
    case Ipopt::Invalid_Option:
    case Ipopt::Invalid_Problem_Definition:
    case Ipopt::Unrecoverable_Exception:
    case Ipopt::NonIpopt_Exception_Thrown:
    case Ipopt::Insufficient_Memory:
    case Ipopt::Internal_Error:
      return true;
    default:
      return false;  // converged or not, Ipopt ran: the options are usable
  }
}

// ---------------------------------------------------------------------------------------------
// Problem checks (misuse by the host: always on, values in the message).
// ---------------------------------------------------------------------------------------------

void CheckProblem(const sdk::ProblemView& view) {
  const clothmpc_problem& p = view.raw();
  const long long n = p.num_vars, m = p.num_constraints;
  // Ipopt indexes the dense structures with int.
  if (n * (n + 1) / 2 > std::numeric_limits<Ipopt::Index>::max() ||
      n * m > std::numeric_limits<Ipopt::Index>::max()) {
    throw sdk::Error(Prefix() + "problem of " + std::to_string(n) + " variables and " +
                     std::to_string(m) + " constraints is too large for dense structures.");
  }
}

// Largest violation of the box and of con_lb <= g(w) <= con_ub at w (absolute).
double MaxViolation(const sdk::ProblemView& view, const double* w, std::vector<double>& g) {
  const clothmpc_problem& p = view.raw();
  double worst = 0.0;
  for (int i = 0; i < p.num_vars; ++i) {
    worst = std::max({worst, p.var_lb[i] - w[i], w[i] - p.var_ub[i]});
  }
  if (p.num_constraints > 0) {
    g.resize(static_cast<size_t>(p.num_constraints));
    view.Constraints(w, g.data());
    for (int i = 0; i < p.num_constraints; ++i) {
      worst = std::max({worst, p.con_lb[i] - g[i], g[i] - p.con_ub[i]});
    }
  }
  return worst;
}

}  // namespace

clothmpc_solve_status ToSolveStatus(Ipopt::ApplicationReturnStatus status, StopReason stop) {
  switch (status) {
    case Ipopt::Solve_Succeeded:
      return CLOTHMPC_SOLVE_OPTIMAL;
    case Ipopt::Solved_To_Acceptable_Level:
    case Ipopt::Feasible_Point_Found:  // square problems: the feasible point is the solution
      return CLOTHMPC_SOLVE_ACCEPTABLE;
    case Ipopt::Maximum_Iterations_Exceeded:
      return CLOTHMPC_SOLVE_MAX_ITER;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return CLOTHMPC_SOLVE_TIME_LIMIT;
    case Ipopt::User_Requested_Stop:
      return stop == StopReason::kWallTime ? CLOTHMPC_SOLVE_TIME_LIMIT : CLOTHMPC_SOLVE_CANCELLED;
    case Ipopt::Infeasible_Problem_Detected:
      return CLOTHMPC_SOLVE_INFEASIBLE;
    case Ipopt::Search_Direction_Becomes_Too_Small:
    case Ipopt::Diverging_Iterates:
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
    case Ipopt::Invalid_Number_Detected:
      return CLOTHMPC_SOLVE_NUMERICAL;
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
    case Ipopt::Invalid_Problem_Definition:
    case Ipopt::Invalid_Option:
    case Ipopt::Unrecoverable_Exception:
    case Ipopt::NonIpopt_Exception_Thrown:
    case Ipopt::Insufficient_Memory:
    case Ipopt::Internal_Error:
      return CLOTHMPC_SOLVE_FAILED;
  }
  return CLOTHMPC_SOLVE_FAILED;
}

IpoptSolver::IpoptSolver(const json& config, const sdk::Context& /*context*/)
    : settings_(IpoptSettings::FromJson(config)), tnlp_(new DenseTnlp()) {
  app_ = MakeApplication(settings_, settings_.options);
  Ipopt::ApplicationReturnStatus status{};
  if (!ProbeRejects(*app_, settings_.print_level, &status)) return;
  // Some options pass the registry but fail when Ipopt builds its algorithm (e.g. a
  // linear_solver that this Ipopt was built without). Find the one to blame.
  for (const auto& [name, value] : settings_.options.items()) {
    json alone = json::object();
    alone[name] = value;
    Ipopt::SmartPtr<Ipopt::IpoptApplication> trial = MakeApplication(settings_, alone);
    Ipopt::ApplicationReturnStatus trial_status{};
    if (ProbeRejects(*trial, 0, &trial_status)) {
      throw sdk::Error(Prefix() + "/options/" + name + " = " + value.dump() +
                       " is rejected by Ipopt " IPOPT_VERSION " when it runs (" +
                       StatusName(trial_status) + ").");
    }
  }
  throw sdk::Error(Prefix() + "Ipopt cannot run with these settings (" + StatusName(status) +
                   " on a 2-variable probe problem).");
}

void IpoptSolver::DoSolve(const clothmpc_problem& problem, clothmpc_solution& solution) {
  const Clock::time_point start = Clock::now();
  const sdk::ProblemView view(problem);
  CheckProblem(view);
  const size_t n = static_cast<size_t>(problem.num_vars);
  const size_t m = static_cast<size_t>(problem.num_constraints);

  clothmpc_solve_status status = CLOTHMPC_SOLVE_CANCELLED;
  int iterations = 0;
  const double* w = problem.initial_guess;
  const double* multipliers = nullptr;
  if (!view.ShouldStop()) {
    Ipopt::OptionsList& o = *app_->Options();
    o.SetNumericValue("max_cpu_time",
                      problem.time_limit_s > 0.0 ? problem.time_limit_s : kIpoptDefaultMaxCpuTime);
    const bool warm = settings_.warm_start && m > 0 && problem.initial_multipliers != nullptr;
    o.SetStringValue("warm_start_init_point", warm ? "yes" : "no");
    tnlp_->Bind(view, warm, start, problem.time_limit_s);
    const Ipopt::ApplicationReturnStatus result = app_->OptimizeTNLP(Ipopt::GetRawPtr(tnlp_));
    status = ToSolveStatus(result, tnlp_->stop_reason());
    iterations = tnlp_->iterations();
    if (tnlp_->finalized()) {
      w = tnlp_->x().data();
      multipliers = tnlp_->lambda().data();
    }
  }

  std::copy(w, w + n, solution.w);
  if (solution.multipliers != nullptr && m > 0) {
    if (multipliers != nullptr) {
      std::copy(multipliers, multipliers + m, solution.multipliers);
    } else if (problem.initial_multipliers != nullptr) {
      std::copy(problem.initial_multipliers, problem.initial_multipliers + m,
                solution.multipliers);
    } else {
      std::fill(solution.multipliers, solution.multipliers + m, 0.0);
    }
  }
  solution.status = status;
  solution.iterations = iterations;
  solution.objective = view.Objective(solution.w);
  solution.max_constraint_violation = MaxViolation(view, solution.w, g_);
  solution.solve_time_s = std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace clothmpc::solver_ipopt
