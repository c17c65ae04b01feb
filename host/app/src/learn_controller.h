// `clothmpc learn controller`: REPS over the MPC weights in closed-loop simulation
// (method-notes §4.3, paper Sec. V-B), and the greedy R/Q threshold search (Exps5).
#ifndef CLOTHMPC_APP_LEARN_CONTROLLER_H_
#define CLOTHMPC_APP_LEARN_CONTROLLER_H_

#include <string>
#include <vector>

#include "clothmpc/learn/controller_weights.h"

namespace clothmpc::app {

/// positional = {"controller", CONFIG} or {"controller"[, FOLDER]} with `all`. Returns the exit
/// status; throws InputError (exit 2) for bad input before anything is written.
int LearnControllerCommand(const std::vector<std::string>& positional, const std::vector<std::string>& sets,
                           const std::string& out, int threads, bool all, bool quiet);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_LEARN_CONTROLLER_H_
