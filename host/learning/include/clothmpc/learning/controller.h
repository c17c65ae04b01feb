// Controller learning in closed-loop simulation (`clothmpc learn controller`, docs/method.md §4.3,
// paper Sec. V-B): the MPC weights learned by REPS (Exps3) or the greedy search (Exps5), each
// rollout a `clothmpc run` of this executable in its own process.
#ifndef CLOTHMPC_LEARNING_CONTROLLER_H_
#define CLOTHMPC_LEARNING_CONTROLLER_H_

#include <filesystem>
#include <string>
#include <vector>

namespace clothmpc::learning {

/// One learning run of the controller-learning config `config` with the --set overrides `sets`
/// into `out_flag` (default runs/learn_ctrl_<config name>), `threads` rollouts at once; resumable.
/// @throws InputError for a bad config (nothing written); RuntimeError when the learned
///         weights' closed-loop run fails.
void LearnController(const std::filesystem::path& config, const std::vector<std::string>& sets,
                     const std::string& out_flag, int threads, bool quiet);

/// Every FOLDER/*.json but base*.json into `out_flag` (default runs/learn_ctrl_<folder>), then
/// report.{md,csv} beside the authors' LearntCtrl_Data.csv. Returns the exit status.
int LearnControllerAll(const std::filesystem::path& folder, const std::vector<std::string>& sets,
                       const std::string& out_flag, int threads, bool quiet);

}  // namespace clothmpc::learning

#endif  // CLOTHMPC_LEARNING_CONTROLLER_H_
