// `clothmpc replay-closed-loop`: the project's controller and B-SOM on the authors' recorded
// real closed-loop runs, beside the commands their node sent (README "Replay of the real
// closed-loop runs").
#ifndef CLOTHMPC_APP_REPLAY_CLOSED_LOOP_COMMAND_H_
#define CLOTHMPC_APP_REPLAY_CLOSED_LOOP_COMMAND_H_

namespace clothmpc::app {

/// argv[first..] are the options. Returns the exit status; throws InputError (exit 2).
int ReplayClosedLoopCommand(int argc, char** argv, int first);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_REPLAY_CLOSED_LOOP_COMMAND_H_
