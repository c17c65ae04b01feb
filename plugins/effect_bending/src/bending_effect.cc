// effect/bending: discrete bending stiffness for small deflections (the second-difference
// curvature energy of finite-difference plates and of Baraff & Witkin-type cloth, linearised):
//   E = ½ k_b |D (x − x_rest)|²,   F = −∂E/∂x = −k_b Dᵀ D (x − x_rest),
// D stacking the second differences x_{c−1} − 2 x_c + x_{c+1} along every row and
// x_{r−1} − 2 x_r + x_{r+1} along every column, per coordinate. The rest shape is the reset
// state. D annihilates fields affine in (r, c), so a flat rest shape moved rigidly (or
// stretched uniformly) feels nothing; large rotations of a curved rest shape are not exact.
#include <vector>

#include "clothmpc/effects/effect_base.h"

namespace clothmpc::effects {
namespace {

// The entry's options; the Param() ones are the learnable parameters, in this order.
sdk::OptionTable Options() {
  return EffectOptions("effect/bending",
                       "Discrete bending for small deflections: F = -k_b D^T D (x - x_rest), D "
                       "the second differences along rows and columns, the rest shape from reset. "
                       "Default: no stiffness.")
      .Number("bending_stiffness_n_per_m", 0.0, "N/m",
              "k_b, force per metre of second difference")
      .Min(0).Max(1000000.0).Param();
}

class Bending final : public KitEffect<Options, CLOTHMPC_EFFECT_FORCE> {
 public:
  using KitEffect::KitEffect;

  void Reset(const clothmpc_cloth_view& initial) override {
    const int n = initial.n_rows * initial.n_cols;
    rest_.assign(initial.state, initial.state + 3 * n);
  }

  void Force(const clothmpc_cloth_view& cloth, double* force_N) override {
    const int rows = cloth.n_rows, cols = cloth.n_cols, n = rows * cols;
    if (rest_.size() != static_cast<size_t>(3 * n)) {
      throw sdk::Error(name() + ": force before reset (the rest shape is the initial state)");
    }
    const double k = param(0);
    if (k == 0.0) return;
    // F = -k Dᵀ (D d): each second difference s spreads back as (1, -2, 1) s.
    auto stencil = [&](const double* d, double* f, int a, int b, int c) {
      const double s = d[a] - 2 * d[b] + d[c];
      f[a] -= k * s;
      f[b] += 2 * k * s;
      f[c] -= k * s;
    };
    d_.resize(static_cast<size_t>(n));
    for (int axis = 0; axis < 3; ++axis) {
      for (int i = 0; i < n; ++i) d_[i] = cloth.state[axis * n + i] - rest_[axis * n + i];
      double* f = force_N + axis * n;
      for (int r = 0; r < rows; ++r) {  // along each row: neighbours 1 apart
        for (int c = 1; c + 1 < cols; ++c) {
          const int k = r * cols + c;
          stencil(d_.data(), f, k - 1, k, k + 1);
        }
      }
      for (int c = 0; c < cols; ++c) {  // along each column: neighbours n_cols apart
        for (int r = 1; r + 1 < rows; ++r) {
          const int k = r * cols + c;
          stencil(d_.data(), f, k - cols, k, k + cols);
        }
      }
    }
  }

 private:
  std::vector<double> rest_, d_;
};

}  // namespace
}  // namespace clothmpc::effects

CLOTHMPC_EXPORT_KIT_EFFECT(clothmpc::effects::Bending, "0.1.0",
    "discrete bending springs on the second differences along rows and columns")
