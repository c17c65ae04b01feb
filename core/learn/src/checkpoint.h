// The per-epoch files of a REPS run (docs/learning.md): each written atomically, the
// distribution file last, so that a folder always holds complete epochs only.
//   epoch_NNNN_samples.csv       sample, reward, theta_0..theta_{d-1}   (M rows, saturated rewards)
//   epoch_NNNN_distribution.csv  row, mean, cov_0..cov_{d-1}            (d rows: μ, Σ after the update;
//                                epoch 0 = the initial distribution)
//   epochs.csv                   one summary row per epoch (RepsEpoch)
#ifndef CLOTHMPC_LEARN_CHECKPOINT_H_
#define CLOTHMPC_LEARN_CHECKPOINT_H_

#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "clothmpc/learn/reps.h"

namespace clothmpc::learn::checkpoint {

std::filesystem::path SamplesFile(const std::filesystem::path& dir, int epoch);
std::filesystem::path DistributionFile(const std::filesystem::path& dir, int epoch);

void WriteSamples(const std::filesystem::path& dir, int epoch, const Eigen::MatrixXd& samples,
                  const Eigen::VectorXd& rewards);
void WriteDistribution(const std::filesystem::path& dir, int epoch, const Eigen::VectorXd& mean,
                       const Eigen::MatrixXd& cov);
void WriteSummary(const std::filesystem::path& dir, const std::vector<RepsEpoch>& epochs);

/// @throws InputError "FILE:LINE: ..." for a malformed file or a dimension other than `dim`.
void ReadSamples(const std::filesystem::path& dir, int epoch, int dim, Eigen::MatrixXd* samples,
                 Eigen::VectorXd* rewards);
void ReadDistribution(const std::filesystem::path& dir, int epoch, int dim, Eigen::VectorXd* mean,
                      Eigen::MatrixXd* cov);
std::vector<RepsEpoch> ReadSummary(const std::filesystem::path& dir, int last_epoch);

/// The last epoch e ≥ 1 whose distribution file exists, with every epoch 1..e complete; 0 = none.
int LastCompleteEpoch(const std::filesystem::path& dir);

}  // namespace clothmpc::learn::checkpoint

#endif  // CLOTHMPC_LEARN_CHECKPOINT_H_
