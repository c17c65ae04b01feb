// The data pack's closed_loop/index.csv: one row per real closed-loop run of the authors, with
// its settings (trajectory, Ts, Hp, W_V) and the pack's naive KPI1 (the pack's README).
#ifndef CLOTHMPC_SIM_VS_REAL_CLOSED_LOOP_INDEX_H_
#define CLOTHMPC_SIM_VS_REAL_CLOSED_LOOP_INDEX_H_

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace clothmpc::sim_vs_real {

struct ClosedLoopIndexRow {
  std::string session, experiment;
  int traj = 0, hp = 0;
  double ts_s = 0, w_v = 0;
  /// The pack's naive_KPI1_m (NaN when the index has no such column or the field is empty).
  double naive_kpi1_m = std::numeric_limits<double>::quiet_NaN();
  int line = 0;  ///< in index.csv
};

/// Reads index.csv by its header (session, experiment, traj, Ts_s, Hp, W_V; naive_KPI1_m if
/// present). @throws InputError "FILE:LINE: ..." for a missing column or a malformed row.
std::vector<ClosedLoopIndexRow> ReadClosedLoopIndex(const std::filesystem::path& file);

}  // namespace clothmpc::sim_vs_real

#endif  // CLOTHMPC_SIM_VS_REAL_CLOSED_LOOP_INDEX_H_
