#include "learn_util.h"

#include <cstdio>
#include <cstdlib>
#include <string>

#include "clothmpc/common/error.h"

namespace clothmpc::app {

int JobsArg(const ParsedArgs& args) {
  if (!args.Has("-j")) return 1;
  const std::string v = args.Get("-j");
  char* end = nullptr;
  const long j = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || j < 1 || j > 256) throw InputError("-j " + v + ": expected an integer in [1, 256]");
  return static_cast<int>(j);
}

std::string Num(double v, const char* fmt) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

}  // namespace clothmpc::app
