// Fuzz target: the clothmpc-trajectory/1 loader (core/reference), including "decimate" of
// another file (fuzz.json: itself; traj.json: a fixed valid one) and the authors' CSV pairs
// (a second section after "\n#--\n" is the right-hand file).
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "clothmpc/reference/trajectory.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace clothmpc;
  const auto parts = fuzz::Sections(std::string_view(reinterpret_cast<const char*>(data), size));
  static const auto valid = fuzz::WriteInput("traj.json",
      R"({"format": "clothmpc-trajectory/1", "start": {"left_m": [0, 0, 0], "right_m": [0.3, 0, 0]}, "segments": [{"hold": 3}]})");
  return fuzz::Expect([&] {
    reference::Trajectory t;
    if (parts.size() >= 2) {
      t = reference::LoadCsvPair(fuzz::WriteInput("l.csv", parts[0]), fuzz::WriteInput("r.csv", parts[1]));
    } else {
      t = reference::LoadTrajectoryFile(fuzz::WriteInput("fuzz.json", parts[0]));
    }
    if (t.rows.empty()) std::abort();  // a loaded trajectory has its start row
    for (const auto& r : t.rows) {
      if (!r.allFinite()) std::abort();  // rows are finite positions
    }
  });
}
