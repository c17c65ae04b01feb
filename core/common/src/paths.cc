#include "clothmpc/common/paths.h"

#include <cstdlib>

#include "clothmpc/common/error.h"

#ifndef CLOTHMPC_COMPILED_SOURCE_DIR
#define CLOTHMPC_COMPILED_SOURCE_DIR "."
#endif

namespace clothmpc {

std::filesystem::path ProjectDir() {
  if (const char* env = std::getenv("CLOTHMPC_PROJECT_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  return CLOTHMPC_COMPILED_SOURCE_DIR;
}

std::filesystem::path DataDir() {
  if (const char* env = std::getenv("CLOTHMPC_DATA"); env != nullptr && *env != '\0') {
    return env;
  }
  std::error_code ec;
  const std::filesystem::path sibling = ProjectDir() / ".." / "shared" / "data";
  if (std::filesystem::is_directory(sibling, ec)) {
    return std::filesystem::weakly_canonical(sibling, ec);
  }
  return {};
}

std::filesystem::path ThisExecutable() {
  std::error_code ec;
  std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec || p.empty()) throw RuntimeError("cannot find the clothmpc binary (/proc/self/exe: " + ec.message() + ")");
  return p;
}

}  // namespace clothmpc
