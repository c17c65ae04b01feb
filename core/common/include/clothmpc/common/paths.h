#ifndef CLOTHMPC_COMMON_PATHS_H_
#define CLOTHMPC_COMMON_PATHS_H_

#include <filesystem>

namespace clothmpc {

/// The clothmpc project root (configs/, trajectories): $CLOTHMPC_PROJECT_DIR if set, else the
/// compiled-in source directory.
std::filesystem::path ProjectDir();

/// The authors' data pack: $CLOTHMPC_DATA if set, else <project>/../shared/data if it exists,
/// else an empty path (a user's machine has no data pack).
std::filesystem::path DataDir();

/// The path of the running binary (/proc/self/exe resolved), for job scripts and messages.
/// Children of a long run exec "/proc/self/exe" itself instead: a rebuild during the run
/// replaces the file at this path, while /proc/self/exe stays this very binary.
/// @throws RuntimeError when /proc/self/exe does not resolve.
std::filesystem::path ThisExecutable();

}  // namespace clothmpc

#endif  // CLOTHMPC_COMMON_PATHS_H_
