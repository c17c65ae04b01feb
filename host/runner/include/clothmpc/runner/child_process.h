// Child runs of the CLI (a sweep's runs, a controller-learning run's rollouts): this same
// executable started again with other arguments.
#ifndef CLOTHMPC_RUNNER_CHILD_PROCESS_H_
#define CLOTHMPC_RUNNER_CHILD_PROCESS_H_

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace clothmpc::runner {

/// Starts this executable with `args` (args[0] is its argv[0]), stdin and stdout on /dev/null,
/// stderr into `stderr_file`; returns its pid (the caller waits for it).
///
/// It execs /proc/self/exe, not a path: a rebuild of clothmpc during a long sweep or learning
/// run replaces the file, and every child must be the binary the run started (and hashed) with.
/// The child dies with its parent (PR_SET_PDEATHSIG, SIGKILL): a sweep or learning run killed
/// with SIGKILL takes its children with it, so that its resume never races a stray child still
/// writing into the folder the resume reuses (found by the kill-and-resume loop: an orphaned
/// rollout's kpis.json was read as the next rollout's). The signal follows the thread that
/// called SpawnSelf, which must therefore wait for the child itself. The child leads a process
/// group of its own, so that a terminal's Ctrl-C stops the parent (sweeps and learning keep the
/// default action: they end as after a kill and resume alike) and, with it, the child.
/// @throws RuntimeError when fork fails.
pid_t SpawnSelf(const std::vector<std::string>& args, const std::filesystem::path& stderr_file);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_CHILD_PROCESS_H_
