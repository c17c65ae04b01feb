#include "clothmpc/common/error.h"

#include <cstdio>

namespace clothmpc {
namespace {

std::string Join(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += (s.empty() ? "" : "\n") + l;
  return s;
}

std::vector<std::string> OneLineEach(const std::vector<std::string>& issues) {
  std::vector<std::string> out;
  out.reserve(issues.size());
  for (const std::string& i : issues) out.push_back(OneLine(i));
  return out;
}

std::vector<std::string> Prefixed(std::string_view prefix, const std::vector<std::string>& lines) {
  std::vector<std::string> out;
  out.reserve(lines.size());
  for (const std::string& l : lines) out.push_back(OneLine(prefix) + l);
  return out;
}

}  // namespace

std::string OneLine(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c != 0x7f) {
      out += ch;
    } else if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\r') {
      out += "\\r";
    } else if (ch == '\t') {
      out += "\\t";
    } else {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

InputError::InputError(const std::vector<std::string>& issues)
    : std::runtime_error(Join(OneLineEach(issues))), issues_(OneLineEach(issues)) {}

InputError::InputError(std::string_view prefix, const InputError& cause)
    : std::runtime_error(Join(Prefixed(prefix, cause.issues()))), issues_(Prefixed(prefix, cause.issues())) {}

}  // namespace clothmpc
