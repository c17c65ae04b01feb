#include "clothmpc/mesh/mesh.h"

#include <cmath>
#include <string>

#include "clothmpc/common/error.h"

namespace clothmpc::mesh {

void CheckGrid(const Grid& grid) {
  if (grid.n_rows < 2 || grid.n_cols < 2) {
    throw InputError("mesh " + std::to_string(grid.n_rows) + "x" + std::to_string(grid.n_cols) +
                     " is too small; expected at least 2x2 nodes");
  }
}

Eigen::Vector3d NodePosition(const Eigen::VectorXd& state, int n, int k) {
  return {state[k], state[n + k], state[2 * n + k]};
}

Eigen::Vector3d NodeVelocity(const Eigen::VectorXd& state, int n, int k) {
  return {state[3 * n + k], state[4 * n + k], state[5 * n + k]};
}

void SetNodePosition(Eigen::VectorXd& state, int n, int k, const Eigen::Vector3d& p) {
  state[k] = p.x();
  state[n + k] = p.y();
  state[2 * n + k] = p.z();
}

Eigen::VectorXd FlatMesh(const Grid& grid, double width_m, double height_m,
                         const Eigen::Vector3d& centre_W, double yaw_rad) {
  CheckGrid(grid);
  const int n = grid.num_nodes();
  Eigen::VectorXd state = Eigen::VectorXd::Zero(6 * n);
  const double ca = std::cos(yaw_rad), sa = std::sin(yaw_rad);
  for (int r = 0; r < grid.n_rows; ++r) {
    for (int c = 0; c < grid.n_cols; ++c) {
      const double x = -width_m / 2 + c * width_m / (grid.n_cols - 1);
      const double z = -height_m / 2 + r * height_m / (grid.n_rows - 1);
      SetNodePosition(state, n, grid.node(r, c),
                      centre_W + Eigen::Vector3d(x * ca, x * sa, z));
    }
  }
  return state;
}

Eigen::VectorXd InitialStateFromLowerCorners(const Grid& grid, const Eigen::Vector3d& lower_left_W,
                                             const Eigen::Vector3d& lower_right_W) {
  const Eigen::Vector3d d = lower_right_W - lower_left_W;
  const double width = d.norm();
  if (!(width > 1e-6)) {
    throw InputError("the first reference row puts both lower corners at the same point");
  }
  const Eigen::Vector3d centre =
      0.5 * (lower_left_W + lower_right_W) + Eigen::Vector3d(0, 0, width / 2);
  return FlatMesh(grid, width, width, centre, std::atan2(d.y(), d.x()));
}

namespace {

bool Divides(int large, int small) { return small >= 2 && (large - 1) % (small - 1) == 0; }

std::string SizeText(const Grid& g) {
  return g.n_rows == g.n_cols ? std::to_string(g.n_rows)
                              : std::to_string(g.n_rows) + "x" + std::to_string(g.n_cols);
}

}  // namespace

bool IsNested(const Grid& large, const Grid& small) {
  return Divides(large.n_rows, small.n_rows) && Divides(large.n_cols, small.n_cols) &&
         small.n_rows <= large.n_rows && small.n_cols <= large.n_cols;
}

std::vector<int> SubMeshNodes(const Grid& large, const Grid& small) {
  CheckGrid(large);
  CheckGrid(small);
  if (!IsNested(large, small)) {
    const bool rows_bad = !Divides(large.n_rows, small.n_rows) || small.n_rows > large.n_rows;
    const int nl = rows_bad ? large.n_rows : large.n_cols;
    const int ns = rows_bad ? small.n_rows : small.n_cols;
    throw InputError("mesh sizes " + SizeText(large) + " -> " + SizeText(small) +
                     " are not nested: (" + std::to_string(nl) + "-1) is not a multiple of (" +
                     std::to_string(ns) + "-1).");
  }
  const int pr = (large.n_rows - 1) / (small.n_rows - 1);
  const int pc = (large.n_cols - 1) / (small.n_cols - 1);
  std::vector<int> nodes(small.num_nodes());
  for (int r = 0; r < small.n_rows; ++r) {
    for (int c = 0; c < small.n_cols; ++c) nodes[small.node(r, c)] = large.node(r * pr, c * pc);
  }
  return nodes;
}

Eigen::VectorXd ReduceState(const Eigen::VectorXd& state, const Grid& large, const Grid& small) {
  if (state.size() != large.state_size()) {
    throw RuntimeError("ReduceState: state of " + std::to_string(state.size()) +
                       " entries, expected " + std::to_string(large.state_size()));
  }
  const std::vector<int> nodes = SubMeshNodes(large, small);
  const int nl = large.num_nodes(), ns = small.num_nodes();
  Eigen::VectorXd out(6 * ns);
  for (int block = 0; block < 6; ++block) {
    for (int i = 0; i < ns; ++i) out[block * ns + i] = state[block * nl + nodes[i]];
  }
  return out;
}

Eigen::VectorXd ResampleState(const Eigen::VectorXd& state, const Grid& from, const Grid& to) {
  CheckGrid(from);
  CheckGrid(to);
  if (state.size() != from.state_size()) {
    throw RuntimeError("ResampleState: state of " + std::to_string(state.size()) +
                       " entries, expected " + std::to_string(from.state_size()));
  }
  const int nf = from.num_nodes(), nt = to.num_nodes();
  Eigen::VectorXd out(6 * nt);
  for (int r = 0; r < to.n_rows; ++r) {
    // Parameter of the target row on the source grid: s in [0, n_rows_from - 1].
    const double s = static_cast<double>(r) * (from.n_rows - 1) / (to.n_rows - 1);
    const int r0 = std::min(static_cast<int>(std::floor(s)), from.n_rows - 2);
    const double fr = s - r0;
    for (int c = 0; c < to.n_cols; ++c) {
      const double t = static_cast<double>(c) * (from.n_cols - 1) / (to.n_cols - 1);
      const int c0 = std::min(static_cast<int>(std::floor(t)), from.n_cols - 2);
      const double fc = t - c0;
      const int k00 = from.node(r0, c0), k01 = from.node(r0, c0 + 1);
      const int k10 = from.node(r0 + 1, c0), k11 = from.node(r0 + 1, c0 + 1);
      for (int block = 0; block < 6; ++block) {
        const double* b = state.data() + block * nf;
        out[block * nt + to.node(r, c)] = (1 - fr) * ((1 - fc) * b[k00] + fc * b[k01]) +
                                           fr * ((1 - fc) * b[k10] + fc * b[k11]);
      }
    }
  }
  return out;
}

Eigen::VectorXd ToGrid(const Eigen::VectorXd& state, const Grid& from, const Grid& to) {
  if (from == to) return state;
  if (IsNested(from, to)) return ReduceState(state, from, to);
  return ResampleState(state, from, to);
}

}  // namespace clothmpc::mesh
