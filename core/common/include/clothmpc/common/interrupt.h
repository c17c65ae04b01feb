// Stopping on SIGINT or SIGTERM (docs/reliability.md, "Stop safely"): the way every lab ends
// an experiment. The first signal is only recorded; the closed loop looks at it once per control
// step, holds the robot and writes the steps done. A second signal ends the process at once.
#ifndef CLOTHMPC_COMMON_INTERRUPT_H_
#define CLOTHMPC_COMMON_INTERRUPT_H_

namespace clothmpc {

/// Installs the handlers of SIGINT and SIGTERM for a command that honours them (`clothmpc run`).
/// The first signal sets InterruptSignal() and says on stderr that the run stops at its next
/// step; a second one (either) restores the default action and re-raises itself, so the process
/// ends as if no handler were installed.
/// Commands that do not look at InterruptSignal() must not call this: they keep the default
/// action (end at once; a sweep's or learner's children die with it, see SpawnSelf).
void InstallInterruptHandlers();

/// 0, or the number of the first SIGINT / SIGTERM since InstallInterruptHandlers().
/// Async-signal-safe to read from any thread.
int InterruptSignal();

/// "SIGINT", "SIGTERM" (or "signal N").
const char* InterruptSignalName(int signal);

}  // namespace clothmpc

#endif  // CLOTHMPC_COMMON_INTERRUPT_H_
