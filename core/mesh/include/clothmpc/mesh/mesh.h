// The cloth mesh: node order, state layout, initial geometry, nested sub-meshes and bilinear
// resampling (docs/method.md §1.1, §1.2, §1.5, §6 step 6). Re-exported to plug-ins on purpose.
#ifndef CLOTHMPC_MESH_MESH_H_
#define CLOTHMPC_MESH_MESH_H_

#include <vector>

#include <Eigen/Core>

namespace clothmpc::mesh {

/// An n_rows x n_cols grid. Node k = r*n_cols + c, r from the bottom edge, c from the left.
/// A state is 6N doubles [px; py; pz; vx; vy; vz] (blocks of N).
struct Grid {
  int n_rows = 0;
  int n_cols = 0;
  int num_nodes() const { return n_rows * n_cols; }
  int node(int r, int c) const { return r * n_cols + c; }
  int lower_left() const { return 0; }
  int lower_right() const { return n_cols - 1; }
  int upper_left() const { return num_nodes() - n_cols; }
  int upper_right() const { return num_nodes() - 1; }
  int state_size() const { return 6 * num_nodes(); }
  bool operator==(const Grid& o) const { return n_rows == o.n_rows && n_cols == o.n_cols; }
};

/// Checks n_rows, n_cols >= 2. @throws InputError.
void CheckGrid(const Grid& grid);

/// Position of node k (world) from a 6N state.
Eigen::Vector3d NodePosition(const Eigen::VectorXd& state, int num_nodes, int k);
/// Velocity of node k from a 6N state.
Eigen::Vector3d NodeVelocity(const Eigen::VectorXd& state, int num_nodes, int k);
void SetNodePosition(Eigen::VectorXd& state, int num_nodes, int k, const Eigen::Vector3d& p);

/// The flat vertical cloth of `create_lin_mesh` (docs/method.md §1.1): in the local plane node
/// (r, c) sits at (-w/2 + c w/(n_cols-1), 0, -h/2 + r h/(n_rows-1)), rotated by `yaw_rad`
/// about world z and translated by `centre_W`. Returns the 6N state with zero velocity.
Eigen::VectorXd FlatMesh(const Grid& grid, double width_m, double height_m,
                         const Eigen::Vector3d& centre_W, double yaw_rad);

/// The closed-loop start (docs/method.md §1.1): a flat vertical square cloth whose lower corners
/// sit on the first reference row. d = R - L, width = |d|, centre = (L + R)/2 + (0, 0, width/2),
/// yaw = atan2(d_y, d_x).
Eigen::VectorXd InitialStateFromLowerCorners(const Grid& grid, const Eigen::Vector3d& lower_left_W,
                                             const Eigen::Vector3d& lower_right_W);

/// Node map of the nested sub-mesh `small` in `large` (`take_reduced_mesh`): small node
/// (r, c) is large node (r p_r, c p_c) with p = (n_large - 1)/(n_small - 1) per direction.
/// @throws InputError "mesh sizes 10 -> 7 are not nested: (10-1) is not a multiple of (7-1)."
std::vector<int> SubMeshNodes(const Grid& large, const Grid& small);

/// True when `small` nests in `large`.
bool IsNested(const Grid& large, const Grid& small);

/// Reduces a 6N state of `large` to `small` by the nested node map.
Eigen::VectorXd ReduceState(const Eigen::VectorXd& state, const Grid& large, const Grid& small);

/// Bilinear resampling of a state over the (row, col) parameter grid (docs/method.md §6 step 6),
/// for sizes that do not nest (e.g. an 8x8 recording and a 4x4 COM). Equals ReduceState when
/// the sizes nest.
Eigen::VectorXd ResampleState(const Eigen::VectorXd& state, const Grid& from, const Grid& to);

/// Reduce when nested, else resample bilinearly.
Eigen::VectorXd ToGrid(const Eigen::VectorXd& state, const Grid& from, const Grid& to);

}  // namespace clothmpc::mesh

#endif  // CLOTHMPC_MESH_MESH_H_
