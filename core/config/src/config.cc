#include "clothmpc/config/config.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/common/json_limits.h"

namespace clothmpc::config {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string DisplayPath(const fs::path& p) { return p.lexically_normal().string(); }

std::string ReadWholeFile(const fs::path& path, const std::string& referrer) {
  const std::string where = referrer.empty() ? "" : referrer + ": ";
  try {
    return ReadInputFile(path.lexically_normal(), kMaxJsonFileBytes, "a JSON file");
  } catch (const InputError& e) {
    throw InputError(where, e);
  }
}

json ParseJson(const std::string& text, const fs::path& path) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw InputError(DisplayPath(path) + ": empty file; expected a JSON object");
  }
  try {
    json value = ParseJsonBounded(text, DisplayPath(path));
    if (!value.is_object()) {
      throw InputError(DisplayPath(path) + ": top level is " + std::string(value.type_name()) +
                       "; expected a JSON object");
    }
    return value;
  } catch (const json::parse_error& e) {
    // nlohmann reports the byte offset; turn it into line:column for the reader.
    size_t line = 1, col = 1;
    const size_t end = std::min<size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    for (size_t i = 0; i < end; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    std::string what = e.what();
    // Drop nlohmann's "[json.exception.parse_error.101] parse error at line L, column C: ".
    const size_t colon = what.find(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
    throw InputError(DisplayPath(path) + ":" + std::to_string(line) + ":" + std::to_string(col) +
                     ": invalid JSON: " + what);
  } catch (const json::exception& e) {
    // A number beyond double range (1e999) is out_of_range, without a position.
    std::string what = e.what();
    const size_t at = what.find("] ");
    throw InputError(DisplayPath(path) + ": invalid JSON: " + (at == std::string::npos ? what : what.substr(at + 2)) +
                     "; expected finite numbers");
  }
}

void RecordOrigins(const json& value, const std::string& pointer, const std::string& file,
                   std::map<std::string, std::string>& origin) {
  // A value replaced at `pointer` hides whatever the base had below it.
  const std::string prefix = pointer + "/";
  for (auto it = origin.lower_bound(prefix); it != origin.end() &&
                                             it->first.compare(0, prefix.size(), prefix) == 0;) {
    it = origin.erase(it);
  }
  origin[pointer] = file;
  if (value.is_object()) {
    for (auto it = value.begin(); it != value.end(); ++it) {
      RecordOrigins(it.value(), pointer + "/" + EscapeToken(it.key()), file,
                    origin);
    }
  } else if (value.is_array()) {
    for (size_t i = 0; i < value.size(); ++i) {
      RecordOrigins(value[i], pointer + "/" + std::to_string(i), file, origin);
    }
  }
}

void MergeInto(json& base, const json& over, const std::string& pointer, const std::string& file,
               std::map<std::string, std::string>& origin) {
  for (auto it = over.begin(); it != over.end(); ++it) {
    const std::string child = pointer + "/" + EscapeToken(it.key());
    // A component entry that names a different plug-in replaces the base entry: the keys of
    // the old plug-in mean nothing to the new one.
    const bool switches_plugin = it.value().is_object() && base.contains(it.key()) &&
                                 base[it.key()].is_object() && it.value().contains("plugin") &&
                                 base[it.key()].contains("plugin") &&
                                 it.value()["plugin"] != base[it.key()]["plugin"];
    if (!switches_plugin && it.value().is_object() && base.contains(it.key()) &&
        base[it.key()].is_object()) {
      origin[child] = file;
      MergeInto(base[it.key()], it.value(), child, file, origin);
    } else {
      base[it.key()] = it.value();
      RecordOrigins(it.value(), child, file, origin);
    }
  }
}

Document LoadChain(const fs::path& path, std::vector<fs::path>& chain,
                   const std::string& referrer) {
  const std::string text = ReadWholeFile(path, referrer);
  json own = ParseJson(text, path);
  const std::string file = DisplayPath(path);
  Document doc;
  doc.path = path;
  if (own.contains("extends")) {
    const json& ext = own["extends"];
    if (!ext.is_string() || ext.get<std::string>().empty()) {
      throw InputError(file + ": /extends = " + ValueText(ext) +
                       "; expected the path of a base config (a string)");
    }
    const fs::path base_path = (path.parent_path() / ext.get<std::string>()).lexically_normal();
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(base_path, ec);
    for (const fs::path& seen : chain) {
      if (seen == canonical) {
        std::string cycle;
        for (const fs::path& p : chain) cycle += DisplayPath(p) + " -> ";
        throw InputError(file + ": /extends = " + ValueText(ext) + "; cyclic extends chain: " +
                         cycle + DisplayPath(base_path));
      }
    }
    chain.push_back(canonical);
    Document base = LoadChain(base_path, chain, file + ": /extends");
    chain.pop_back();
    own.erase("extends");
    doc.value = std::move(base.value);
    doc.origin = std::move(base.origin);
    doc.origin[""] = file;
    MergeInto(doc.value, own, "", file, doc.origin);
  } else {
    doc.value = std::move(own);
    RecordOrigins(doc.value, "", file, doc.origin);
  }
  return doc;
}

}  // namespace

json ReadJsonObjectFile(const fs::path& path) { return ParseJson(ReadWholeFile(path, ""), path); }

std::string Document::OriginOf(const std::string& pointer) const {
  std::string p = pointer;
  while (true) {
    auto it = origin.find(p);
    if (it != origin.end()) return it->second;
    if (p.empty()) return DisplayPath(path);
    p = p.substr(0, p.find_last_of('/'));
  }
}

fs::path Document::DirOf(const std::string& pointer) const {
  const std::string file = OriginOf(pointer);
  if (file == "--set") return fs::current_path();
  return fs::path(file).parent_path();  // "FILE:LINE" (a value a recording carries) has FILE's folder too
}

Document Load(const fs::path& path) {
  std::error_code ec;
  std::vector<fs::path> chain{fs::weakly_canonical(path, ec)};
  Document doc = LoadChain(path, chain, "");
  doc.path = path;
  return doc;
}

void ApplySet(Document& doc, const std::string& assignment, const std::string& origin) {
  const size_t eq = assignment.find('=');
  if (assignment.empty() || assignment[0] != '/' || eq == std::string::npos || eq == 1) {
    throw InputError("--set " + assignment +
                     ": expected /json/pointer=value, e.g. --set /controller/horizon_steps=20");
  }
  const std::string pointer = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  json value;
  try {
    value = ParseJsonBounded(text, "--set " + pointer);
  } catch (const json::exception&) {  // not JSON (a parse_error), or a number beyond range
    value = text;  // a bare word: take it as a string
    try {
      (void)value.dump();
    } catch (const json::type_error&) {
      // Files are checked by the parser; a bare word is not, and every config is written out.
      throw InputError("--set " + ValueText(value) + ": the value is not valid UTF-8; expected UTF-8 text");
    }
  }
  try {
    const json::json_pointer ptr(pointer);
    // Switching a component's plug-in starts its entry afresh (see MergeInto).
    if (ptr.back() == "plugin" && !ptr.parent_pointer().empty() &&
        doc.value.contains(ptr.parent_pointer()) && doc.value[ptr.parent_pointer()].is_object() &&
        doc.value[ptr.parent_pointer()].value("plugin", json()) != value) {
      doc.value[ptr.parent_pointer()] = json::object();
    }
    doc.value[ptr] = value;
  } catch (const json::exception& e) {
    throw InputError("--set " + assignment + ": cannot set " + pointer + " (" + e.what() + ")");
  }
  RecordOrigins(value, pointer, origin, doc.origin);
}

std::string EscapeToken(const std::string& key) {
  std::string out;
  for (char ch : key) {
    if (ch == '~') {
      out += "~0";
    } else if (ch == '/') {
      out += "~1";
    } else {
      out += ch;
    }
  }
  return out;
}

std::string ValueText(const json& value) {
  std::string s = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

std::string FormatIssue(const Document& doc, const std::string& pointer,
                        const std::string& value_text, const std::string& allowed) {
  const std::string where = doc.OriginOf(pointer) + ": " + (pointer.empty() ? "/" : pointer);
  if (value_text.empty()) return where + " is missing; " + allowed;
  return where + " = " + value_text + "; " + allowed;
}

}  // namespace clothmpc::config
