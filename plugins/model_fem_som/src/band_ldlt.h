// A dense-band LDLᵀ factorisation for the FEM projection's J M⁻¹ Jᵀ (symmetric, banded once
// the constraints are ordered along the mesh). For these matrices (bandwidth ~6n, 3n² rows)
// it does a fifth of the work of Eigen's simplicial LDLT, which treats the band as general
// sparse. No pivoting: D may hold negative or tiny entries, as SimplicialLDLT allows.
#ifndef CLOTHMPC_MODEL_FEM_SOM_BAND_LDLT_H_
#define CLOTHMPC_MODEL_FEM_SOM_BAND_LDLT_H_

#include <algorithm>
#include <vector>

#include <Eigen/Core>

namespace clothmpc::fem_som {

class BandLdlt {
 public:
  /// An m x m symmetric matrix whose entries (i, j) vanish for |i - j| > bandwidth.
  void Resize(int m, int bandwidth) {
    m_ = m;
    b_ = bandwidth;
    band_.assign(static_cast<size_t>(m) * (b_ + 1), 0.0);
    d_.assign(m, 0.0);
    w_.assign(b_ + 1, 0.0);
  }
  int size() const { return m_; }
  int bandwidth() const { return b_; }

  /// Storage index of entry (i, j), j <= i <= j + bandwidth (the lower band, row-wise).
  int Index(int i, int j) const { return i * (b_ + 1) + (j - i + b_); }
  double* values() { return band_.data(); }
  size_t num_values() const { return band_.size(); }

  /// Factorises the matrix held in values() in place. Returns false on a zero pivot.
  bool Factorise() {
    for (int i = 0; i < m_; ++i) {
      double* Li = &band_[static_cast<size_t>(i) * (b_ + 1)];  // Li[j - i + b] = L(i, j)
      const int lo = std::max(0, i - b_);
      for (int j = lo; j < i; ++j) {
        const double* Lj = &band_[static_cast<size_t>(j) * (b_ + 1)];
        const int k0 = std::max(lo, j - b_);
        // L(i, j) = (A(i, j) - Σ_k L(i, k) D(k) L(j, k)) / D(j); w(k) = L(i, k) D(k).
        double s = Li[j - i + b_];
        if (j > k0) s -= Dot(&w_[k0 - lo], &Lj[k0 - j + b_], j - k0);
        const double lij = s / d_[j];
        Li[j - i + b_] = lij;
        w_[j - lo] = lij * d_[j];
      }
      double dii = Li[b_];
      if (i > lo) dii -= Dot(&w_[0], &Li[lo - i + b_], i - lo);
      if (dii == 0.0) return false;
      d_[i] = dii;
    }
    return true;
  }

  /// Solves (L D Lᵀ) x = rhs in place.
  void Solve(Eigen::VectorXd& x) const {
    for (int i = 0; i < m_; ++i) {
      const double* Li = &band_[static_cast<size_t>(i) * (b_ + 1)];
      double s = x[i];
      for (int k = std::max(0, i - b_); k < i; ++k) s -= Li[k - i + b_] * x[k];
      x[i] = s;
    }
    for (int i = 0; i < m_; ++i) x[i] /= d_[i];
    for (int i = m_ - 1; i >= 0; --i) {
      const double xi = x[i];
      const double* Li = &band_[static_cast<size_t>(i) * (b_ + 1)];
      for (int k = std::max(0, i - b_); k < i; ++k) x[k] -= Li[k - i + b_] * xi;
    }
  }

 private:
  // Eigen's packet math vectorises the reduction (a plain loop would need -ffast-math).
  static double Dot(const double* a, const double* b, int length) {
    return Eigen::Map<const Eigen::VectorXd>(a, length).dot(Eigen::Map<const Eigen::VectorXd>(b, length));
  }

  int m_ = 0, b_ = 0;
  std::vector<double> band_, d_, w_;
};

}  // namespace clothmpc::fem_som

#endif  // CLOTHMPC_MODEL_FEM_SOM_BAND_LDLT_H_
