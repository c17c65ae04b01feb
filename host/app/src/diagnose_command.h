// `clothmpc synth` (recordings with hidden effects) and `clothmpc diagnose` (the discrepancy
// workflow of issue 8); the work is in host/diagnose.
#ifndef CLOTHMPC_APP_DIAGNOSE_COMMAND_H_
#define CLOTHMPC_APP_DIAGNOSE_COMMAND_H_

namespace clothmpc::app {

int SynthCommand(int argc, char** argv, int first);
int DiagnoseCommand(int argc, char** argv, int first);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_DIAGNOSE_COMMAND_H_
