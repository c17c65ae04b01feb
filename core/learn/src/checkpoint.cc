#include "checkpoint.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"

namespace clothmpc::learn::checkpoint {

namespace fs = std::filesystem;

namespace {

std::string Name(int epoch, const char* what) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "epoch_%04d_%s.csv", epoch, what);
  return buf;
}

// %.17g round-trips every double exactly: a resumed run continues from the same numbers.
std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

NumericTable ReadTable(const fs::path& file, size_t cols) {
  CsvOptions o;
  o.has_header = true;
  o.expected_cols = cols;
  o.allow_nan = true;
  return ReadNumericCsv(file, o);
}

}  // namespace

fs::path SamplesFile(const fs::path& dir, int epoch) { return dir / Name(epoch, "samples"); }
fs::path DistributionFile(const fs::path& dir, int epoch) { return dir / Name(epoch, "distribution"); }

void WriteSamples(const fs::path& dir, int epoch, const Eigen::MatrixXd& samples,
                  const Eigen::VectorXd& rewards) {
  std::ostringstream out;
  out << "sample,reward";
  for (Eigen::Index j = 0; j < samples.cols(); ++j) out << ",theta_" << j;
  out << "\n";
  for (Eigen::Index i = 0; i < samples.rows(); ++i) {
    out << i << "," << Num(rewards[i]);
    for (Eigen::Index j = 0; j < samples.cols(); ++j) out << "," << Num(samples(i, j));
    out << "\n";
  }
  WriteFileAtomically(SamplesFile(dir, epoch), out.str());
}

void WriteDistribution(const fs::path& dir, int epoch, const Eigen::VectorXd& mean,
                       const Eigen::MatrixXd& cov) {
  std::ostringstream out;
  out << "row,mean";
  for (Eigen::Index j = 0; j < cov.cols(); ++j) out << ",cov_" << j;
  out << "\n";
  for (Eigen::Index i = 0; i < mean.size(); ++i) {
    out << i << "," << Num(mean[i]);
    for (Eigen::Index j = 0; j < cov.cols(); ++j) out << "," << Num(cov(i, j));
    out << "\n";
  }
  WriteFileAtomically(DistributionFile(dir, epoch), out.str());
}

void WriteSummary(const fs::path& dir, const std::vector<RepsEpoch>& epochs) {
  std::ostringstream out;
  out << "epoch,repeats,eta,best_reward,mean_reward,mean_theta_reward,rollouts,elapsed_s\n";
  for (const RepsEpoch& e : epochs) {
    out << e.epoch << "," << e.repeats << "," << Num(e.eta) << "," << Num(e.best_reward) << ","
        << Num(e.mean_reward) << "," << Num(e.mean_theta_reward) << "," << e.rollouts << ","
        << Num(e.elapsed_s) << "\n";
  }
  WriteFileAtomically(dir / "epochs.csv", out.str());
}

void ReadSamples(const fs::path& dir, int epoch, int dim, Eigen::MatrixXd* samples,
                 Eigen::VectorXd* rewards) {
  const fs::path file = SamplesFile(dir, epoch);
  const NumericTable t = ReadTable(file, static_cast<size_t>(dim) + 2);
  samples->resize(static_cast<Eigen::Index>(t.rows.size()), dim);
  rewards->resize(static_cast<Eigen::Index>(t.rows.size()));
  for (size_t i = 0; i < t.rows.size(); ++i) {
    (*rewards)[static_cast<Eigen::Index>(i)] = t.rows[i][1];
    for (int j = 0; j < dim; ++j) (*samples)(static_cast<Eigen::Index>(i), j) = t.rows[i][2 + j];
  }
  if (t.rows.empty()) throw InputError(file.string() + ": no samples");
}

void ReadDistribution(const fs::path& dir, int epoch, int dim, Eigen::VectorXd* mean,
                      Eigen::MatrixXd* cov) {
  const fs::path file = DistributionFile(dir, epoch);
  const NumericTable t = ReadTable(file, static_cast<size_t>(dim) + 2);
  if (t.rows.size() != static_cast<size_t>(dim)) {
    throw InputError(file.string() + ": " + std::to_string(t.rows.size()) + " rows, expected " +
                     std::to_string(dim) + " (one per parameter)");
  }
  mean->resize(dim);
  cov->resize(dim, dim);
  for (int i = 0; i < dim; ++i) {
    (*mean)[i] = t.rows[i][1];
    for (int j = 0; j < dim; ++j) (*cov)(i, j) = t.rows[i][2 + j];
  }
}

std::vector<RepsEpoch> ReadSummary(const fs::path& dir, int last_epoch) {
  std::vector<RepsEpoch> out;
  const fs::path file = dir / "epochs.csv";
  if (!fs::exists(file)) return out;
  for (const auto& r : ReadTable(file, 8).rows) {
    RepsEpoch e;
    e.epoch = static_cast<int>(r[0]);
    if (e.epoch < 1 || e.epoch > last_epoch) continue;
    e.repeats = static_cast<int>(r[1]);
    e.eta = r[2];
    e.best_reward = r[3];
    e.mean_reward = r[4];
    e.mean_theta_reward = r[5];
    e.rollouts = static_cast<long>(r[6]);
    e.elapsed_s = r[7];
    out.push_back(e);
  }
  return out;
}

int LastCompleteEpoch(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  int e = 0;
  while (fs::exists(DistributionFile(dir, e + 1), ec) && fs::exists(SamplesFile(dir, e + 1), ec)) ++e;
  return e;
}

}  // namespace clothmpc::learn::checkpoint
