#include "io.h"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace clothmpc::sweep {

std::string ReadText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Tail(const std::filesystem::path& file, size_t max_bytes, int max_lines) {
  std::string s = ReadText(file);
  if (s.size() > max_bytes) s = s.substr(s.size() - max_bytes);
  size_t pos = s.size();
  for (int n = 0; n <= max_lines && pos != std::string::npos && pos > 0; ++n) pos = s.rfind('\n', pos - 1);
  if (pos != std::string::npos && pos > 0) s = s.substr(pos + 1);
  return s;
}

std::string Duration(double s) {
  char buf[32];
  const long t = static_cast<long>(s + 0.5);
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  }
  return buf;
}

}  // namespace clothmpc::sweep
