#include "learn_util.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"

extern char** environ;

namespace clothmpc::app {

namespace fs = std::filesystem;
using nlohmann::json;

std::vector<std::string> IssueLines(const std::vector<config::Issue>& issues) {
  std::vector<std::string> lines;
  for (const config::Issue& i : issues) lines.push_back(i.message);
  return lines;
}

std::string Issue(const config::Document& doc, const std::string& pointer, const std::string& allowed) {
  const json::json_pointer p(pointer);
  return config::FormatIssue(doc, pointer, doc.value.contains(p) ? config::ValueText(doc.value[p]) : "", allowed);
}

std::string Num(double v, const char* fmt) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

void CheckOrWriteResolvedConfig(const json& resolved, const fs::path& out) {
  const fs::path file = out / "config.resolved.json";
  json mine = resolved;
  mine.erase("description");
  std::error_code ec;
  if (fs::exists(file, ec)) {
    std::ifstream in(file);
    json theirs;
    try {
      theirs = json::parse(in);
    } catch (const json::exception&) {
      throw InputError(file.string() + ": not valid JSON; remove the folder or choose another --out");
    }
    theirs.erase("description");
    if (theirs != mine) {
      json patch = json::diff(theirs, mine);
      // Keys added to the schema since that run, at an empty default (null, [], {}), do not
      // make it another run: a resume across a clothmpc update must keep working.
      json rest = json::array();
      for (const json& op : patch) {
        const bool empty_default = op["op"] == "add" && (op["value"].is_null() || (op["value"].is_array() && op["value"].empty()) ||
                                                         (op["value"].is_object() && op["value"].empty()));
        if (!empty_default) rest.push_back(op);
      }
      if (rest.empty()) return;
      patch = rest;
      throw InputError(file.string() + ": this folder holds a run of another config (first difference at " +
                       patch[0]["path"].get<std::string>() + "); choose another --out or remove the folder");
    }
    return;
  }
  fs::create_directories(out, ec);
  if (ec) throw RuntimeError(out.string() + ": cannot create folder: " + ec.message());
  WriteFileAtomically(file, resolved.dump(2) + "\n");
}

std::string RunPythonScript(const fs::path& script, const std::vector<std::string>& script_args) {
  std::string python = "python3";
  if (const char* env = std::getenv("CLOTHMPC_PYTHON"); env != nullptr && *env != '\0') {
    python = env;
  } else if (::access("/usr/bin/python3", X_OK) == 0) {
    python = "/usr/bin/python3";  // Debian's has python3-matplotlib; a pyenv one first on PATH often not
  }
  std::error_code ec;
  if (!fs::is_regular_file(script, ec)) return script.string() + " not found (set CLOTHMPC_PROJECT_DIR to the project)";
  std::vector<std::string> args = {python, script.string()};
  args.insert(args.end(), script_args.begin(), script_args.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::cout.flush();
  std::fflush(stdout);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (rc != 0) return "no Python interpreter " + python + " (" + std::strerror(rc) + "); set $CLOTHMPC_PYTHON";
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  if (WIFEXITED(status) && WEXITSTATUS(status) == 3) return python + " lacks numpy or matplotlib (install python3-matplotlib)";
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) return "no Python interpreter " + python + "; set $CLOTHMPC_PYTHON";
  return python + " " + script.string() + " exited with status " +
         (WIFEXITED(status) ? std::to_string(WEXITSTATUS(status)) : std::string("(signal)"));
}

}  // namespace clothmpc::app
