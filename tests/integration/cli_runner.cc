#include "cli_runner.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>

namespace clothmpc::testing {
namespace fs = std::filesystem;

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(ReadFile(p)); }

void WriteFile(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

namespace {

// The folders FreshDir made in this process. At exit they are removed when every test of the
// process passed, and kept (and named) when one failed, so that a developer's /tmp does not fill
// with the suite's runs (about 5 GB after a few hundred suites) and a failure can be inspected.
std::mutex made_mutex;
std::vector<fs::path>& Made() {
  static std::vector<fs::path>* made = new std::vector<fs::path>;  // outlives static destruction
  return *made;
}

void RemoveMadeIfPassed() {
  const std::lock_guard<std::mutex> lock(made_mutex);
  // Runs before gtest's UnitTest is destroyed (it was made before the first FreshDir registered
  // this handler). A benchmark linking this file has no failed test.
  const bool passed = ::testing::UnitTest::GetInstance()->Passed();
  for (const fs::path& d : Made()) {
    if (passed) {
      std::error_code ignored;
      fs::remove_all(d, ignored);
    } else if (fs::exists(d)) {
      std::fprintf(stderr, "kept for inspection: %s\n", d.c_str());
    }
  }
}

}  // namespace

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("clothmpc_it_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  const std::lock_guard<std::mutex> lock(made_mutex);
  if (Made().empty()) std::atexit(RemoveMadeIfPassed);
  Made().push_back(d);
  return d;
}

CliResult RunCli(const std::string& args, const std::string& env) { return RunCliIn(CLOTHMPC_SOURCE_DIR, args, env); }

CliResult RunCliIn(const fs::path& working_dir, const std::string& args, const std::string& env) {
  static int counter = 0;
  const fs::path dir = FreshDir("cli" + std::to_string(counter++));
  const std::string cmd = "cd '" + working_dir.string() + "' && env " + env + " '" CLOTHMPC_BIN "' " +
                          args + " > '" + (dir / "out").string() + "' 2> '" +
                          (dir / "err").string() + "'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(dir / "out");
  r.err = ReadFile(dir / "err");
  fs::remove_all(dir);
  return r;
}

std::map<std::string, fs::file_time_type> FinishedRuns(const fs::path& out) {
  std::map<std::string, fs::file_time_type> k;
  std::error_code ec;
  if (!fs::is_directory(out / "runs", ec)) return k;
  for (const auto& e : fs::directory_iterator(out / "runs")) {
    if (fs::exists(e.path() / "kpis.json")) k[e.path().filename().string()] = fs::last_write_time(e.path() / "kpis.json");
  }
  return k;
}

fs::path DataPack() {
  if (const char* env = std::getenv("CLOTHMPC_DATA")) return env;
  return fs::path(CLOTHMPC_SOURCE_DIR) / ".." / "shared" / "data";
}

}  // namespace clothmpc::testing
