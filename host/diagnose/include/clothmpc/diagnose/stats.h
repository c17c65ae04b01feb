// The small statistics the discrepancy workflow needs: the paired Wilcoxon signed-rank test
// over held-out blocks, correlations, a cross-correlation lag and a spectral peak.
#ifndef CLOTHMPC_DIAGNOSE_STATS_H_
#define CLOTHMPC_DIAGNOSE_STATS_H_

#include <vector>

#include <Eigen/Core>

namespace clothmpc::diagnose {

/// One-sided exact p-value of the Wilcoxon signed-rank test that the paired differences
/// d_i = before_i - after_i are shifted above 0 (zeros dropped, ties given mean ranks; the
/// null distribution of W+ by enumeration over the 2^n sign patterns of the actual ranks,
/// n <= 60). Returns 1 when no difference is non-zero.
double WilcoxonSignedRankP(const std::vector<double>& before, const std::vector<double>& after);

/// Pearson correlation of two equally long vectors (0 when either is constant).
double Correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

/// Spearman rank correlation (mean ranks for ties).
double SpearmanCorrelation(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

/// Normalised cross-correlation c(τ) = Σ_t <x(t), y(t - τ)> / (|x| |y|) of two signals
/// (rows = channels, columns = time) for τ = -max_lag..max_lag steps.
Eigen::VectorXd CrossCorrelation(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y, int max_lag);

/// Position of the maximum of `c` (index 0 = -max_lag) refined by a parabola through its
/// neighbours, in steps relative to lag 0.
double PeakLag(const Eigen::VectorXd& c, int max_lag);

struct SpectralPeak {
  double frequency_hz = 0;
  double damping_ratio = 0;  ///< half-power bandwidth / (2 f): ζ of a lightly damped mode
  double power = 0;
};

/// Power spectrum |DFT|² (Hann window, mean removed) of the channels of x (rows) summed, at
/// `frequencies_hz`, sample step dt.
Eigen::VectorXd PowerSpectrum(const Eigen::MatrixXd& x, double dt, const Eigen::VectorXd& frequencies_hz);

/// The largest peak of a spectrum on a uniform frequency grid, with its half-power width.
SpectralPeak Peak(const Eigen::VectorXd& power, const Eigen::VectorXd& frequencies_hz);

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_STATS_H_
