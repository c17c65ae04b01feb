#ifndef CLOTHMPC_COMMON_ATOMIC_FILE_H_
#define CLOTHMPC_COMMON_ATOMIC_FILE_H_

#include <filesystem>
#include <string_view>

namespace clothmpc {

/// Writes `content` to `path` so that readers see either the old file or the whole new one:
/// a temporary file in the same folder, flushed and fsync'ed, then rename(2).
/// @throws RuntimeError naming the path and the OS error (e.g. a full disk); the temporary
///         file is removed and `path` is left untouched.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view content);

/// Removes the temporary files WriteFileAtomically leaves in `folder` (not below it) when its
/// process is killed mid-write (".<name>.tmp.<pid>.<n>"). Call it only where no other process
/// writes into `folder` (a resumed sweep, before it starts a run there). Returns how many.
int RemoveStaleTemporaries(const std::filesystem::path& folder);

}  // namespace clothmpc

#endif  // CLOTHMPC_COMMON_ATOMIC_FILE_H_
