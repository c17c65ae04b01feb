#include "clothmpc/diagnose/stats.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace clothmpc::diagnose {
namespace {

Eigen::VectorXd Ranks(const Eigen::VectorXd& v) {
  const Eigen::Index n = v.size();
  std::vector<Eigen::Index> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return v[a] < v[b]; });
  Eigen::VectorXd r(n);
  for (Eigen::Index i = 0; i < n;) {
    Eigen::Index j = i;
    while (j + 1 < n && v[order[static_cast<size_t>(j + 1)]] == v[order[static_cast<size_t>(i)]]) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (Eigen::Index k = i; k <= j; ++k) r[order[static_cast<size_t>(k)]] = mean_rank;
    i = j + 1;
  }
  return r;
}

}  // namespace

double WilcoxonSignedRankP(const std::vector<double>& before, const std::vector<double>& after) {
  std::vector<double> d;
  for (size_t i = 0; i < before.size() && i < after.size(); ++i) {
    const double x = before[i] - after[i];
    if (x != 0 && std::isfinite(x)) d.push_back(x);
  }
  if (d.empty()) return 1.0;
  const Eigen::Index n = static_cast<Eigen::Index>(d.size());
  Eigen::VectorXd a(n);
  for (Eigen::Index i = 0; i < n; ++i) a[i] = std::abs(d[static_cast<size_t>(i)]);
  const Eigen::VectorXd r = Ranks(a);
  // Doubled ranks are integers (mean ranks of ties are multiples of 1/2).
  std::vector<long> r2(static_cast<size_t>(n));
  long w_plus = 0, total = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    r2[static_cast<size_t>(i)] = std::lround(2 * r[i]);
    total += r2[static_cast<size_t>(i)];
    if (d[static_cast<size_t>(i)] > 0) w_plus += r2[static_cast<size_t>(i)];
  }
  // Null: each rank's sign is + with probability 1/2; count patterns with W+ >= observed.
  std::vector<double> ways(static_cast<size_t>(total + 1), 0.0);
  ways[0] = 1;
  for (long v : r2) {
    for (long s = total; s >= v; --s) ways[static_cast<size_t>(s)] += ways[static_cast<size_t>(s - v)];
  }
  double tail = 0;
  for (long s = w_plus; s <= total; ++s) tail += ways[static_cast<size_t>(s)];
  return tail / std::pow(2.0, static_cast<double>(n));
}

double Correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size() || a.size() < 2) return 0;
  const Eigen::VectorXd x = a.array() - a.mean(), y = b.array() - b.mean();
  const double den = x.norm() * y.norm();
  return den > 0 ? x.dot(y) / den : 0.0;
}

double SpearmanCorrelation(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return Correlation(Ranks(a), Ranks(b));
}

Eigen::VectorXd CrossCorrelation(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y, int max_lag) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(2 * max_lag + 1);
  const Eigen::Index T = std::min(x.cols(), y.cols());
  for (int tau = -max_lag; tau <= max_lag; ++tau) {
    double s = 0, nx = 0, ny = 0;
    for (Eigen::Index t = std::max<Eigen::Index>(0, tau); t < T && t - tau < T; ++t) {
      s += x.col(t).dot(y.col(t - tau));
      nx += x.col(t).squaredNorm();
      ny += y.col(t - tau).squaredNorm();
    }
    c[tau + max_lag] = nx > 0 && ny > 0 ? s / std::sqrt(nx * ny) : 0.0;
  }
  return c;
}

double PeakLag(const Eigen::VectorXd& c, int max_lag) {
  Eigen::Index k = 0;
  c.maxCoeff(&k);
  double shift = 0;
  if (k > 0 && k + 1 < c.size()) {
    const double den = c[k - 1] - 2 * c[k] + c[k + 1];
    if (den < 0) shift = 0.5 * (c[k - 1] - c[k + 1]) / den;
  }
  return static_cast<double>(k - max_lag) + shift;
}

Eigen::VectorXd PowerSpectrum(const Eigen::MatrixXd& x, double dt, const Eigen::VectorXd& f) {
  const Eigen::Index T = x.cols();
  Eigen::VectorXd p = Eigen::VectorXd::Zero(f.size());
  if (T < 4) return p;
  Eigen::VectorXd w(T);
  for (Eigen::Index t = 0; t < T; ++t) w[t] = 0.5 * (1 - std::cos(2 * M_PI * static_cast<double>(t) / static_cast<double>(T - 1)));
  for (Eigen::Index ch = 0; ch < x.rows(); ++ch) {
    const Eigen::VectorXd s = (x.row(ch).transpose().array() - x.row(ch).mean()).matrix().cwiseProduct(w);
    for (Eigen::Index k = 0; k < f.size(); ++k) {
      double re = 0, im = 0;
      for (Eigen::Index t = 0; t < T; ++t) {
        const double ph = 2 * M_PI * f[k] * dt * static_cast<double>(t);
        re += s[t] * std::cos(ph);
        im -= s[t] * std::sin(ph);
      }
      p[k] += re * re + im * im;
    }
  }
  return p;
}

SpectralPeak Peak(const Eigen::VectorXd& power, const Eigen::VectorXd& f) {
  SpectralPeak out;
  if (power.size() < 3) return out;
  Eigen::Index k = 0;
  out.power = power.maxCoeff(&k);
  out.frequency_hz = f[k];
  if (out.power <= 0) return out;
  // Half-power points by linear interpolation on each side.
  const double half = out.power / 2;
  double lo = f[0], hi = f[f.size() - 1];
  for (Eigen::Index i = k; i > 0; --i) {
    if (power[i - 1] < half) {
      lo = f[i - 1] + (half - power[i - 1]) / (power[i] - power[i - 1]) * (f[i] - f[i - 1]);
      break;
    }
  }
  for (Eigen::Index i = k; i + 1 < power.size(); ++i) {
    if (power[i + 1] < half) {
      hi = f[i] + (power[i] - half) / (power[i] - power[i + 1]) * (f[i + 1] - f[i]);
      break;
    }
  }
  out.damping_ratio = out.frequency_hz > 0 ? (hi - lo) / (2 * out.frequency_hz) : 0.0;
  return out;
}

}  // namespace clothmpc::diagnose
