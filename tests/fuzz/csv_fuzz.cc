// Fuzz target: the numeric CSV reader (core/common/csv.cc) that every table loader uses (LUT,
// recordings, trajectories' CSV pairs, checkpoints). The first byte picks the options.
#include <cstddef>
#include <cstdint>

#include "clothmpc/common/csv.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace clothmpc;
  if (size == 0) return 0;
  CsvOptions o;
  o.has_header = (data[0] & 1) != 0;
  o.allow_nan = (data[0] & 2) != 0;
  o.expected_cols = (data[0] >> 2) % 10;
  const auto file = fuzz::WriteInput("fuzz.csv", std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1));
  return fuzz::Expect([&] {
    const NumericTable t = ReadNumericCsv(file, o);
    for (const auto& row : t.rows) {
      if (row.size() != t.num_cols()) std::abort();  // every row as wide as the first
    }
  });
}
