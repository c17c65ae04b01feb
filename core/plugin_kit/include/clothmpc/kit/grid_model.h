// A base for simple cloth models: a mesh of n_rows x n_cols nodes whose whole state is the 6N
// vector x_ (world-frame positions x, y, z of every node, then their velocities, as the ABI
// lays it out), with the size, T_s, reset and get_state already written. A derived model
// writes Step (and anything else it takes).
#ifndef CLOTHMPC_KIT_GRID_MODEL_H_
#define CLOTHMPC_KIT_GRID_MODEL_H_

#include <algorithm>
#include <cmath>
#include <vector>

#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::kit {

class GridModel : public sdk::Model {
 public:
  /// Reads "n_rows" and "n_cols" (integer options of the entry's table) and T_s from the
  /// context; the state starts at zero. @throws sdk::Error when the context has no T_s > 0.
  GridModel(const sdk::Entry& entry, const sdk::Context& context)
      : n_rows_(entry.Integer("n_rows")), n_cols_(entry.Integer("n_cols")), ts_s_(context.ts_s),
        x_(6 * static_cast<size_t>(n_rows_) * n_cols_, 0.0) {
    if (!(ts_s_ > 0) || !std::isfinite(ts_s_)) {
      throw sdk::Error(entry.table().plugin_name() + ": the context has no Ts");
    }
  }

  int n_rows() const override { return n_rows_; }
  int n_cols() const override { return n_cols_; }
  double ts_s() const override { return ts_s_; }
  void Reset(const double* state) override { x_.assign(state, state + x_.size()); }
  void GetState(double* state) const override { std::copy(x_.begin(), x_.end(), state); }

 protected:
  /// Position of node k along axis a (0 = x, 1 = y, 2 = z) [m].
  double P(int k, int a) const { return x_[static_cast<size_t>(a) * num_nodes() + k]; }

  int n_rows_, n_cols_;
  double ts_s_;
  std::vector<double> x_;  ///< the state (6N, world)
};

}  // namespace clothmpc::kit

#endif  // CLOTHMPC_KIT_GRID_MODEL_H_
