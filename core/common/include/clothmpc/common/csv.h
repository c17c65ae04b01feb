#ifndef CLOTHMPC_COMMON_CSV_H_
#define CLOTHMPC_COMMON_CSV_H_

#include <filesystem>
#include <string>
#include <vector>

namespace clothmpc {

/// A numeric table read from CSV. `header` is empty when the file has none.
struct NumericTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  size_t num_cols() const { return rows.empty() ? header.size() : rows.front().size(); }
};

struct CsvOptions {
  bool has_header = false;
  /// Expected columns per row; 0 = take it from the first row. Every row must match.
  size_t expected_cols = 0;
  /// Accept "nan" fields (the data pack writes missing depth as nan).
  bool allow_nan = false;
};

/// Reads a comma-separated numeric table (CRLF tolerated).
/// @throws InputError "FILE:LINE: ..." for a missing file, a non-numeric field, a row of the
///         wrong width, or a non-finite value where none is allowed.
NumericTable ReadNumericCsv(const std::filesystem::path& path, const CsvOptions& options = {});

}  // namespace clothmpc

#endif  // CLOTHMPC_COMMON_CSV_H_
