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

}  // namespace clothmpc

#endif  // CLOTHMPC_COMMON_ATOMIC_FILE_H_
