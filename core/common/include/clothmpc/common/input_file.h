// Bounded input: every reader checks what a path names before it opens it, so that a FIFO
// blocks nobody, /dev/zero or /dev/urandom is not read until memory runs out, and a file far
// larger than any input of its kind is refused before a byte of it is held (docs/reliability.md,
// hostile-input table, "special file" and "too large" columns).
#ifndef CLOTHMPC_COMMON_INPUT_FILE_H_
#define CLOTHMPC_COMMON_INPUT_FILE_H_

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace clothmpc {

/// The largest input of each kind. Each is far above the largest real one (the data pack's
/// largest CSV is 3 MB, a config is a few kB) and far below what would exhaust memory.
constexpr std::uintmax_t kMaxJsonFileBytes = std::uintmax_t{64} << 20;    ///< configs, trajectories, matrices, meta.json
constexpr std::uintmax_t kMaxTableFileBytes = std::uintmax_t{1} << 30;    ///< CSV tables: recordings, LUTs, pack runs
constexpr std::uintmax_t kMaxPluginFileBytes = std::uintmax_t{1} << 30;   ///< plug-in shared libraries
constexpr std::uintmax_t kMaxBagFileBytes = std::uintmax_t{64} << 30;     ///< ROS 1 bags (read by index, not whole)

/// Checks that `path` names a regular file (symbolic links followed) of at most `max_bytes`,
/// without opening it (opening a FIFO blocks).
/// @param what the kind of file expected, for the message ("a JSON file", "a CSV file").
/// @throws InputError "PATH: no such file", "PATH: is a directory, expected WHAT",
///   "PATH: is a character device, not a regular file; expected WHAT" (also FIFO, socket,
///   block device), "PATH: N bytes, more than the M allowed for WHAT".
void CheckInputFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string_view what);

/// CheckInputFile, then the whole file. Reads at most `max_bytes` + 1 bytes: a file that grows
/// past the bound while it is read is refused like one that was too large from the start.
/// @throws InputError as CheckInputFile, or "PATH: cannot open (REASON)".
std::string ReadInputFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string_view what);

/// "64 MiB", "1 GiB": a byte bound as the messages and docs/reliability.md state it.
std::string ByteBoundText(std::uintmax_t bytes);

}  // namespace clothmpc

#endif  // CLOTHMPC_COMMON_INPUT_FILE_H_
