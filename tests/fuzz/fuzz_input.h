// Shared by the fuzz targets (tests/fuzz/*_fuzz.cc): the loaders read files, so each input is
// written to a private temporary folder first. What a target may throw is only InputError (a
// clear one-line rejection); anything else escaping (a json::type_error, std::bad_alloc, a
// length_error) is a bug the fuzzer reports as a crash.
#ifndef CLOTHMPC_TESTS_FUZZ_FUZZ_INPUT_H_
#define CLOTHMPC_TESTS_FUZZ_FUZZ_INPUT_H_

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "clothmpc/common/error.h"

namespace clothmpc::fuzz {

/// A folder of its own for this process, emptied at exit by the OS's tmp cleaning only (the
/// fuzzer runs millions of inputs: no per-input create/remove of the folder).
inline const std::filesystem::path& WorkDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d =
        std::filesystem::temp_directory_path() / ("clothmpc_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::filesystem::path WriteInput(const std::string& name, std::string_view bytes) {
  const std::filesystem::path p = WorkDir() / name;
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return p;
}

/// Splits `bytes` at each "\n#--\n" (the container of multi-file inputs).
inline std::vector<std::string_view> Sections(std::string_view bytes) {
  std::vector<std::string_view> parts;
  constexpr std::string_view kSep = "\n#--\n";
  while (true) {
    const size_t at = bytes.find(kSep);
    if (at == std::string_view::npos) break;
    parts.push_back(bytes.substr(0, at));
    bytes.remove_prefix(at + kSep.size());
  }
  parts.push_back(bytes);
  return parts;
}

/// Runs `body`; an InputError is the expected rejection. Its message must be one line.
template <typename F>
int Expect(F&& body) {
  try {
    body();
  } catch (const InputError& e) {
    const std::string_view what = e.what();
    if (what.empty() || what.find('\n') != std::string_view::npos) std::abort();  // not one clear line
  }
  return 0;
}

}  // namespace clothmpc::fuzz

#endif  // CLOTHMPC_TESTS_FUZZ_FUZZ_INPUT_H_
