// What `clothmpc sweep` was asked to do (read from its command line by host/app).
#ifndef CLOTHMPC_SWEEP_OPTIONS_H_
#define CLOTHMPC_SWEEP_OPTIONS_H_

#include <filesystem>
#include <string>
#include <vector>

namespace clothmpc::sweep {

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

}  // namespace clothmpc::sweep

#endif  // CLOTHMPC_SWEEP_OPTIONS_H_
