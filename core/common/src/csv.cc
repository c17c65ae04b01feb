#include "clothmpc/common/csv.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"

namespace clothmpc {
namespace {

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// A field as an error message shows it: at most 40 bytes, control bytes as '?' (binary garbage
// must not break the one-line message or the terminal).
std::string Shown(const std::string& f) {
  std::string s = f.substr(0, 40);
  for (char& c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  return s;
}

}  // namespace

NumericTable ReadNumericCsv(const std::filesystem::path& path, const CsvOptions& options) {
  CheckInputFile(path, kMaxTableFileBytes, "a CSV file");
  std::ifstream in(path);
  if (!in) {
    throw InputError(path.string() + ": cannot open (" + std::strerror(errno) + ")");
  }
  NumericTable table;
  std::string line;
  size_t line_no = 0;
  size_t width = options.expected_cols;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string trimmed = Trim(line);
    if (trimmed.empty()) continue;
    const std::vector<std::string> fields = SplitFields(trimmed);
    if (options.has_header && table.header.empty() && table.rows.empty()) {
      for (const std::string& f : fields) table.header.push_back(Trim(f));
      if (width == 0) width = fields.size();
      continue;
    }
    if (width == 0) width = fields.size();
    if (fields.size() != width) {
      throw InputError(path.string() + ":" + std::to_string(line_no) + ": " +
                       std::to_string(fields.size()) + " columns, expected " +
                       std::to_string(width));
    }
    std::vector<double> row;
    row.reserve(fields.size());
    for (size_t c = 0; c < fields.size(); ++c) {
      const std::string f = Trim(fields[c]);
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(f.c_str(), &end);
      if (f.empty() || end == f.c_str() || *end != '\0') {
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": column " +
                         std::to_string(c + 1) + " = \"" + Shown(f) +
                         "\"; expected a number");
      }
      if (!std::isfinite(v) && !(options.allow_nan && std::isnan(v))) {
        throw InputError(path.string() + ":" + std::to_string(line_no) + ": column " +
                         std::to_string(c + 1) + " = " + Shown(f) +
                         "; expected a finite number");
      }
      row.push_back(v);
    }
    table.rows.push_back(std::move(row));
  }
  if (in.bad()) throw InputError(path.string() + ": read error");
  if (table.rows.empty()) throw InputError(path.string() + ": no data rows");
  return table;
}

}  // namespace clothmpc
