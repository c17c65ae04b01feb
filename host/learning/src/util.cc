#include "util.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"

namespace clothmpc::learning {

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

}  // namespace clothmpc::learning
