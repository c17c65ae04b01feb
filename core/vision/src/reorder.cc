// Reorder and NaN fill of update_som (docs/method.md §2.5).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/vision/vision.h"

namespace clothmpc::vision {
namespace {

bool Finite(const Eigen::Vector3d& p) { return p.allFinite(); }

// Sign of the covariance between an index and one coordinate over the finite nodes of an
// F x S matrix stored column-major in `m` (node (i, j) at i + j F). along_fast selects i or j.
double IndexCovariance(const Eigen::Matrix3Xd& m, int F, int S, bool along_fast, int coord) {
  double n = 0, si = 0, sx = 0, sxi = 0;
  for (int j = 0; j < S; ++j) {
    for (int i = 0; i < F; ++i) {
      const Eigen::Vector3d p = m.col(i + j * F);
      if (!Finite(p)) continue;
      const double idx = along_fast ? i : j;
      n += 1;
      si += idx;
      sx += p[coord];
      sxi += idx * p[coord];
    }
  }
  return n > 0 ? sxi - si * sx / n : 0.0;
}

}  // namespace

Reordered Reorder(const Eigen::Matrix3Xd& raw_C, int n_fast, int n_slow) {
  if (n_fast < 2 || n_slow < 2) {
    throw InputError("vision mesh " + std::to_string(n_fast) + "x" + std::to_string(n_slow) +
                     " is too small; expected at least 2x2 nodes");
  }
  if (raw_C.cols() != static_cast<Eigen::Index>(n_fast) * n_slow) {
    throw InputError("vision mesh has " + std::to_string(raw_C.cols()) + " nodes, expected " +
                     std::to_string(n_fast) + "x" + std::to_string(n_slow));
  }
  int finite = 0;
  double x_min = HUGE_VAL, x_max = -HUGE_VAL;
  for (Eigen::Index k = 0; k < raw_C.cols(); ++k) {
    if (!Finite(raw_C.col(k))) continue;
    ++finite;
    x_min = std::min(x_min, raw_C(0, k));
    x_max = std::max(x_max, raw_C(0, k));
  }
  if (finite < 2) {
    throw InputError("vision mesh has " + std::to_string(finite) +
                     " finite nodes; cannot orient it");
  }
  double c_min = HUGE_VAL, c_max = -HUGE_VAL;
  for (int i = 0; i < n_fast; ++i) {
    if (!Finite(raw_C.col(i))) continue;
    c_min = std::min(c_min, raw_C(0, i));
    c_max = std::max(c_max, raw_C(0, i));
  }
  const double column0_span = c_max >= c_min ? c_max - c_min : 0.0;

  Reordered out;
  int F = n_fast, S = n_slow;
  Eigen::Matrix3Xd m = raw_C;
  // 1. Column 0 must run along x (the fast index is the column c).
  if (column0_span < 0.4 * (x_max - x_min)) {
    out.orientation.transposed = true;
    Eigen::Matrix3Xd t(3, m.cols());
    for (int j = 0; j < S; ++j) {
      for (int i = 0; i < F; ++i) t.col(j + i * S) = m.col(i + j * F);
    }
    m.swap(t);
    std::swap(F, S);
  }
  // 2. x increases along the fast index (left -> right).
  if (IndexCovariance(m, F, S, true, 0) < 0) {
    out.orientation.flipped_fast = true;
    for (int j = 0; j < S; ++j) {
      for (int i = 0; i < F / 2; ++i) m.col(i + j * F).swap(m.col(F - 1 - i + j * F));
    }
  }
  // 3. Camera y (down) decreases along the slow index (bottom -> top).
  if (IndexCovariance(m, F, S, false, 1) > 0) {
    out.orientation.flipped_slow = true;
    for (int j = 0; j < S / 2; ++j) {
      for (int i = 0; i < F; ++i) m.col(i + j * F).swap(m.col(i + (S - 1 - j) * F));
    }
  }
  out.mesh.grid = {S, F};
  out.mesh.p = std::move(m);
  return out;
}

int FillNaN(CanonicalMesh& m, int* filled) {
  const mesh::Grid& g = m.grid;
  int had_nan = 0;
  for (int k = 0; k < g.num_nodes(); ++k) had_nan += Finite(m.p.col(k)) ? 0 : 1;
  const int passes = std::max(g.n_rows, g.n_cols);
  for (int pass = 0; pass < passes; ++pass) {
    bool any_left = false;
    for (int a = 0; a < 3; ++a) {
      for (int r = 0; r < g.n_rows; ++r) {
        for (int c = 0; c < g.n_cols; ++c) {
          double& v = m.p(a, g.node(r, c));
          if (std::isfinite(v)) continue;
          double sum = 0;
          int count = 0;
          const int nr[4] = {r - 1, r + 1, r, r};
          const int nc[4] = {c, c, c - 1, c + 1};
          for (int q = 0; q < 4; ++q) {
            if (nr[q] < 0 || nr[q] >= g.n_rows || nc[q] < 0 || nc[q] >= g.n_cols) continue;
            const double u = m.p(a, g.node(nr[q], nc[q]));
            if (!std::isfinite(u)) continue;
            sum += u;
            ++count;
          }
          if (count > 0) {
            v = sum / count;
          } else {
            any_left = true;
          }
        }
      }
    }
    if (!any_left) break;
  }
  int left = 0;
  for (int k = 0; k < g.num_nodes(); ++k) {
    if (Finite(m.p.col(k))) continue;
    m.p.col(k).setConstant(std::numeric_limits<double>::quiet_NaN());
    ++left;
  }
  if (filled != nullptr) *filled = had_nan - left;
  return left;
}

}  // namespace clothmpc::vision
