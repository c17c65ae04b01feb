// Small file helpers shared by the sweep's modules.
#ifndef CLOTHMPC_SWEEP_IO_H_
#define CLOTHMPC_SWEEP_IO_H_

#include <cstddef>
#include <filesystem>
#include <string>

namespace clothmpc::sweep {

/// Returns the bytes of `file`, or "" when it cannot be read.
std::string ReadText(const std::filesystem::path& file);

/// Returns at most the last `max_lines` lines and `max_bytes` bytes of `file` (a stderr tail).
std::string Tail(const std::filesystem::path& file, size_t max_bytes, int max_lines);

/// Formats seconds as M:SS or H:MM:SS (progress lines).
std::string Duration(double s);

}  // namespace clothmpc::sweep

#endif  // CLOTHMPC_SWEEP_IO_H_
