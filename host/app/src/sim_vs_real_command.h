// `clothmpc sim-vs-real`: does the simulated scheme predict the real one? The simulated scheme
// run as each of the authors' real closed-loop runs (the data pack's closed_loop/index.csv),
// and the tracking error of both computed the same way (README "Simulated against real").
#ifndef CLOTHMPC_APP_SIM_VS_REAL_COMMAND_H_
#define CLOTHMPC_APP_SIM_VS_REAL_COMMAND_H_

namespace clothmpc::app {

/// argv[first..] are the options. Returns the exit status (1: a simulated run failed; the
/// others are compared); throws InputError (exit 2, nothing written) for bad input.
int SimVsRealCommand(int argc, char** argv, int first);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_SIM_VS_REAL_COMMAND_H_
