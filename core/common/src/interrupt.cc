#include "clothmpc/common/interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <csignal>

namespace clothmpc {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void OnInterrupt(int signal) {
  if (g_signal != 0) {
    // The second signal: the user insists. End now, by the signal itself (exit status 128 + N).
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    ::sigemptyset(&dfl.sa_mask);
    ::sigaction(signal, &dfl, nullptr);
    ::raise(signal);
    return;
  }
  g_signal = signal;
  // Said at once (write is async-signal-safe): the run may need a whole step to stop.
  static const char kInt[] = "clothmpc: SIGINT: stopping at the next control step and keeping the record; send it again to quit at once\n";
  static const char kTerm[] = "clothmpc: SIGTERM: stopping at the next control step and keeping the record; send it again to quit at once\n";
  const char* text = signal == SIGINT ? kInt : kTerm;
  const size_t length = signal == SIGINT ? sizeof kInt - 1 : sizeof kTerm - 1;
  const ssize_t written = ::write(STDERR_FILENO, text, length);
  (void)written;
}

}  // namespace

void InstallInterruptHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnInterrupt;
  ::sigemptyset(&sa.sa_mask);
  // SA_RESTART: a read or a wait in a plug-in goes on; the loop looks at the flag each step.
  sa.sa_flags = SA_RESTART;
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

int InterruptSignal() { return g_signal; }

const char* InterruptSignalName(int signal) {
  switch (signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "signal";
  }
}

}  // namespace clothmpc
