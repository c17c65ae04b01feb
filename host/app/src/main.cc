// clothmpc: the command-line host. Exit status: 0 ok, 1 runtime failure, 2 bad input.
// Every command is declared in the registry (commands.cc); this file only dispatches.
#include <malloc.h>

#include <csignal>
#include <iostream>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/sdk/abi.h"
#include "clothmpc_version.h"
#include "commands.h"

namespace clothmpc {
namespace {

int Main(int argc, char** argv) {
  using app::Commands;
  if (argc < 2) {
    std::cerr << app::TopUsage();
    return 2;
  }
  const std::vector<std::string> words(argv + 1, argv + argc);
  const std::string& command = words[0];
  if (command == "--help" || command == "-h" || command == "help") {
    std::cout << app::TopUsage();
    return 0;
  }
  if (command == "--version") {
    std::cout << "clothmpc " << CLOTHMPC_VERSION << " (plug-in ABI " << CLOTHMPC_ABI_MAJOR << "." << CLOTHMPC_ABI_MINOR
              << ")\n";
    return 0;
  }
  const std::string key = app::CommandKey(words);
  for (const app::Command& c : Commands()) {
    if (c.key != key) continue;
    const app::CommandSpec& spec = c.spec();
    // The words after the command's name ("learn model" is two words).
    const size_t skip = key.rfind("learn ", 0) == 0 ? 2 : 1;
    const app::ParsedArgs args = app::Parse(spec, std::vector<std::string>(words.begin() + skip, words.end()));
    if (args.help()) {
      std::cout << app::HelpText(spec);
      return 0;
    }
    return c.run(args);
  }
  if (command == "learn") {
    // `clothmpc learn --help`: both subcommands; otherwise the subcommand is missing or unknown.
    if (words.size() > 1 && (words[1] == "--help" || words[1] == "-h")) {
      std::cout << app::HelpText(app::LearnModelSpec()) << "\n" << app::HelpText(app::LearnControllerSpec());
      return 0;
    }
    if (words.size() < 2) {
      throw InputError("clothmpc learn needs what to learn: model or controller; see clothmpc learn --help");
    }
    throw InputError("clothmpc learn " + words[1] + ": unknown; expected model or controller");
  }
  throw InputError("unknown command \"" + command + "\"; " + app::CommandList());
}

}  // namespace
}  // namespace clothmpc

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f) then fails the write with EFBIG, which the atomic writer
  // reports like a full disk, instead of killing the process mid-file.
  std::signal(SIGXFSZ, SIG_IGN);
  // Replays, rollouts and fits allocate and free 3N x T matrices of a few MB thousands of times.
  // glibc's defaults serve each from fresh mmap'd or trimmed-and-regrown pages, so every replay
  // paid the kernel's page faults and zeroing again (about 40 % of a linear COM learning run).
  // Keeping freed memory for reuse removes that cost and changes no result.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  try {
    return clothmpc::Main(argc, argv);
  } catch (const clothmpc::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "clothmpc: " << e.what() << "\n";
    return 1;
  }
}
