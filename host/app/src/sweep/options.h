// The command line of `clothmpc sweep` and its --help.
#ifndef CLOTHMPC_APP_SWEEP_OPTIONS_H_
#define CLOTHMPC_APP_SWEEP_OPTIONS_H_

#include <filesystem>
#include <string>
#include <vector>

#include "../command_line.h"

namespace clothmpc::app::sweep {

enum class Backend { kLocal, kSlurm };

struct Options {
  std::filesystem::path matrix;
  std::filesystem::path out;
  int jobs = 0;             // the number of cores unless -j is given
  bool jobs_given = false;  // the slurm backend throttles its array only with an explicit -j
  bool resume = false;
  bool dry_run = false;
  double time_limit_s = 0;  // 0: none
  Backend backend = Backend::kLocal;
  std::vector<std::string> sbatch_args;
  bool wait = false;
  bool collect = false;
  bool plot = false;  // --plot: `clothmpc plot DIR` after the sweep (or the collect)
  // The internal entry of one Slurm array task: `clothmpc sweep --task DIR INDEX`.
  bool task = false;
  std::filesystem::path task_dir;
  int task_index = -1;
};

/// Reads the parsed command line of `clothmpc sweep` (SweepSpec in commands.h) and checks
/// its values and combinations.
/// @throws InputError naming the option, its value and what is allowed.
Options ReadOptions(const ParsedArgs& args);

}  // namespace clothmpc::app::sweep

#endif  // CLOTHMPC_APP_SWEEP_OPTIONS_H_
