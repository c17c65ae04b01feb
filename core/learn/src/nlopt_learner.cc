#include "clothmpc/learn/nlopt_learner.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlopt.h>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"

namespace clothmpc::learn {

namespace {

using Clock = std::chrono::steady_clock;

struct Run {
  const RewardFunction* reward;
  const NloptLearnerOptions* o;
  NloptLearnerResult* out;
  Clock::time_point start;
  nlopt_opt opt;
};

double Objective(unsigned n, const double* x, double* grad, void* data) {
  auto* run = static_cast<Run*>(data);
  const Eigen::VectorXd theta = Eigen::Map<const Eigen::VectorXd>(x, n);
  double r = (*run->reward)(theta, 0);
  if (std::isnan(r) || r < run->o->min_reward) r = run->o->min_reward;
  NloptLearnerResult& out = *run->out;
  ++out.evaluations;
  if (r > out.best_reward) {
    out.best_reward = r;
    out.best_theta = theta;
  }
  Evaluation e;
  e.index = out.evaluations;
  e.elapsed_s = std::chrono::duration<double>(Clock::now() - run->start).count();
  e.reward = r;
  e.best_reward = out.best_reward;
  e.theta = theta;
  out.history.push_back(e);
  if (out.evaluations_to_target == 0 && std::isfinite(run->o->target_reward) &&
      r >= run->o->target_reward) {
    out.evaluations_to_target = out.evaluations;
    out.seconds_to_target = e.elapsed_s;
    nlopt_force_stop(run->opt);
  }
  const NloptLearnerOptions& o = *run->o;
  if (o.progress != nullptr && o.progress_every > 0 && out.evaluations % o.progress_every == 0) {
    char line[200];
    std::snprintf(line, sizeof(line), "%s evaluation %ld/%ld  best %.5g  last %.5g  %.0f s",
                  o.label.c_str(), out.evaluations, o.max_evaluations, out.best_reward, r, e.elapsed_s);
    *o.progress << (o.progress_in_place ? "\r" : "") << line << (o.progress_in_place ? "\033[K" : "\n") << std::flush;
  }
  return r;
}

std::string ResultText(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "success";
    case NLOPT_STOPVAL_REACHED: return "stopval reached";
    case NLOPT_FTOL_REACHED: return "ftol reached";
    case NLOPT_XTOL_REACHED: return "xtol reached";
    case NLOPT_MAXEVAL_REACHED: return "max evaluations reached";
    case NLOPT_MAXTIME_REACHED: return "max time reached";
    case NLOPT_FORCED_STOP: return "target reward reached";
    case NLOPT_ROUNDOFF_LIMITED: return "round-off limited";
    case NLOPT_OUT_OF_MEMORY: return "out of memory";
    case NLOPT_INVALID_ARGS: return "invalid arguments";
    default: return "failure";
  }
}

}  // namespace

NloptLearnerResult RunNloptLearner(const Eigen::VectorXd& x0, const RewardFunction& reward,
                                   const NloptLearnerOptions& o) {
  const unsigned n = static_cast<unsigned>(x0.size());
  nlopt_algorithm algorithm;
  if (o.algorithm == "bobyqa") {
    algorithm = NLOPT_LN_BOBYQA;
  } else if (o.algorithm == "subplex") {
    algorithm = NLOPT_LN_SBPLX;
  } else if (o.algorithm == "crs2") {
    algorithm = NLOPT_GN_CRS2_LM;
  } else {
    throw InputError("learner = \"" + o.algorithm + "\"; expected bobyqa, subplex or crs2");
  }
  if (o.lower.size() != x0.size() || o.upper.size() != x0.size()) {
    throw InputError("learner bounds: " + std::to_string(o.lower.size()) + " lower and " +
                     std::to_string(o.upper.size()) + " upper values for " + std::to_string(n) + " parameters");
  }
  for (unsigned i = 0; i < n; ++i) {
    if (!(o.lower[i] < o.upper[i]) || !std::isfinite(o.lower[i]) || !std::isfinite(o.upper[i])) {
      throw InputError("learner bounds [" + std::to_string(i) + "]: [" + std::to_string(o.lower[i]) + ", " +
                       std::to_string(o.upper[i]) + "]; expected finite lower < upper");
    }
  }
  NloptLearnerResult out;
  nlopt_srand(o.seed);
  nlopt_opt opt = nlopt_create(algorithm, n);
  Run run{&reward, &o, &out, Clock::now(), opt};
  nlopt_set_lower_bounds(opt, o.lower.data());
  nlopt_set_upper_bounds(opt, o.upper.data());
  nlopt_set_max_objective(opt, &Objective, &run);
  nlopt_set_maxeval(opt, static_cast<int>(o.max_evaluations));
  nlopt_set_xtol_rel(opt, o.xtol_rel);
  if (o.population > 0) nlopt_set_population(opt, static_cast<unsigned>(o.population));
  if (o.initial_step.size() == x0.size()) nlopt_set_initial_step(opt, o.initial_step.data());
  Eigen::VectorXd x = x0.cwiseMax(o.lower).cwiseMin(o.upper);
  double value = 0;
  const nlopt_result status = nlopt_optimize(opt, x.data(), &value);
  nlopt_destroy(opt);
  out.stop_reason = ResultText(status);
  out.wall_s = std::chrono::duration<double>(Clock::now() - run.start).count();
  if (o.progress != nullptr && o.progress_in_place) *o.progress << "\n";
  if (out.best_theta.size() != x0.size()) {
    // NLopt refused the problem before its first evaluation; BOBYQA does so when an initial
    // step is larger than the distance to a bound it has to keep.
    std::string steps;
    for (unsigned i = 0; i < n && o.initial_step.size() == x0.size(); ++i) {
      steps += (i ? ", " : "") + std::to_string(o.initial_step[i]) + " in [" + std::to_string(o.lower[i]) + ", " +
               std::to_string(o.upper[i]) + "]";
    }
    throw InputError("NLopt " + o.algorithm + " stopped before its first evaluation (" + out.stop_reason +
                     "); initial steps (sqrt of /parameters/variance) and boxes: " + steps +
                     "; expected every step smaller than its box");
  }
  return out;
}

void WriteEvaluations(const std::filesystem::path& file, const std::vector<Evaluation>& history) {
  std::ostringstream out;
  out << "evaluation,elapsed_s,reward,best_reward";
  if (!history.empty()) {
    for (Eigen::Index j = 0; j < history.front().theta.size(); ++j) out << ",theta_" << j;
  }
  out << "\n";
  char buf[40];
  for (const Evaluation& e : history) {
    out << e.index;
    for (double v : {e.elapsed_s, e.reward, e.best_reward}) {
      std::snprintf(buf, sizeof(buf), ",%.17g", v);
      out << buf;
    }
    for (Eigen::Index j = 0; j < e.theta.size(); ++j) {
      std::snprintf(buf, sizeof(buf), ",%.17g", e.theta[j]);
      out << buf;
    }
    out << "\n";
  }
  WriteFileAtomically(file, out.str());
}

}  // namespace clothmpc::learn
