// Model identification from real recordings (`clothmpc learn model`, docs/method.md §4.2,
// docs/learning.md): open-loop rollouts of a model plug-in on the recordings (runner::Replay, the
// authors' sim_ol_theta_realcloth), the row-weighted reward, REPS (core/learn, §4.1) or an NLopt
// learner; and the whole LUT with its report against the authors'.
#ifndef CLOTHMPC_LEARNING_MODEL_H_
#define CLOTHMPC_LEARNING_MODEL_H_

#include <filesystem>
#include <string>
#include <vector>

namespace clothmpc::learning {

/// One learning run of the learning config `config` (configs/learn/*.json) with the --set
/// overrides `sets` into `out_flag` (else /output_dir, else runs/learn_<config name>): REPS
/// (`threads` samples rolled out at once) or NLopt, resumable; per_recording: the authors'
/// procedure (one run per recording, then the REPS-weighted mean of the learned θ).
/// @throws InputError for a bad config or recording (nothing written); RuntimeError.
void LearnModel(const std::filesystem::path& config, const std::vector<std::string>& sets, const std::string& out_flag,
                int threads, bool quiet, bool per_recording);

/// The whole LUT (configs/learn/linear_com_n{4,7}_ts{10,15,20,25}.json) into `out_flag` (default
/// runs/learn_lut), then ThetaMdl_LUT.csv and report.{md,csv}; report_only: the report of the
/// rows finished so far. Returns the exit status.
int LearnModelLut(const std::vector<std::string>& sets, const std::string& out_flag, int threads, bool quiet,
                  bool report_only);

}  // namespace clothmpc::learning

#endif  // CLOTHMPC_LEARNING_MODEL_H_
