// `clothmpc learn`: model identification from real recordings with REPS or an NLopt learner
// (method-notes §4.1-4.2; README "Learning (REPS)").
#ifndef CLOTHMPC_APP_LEARN_COMMAND_H_
#define CLOTHMPC_APP_LEARN_COMMAND_H_

namespace clothmpc::app {

/// Runs `clothmpc learn <what> ...`; argv[first] is <what> ("model"). Parses its own options.
/// Returns the exit status; throws InputError (exit 2) for bad input before anything is written.
int LearnCommand(int argc, char** argv, int first);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_LEARN_COMMAND_H_
