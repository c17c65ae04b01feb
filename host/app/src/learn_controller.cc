// `clothmpc learn controller CONFIG` and `--all [FOLDER]`: reads the flags and runs the controller
// learning of host/learning (clothmpc/learning/controller.h, docs/method.md §4.3).
#include <filesystem>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/learning/controller.h"
#include "commands.h"
#include "learn_util.h"

namespace clothmpc::app {

namespace fs = std::filesystem;

const CommandSpec& LearnControllerSpec() {
  static const CommandSpec spec = {
      "learn controller",
      "learn the MPC weights in closed-loop simulation (REPS, greedy)",
      {{"CONFIG", {"--set", "-j", "--out", "--quiet"}, true}, {"--all [FOLDER]", {"--set", "-j", "--out", "--quiet"}, true}},
      "Learns the MPC weights in closed-loop simulation (docs/method.md §4.3): structure W1 [q, r],\n"
      "W2 [qx, qy, qz, r] or W3 [qx, qy, qz, κ] (R = Q 10^κ), reward RwdE (−KPI1 mm) or RwdET\n"
      "(−KPI1 − TOV), constant or adaptive Q, u or Δu penalty. Each rollout is `clothmpc run` of\n"
      "/experiment (with /set and the sample's weights) in its own process, -j N at once; a rollout\n"
      "that fails, crashes or passes /rollout_time_limit_s scores min_reward. /learner reps (Exps3)\n"
      "or greedy (Exps5: the lowest stable r at q = 1). DIR (default runs/learn_ctrl_<config name>)\n"
      "receives config.resolved.json, epochs/ (REPS) or greedy.csv, final_run/ (the learned\n"
      "weights re-simulated), config.learned.json (the experiment with them) and result.json; a\n"
      "killed run resumes. --all runs every FOLDER/*.json but base*.json (default\n"
      "configs/paper/learn_ctrl: the paper's 24) into DIR (default runs/learn_ctrl_<folder>) and\n"
      "writes report.{md,csv} beside the authors' LearntCtrl_Data.csv, with the ranking check.\n",
      {kSetFlag,
       {"-j", "N", "N rollouts at once, each a clothmpc run process", false, {"--jobs"}},
       {"--out", "DIR", "the learning folder (default runs/learn_ctrl_<config name>)"},
       {"--all", "", "every FOLDER/*.json but base*.json (default configs/paper/learn_ctrl)"},
       {"--quiet", "", "print nothing", false, {"-q"}}},
      ""};
  return spec;
}

int LearnControllerCommand(const ParsedArgs& args) {
  const std::vector<std::string>& positional = args.positional();
  const std::vector<std::string> sets = args.All("--set");
  const std::string out = args.Get("--out");
  const int threads = JobsArg(args);
  const bool quiet = args.Has("--quiet");
  if (args.Has("--all")) {
    if (positional.size() > 1) throw InputError("clothmpc learn controller --all takes at most one FOLDER; see --help");
    const fs::path folder = positional.size() == 1 ? fs::path(positional[0]) : ProjectDir() / "configs" / "paper" / "learn_ctrl";
    return learning::LearnControllerAll(folder, sets, out, threads, quiet);
  }
  if (positional.size() != 1) throw InputError("clothmpc learn controller takes exactly one CONFIG (or --all [FOLDER]); see --help");
  learning::LearnController(positional[0], sets, out, threads, quiet);
  return 0;
}

}  // namespace clothmpc::app
