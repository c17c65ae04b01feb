// The linear mass-spring-damper control-oriented model (COM) of the paper, Sec. III-A,
// eq. (state_space_model), as the authors coded it (docs/method.md §1.2-§1.4, §1.6, §1.8).
// The math lives here, in a static library that the plug-in and its tests link; the plug-in
// (linear_com_plugin.cc) only parses the configuration and adapts this class to the SDK.
#ifndef CLOTHMPC_PLUGINS_MODEL_LINEAR_COM_LINEAR_CLOTH_MODEL_H_
#define CLOTHMPC_PLUGINS_MODEL_LINEAR_COM_LINEAR_CLOTH_MODEL_H_

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"

namespace clothmpc::linear_com {

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// The learnable parameters θ = (kx, ky, kz, bx, by, bz, Δl0z), along the axes of the local
/// cloth frame L (docs/method.md §1.4). Stiffness and damping are NEGATIVE: they multiply the
/// positive-semidefinite graph Laplacian (docs/method.md §7 item 4).
struct Params {
  /// (kx, ky, kz) [N/m], each <= 0.
  Eigen::Vector3d stiffness_n_per_m = Eigen::Vector3d::Zero();
  /// (bx, by, bz) [N s/m], each <= 0.
  Eigen::Vector3d damping_n_s_per_m = Eigen::Vector3d::Zero();
  /// Δl0z (the authors' `z_sum`) [m], >= 0: every node below the top row of the rest shape is
  /// lifted by it along local z (docs/method.md §1.3, §7 item 3).
  double delta_l0z_m = 0.0;
};

/// Number of entries of the parameter vector.
inline constexpr int kNumParams = 7;

/// Returns the names of the parameter vector, in the order of ToVector(), with unit suffixes:
/// kx_n_per_m, ky_n_per_m, kz_n_per_m, bx_n_s_per_m, by_n_s_per_m, bz_n_s_per_m, delta_l0z_m.
const std::vector<std::string>& ParamNames();

/// Flattens θ into [kx, ky, kz, bx, by, bz, Δl0z].
std::vector<double> ToVector(const Params& params);

/// Inverse of ToVector(). @throws sdk::Error when values.size() != 7.
Params FromVector(const std::vector<double>& values);

/// Checks the signs of θ (learning rejects k or b > 0 and Δl0z < 0, docs/method.md §1.4) and
/// that every value is finite. @throws sdk::Error naming the key, the index and the value.
void CheckParams(const Params& params);

/// Physical constants of the discretised model.
struct Physics {
  double ts_s = 0.0;              ///< sampling time T_s [s], > 0 (the model is discrete at T_s)
  double mass_kg = 0.1;           ///< mass of EVERY node [kg], for every n (docs/method.md §7 item 16)
  double gravity_m_per_s2 = 9.8;  ///< g [m/s^2], acting along local -z (docs/method.md §1.6)
};

/// Returns the 4-neighbour graph Laplacian L = diag(deg) - Adj of `grid` (N x N, dense).
Eigen::MatrixXd GridLaplacian(const mesh::Grid& grid);

/// Returns cc = [kUL, kUR, N+kUL, N+kUR, 2N+kUL, 2N+kUR]: the state indices of the grasped
/// (controlled) coordinates, the columns of B and the order of u (docs/method.md §1.2).
std::array<int, 6> ControlledCoordinates(const mesh::Grid& grid);

/// Returns lc = [0, n_cols-1, N, N+n_cols-1, 2N, 2N+n_cols-1]: the state indices of the lower
/// corners, so that y = C x = [xL, xR, yL, yR, zL, zR] (docs/method.md §1.2).
std::array<int, 6> OutputCoordinates(const mesh::Grid& grid);

/// Returns the rest shape p̄ (3N, blocks [x; y; z]): `positions` with every node below the top
/// row lifted by `delta_l0z_m` along +z (`lift_z`, docs/method.md §1.3). Frame: that of
/// `positions` (the local cloth frame when the model uses one).
Eigen::VectorXd LiftRestShape(const mesh::Grid& grid, const Eigen::VectorXd& positions,
                              double delta_l0z_m);

/// The matrices of x+ = A x + B u + T_s f, y = C x (docs/method.md §1.4), in the local frame.
struct LinearMatrices {
  Eigen::MatrixXd A;  ///< 6N x 6N
  Eigen::MatrixXd B;  ///< 6N x 6
  Eigen::VectorXd f;  ///< 6N; velocity part in m/s^2, position part 0; multiplied by T_s when used
  Eigen::MatrixXd C;  ///< 6 x 6N
};

/// Returns the constant term f (6N) alone: position part 0, velocity part
/// -(k_a/m) (L p̄)_k[a] - g [a = z], 0 at the controlled velocities. Same arguments as below.
Eigen::VectorXd BuildConstantTerm(const mesh::Grid& grid, const Physics& physics,
                                  const Params& params, const Eigen::VectorXd& rest_positions);

/// Builds A, B, f, C for the given grid, constants, parameters and rest positions
/// `rest_positions` (3N, local frame, BEFORE the Δl0z lift, which this function applies).
/// @pre physics.ts_s > 0, physics.mass_kg > 0, rest_positions.size() == 3N.
LinearMatrices BuildLinearMatrices(const mesh::Grid& grid, const Physics& physics,
                                   const Params& params, const Eigen::VectorXd& rest_positions);

/// The linear COM with its state: steps in the local cloth frame and reports in world frame.
/// Not thread-safe: one thread at a time per instance.
class LinearClothModel final {
 public:
  struct Options {
    /// true: rotate into the local cloth frame of the current upper corners at every step
    /// (docs/method.md §1.6); false: world frame throughout, as in open-loop learning (§1.3).
    bool local_frame = true;
    /// |dt - T_s| allowed in Step() [s].
    double ts_tolerance_s = 1e-6;
  };

  /// Builds A and B; the rest shape (hence f) and the state stay undefined until ResetFlat()
  /// or Reset(). @throws sdk::Error for a grid smaller than 2x2, T_s or mass <= 0, a bad θ.
  LinearClothModel(const mesh::Grid& grid, const Physics& physics, const Params& params,
                   const Options& options);

  const mesh::Grid& grid() const { return grid_; }
  const Physics& physics() const { return physics_; }
  const Params& params() const { return params_; }
  const Options& options() const { return options_; }
  int num_nodes() const { return grid_.num_nodes(); }
  /// True once ResetFlat() or Reset() has defined the rest shape and the state.
  bool is_reset() const { return is_reset_; }

  /// Defines the rest shape and the state as the flat vertical square of side `width_m`
  /// (`create_lin_mesh` with yaw 0, centred at the origin, zero velocity; docs/method.md §1.1).
  /// @throws sdk::Error when width_m <= 0.
  void ResetFlat(double width_m);

  /// Sets the state (6N, world frame) and redefines the rest shape from its positions, rotated
  /// into the local frame of its upper corners when options().local_frame (docs/method.md §1.3).
  /// Clears a pending external force. @throws sdk::Error for a wrong size or a non-finite entry.
  void Reset(const Eigen::VectorXd& state_W);

  /// Sets the state (6N, world) and keeps the rest shape, hence A, B and f: the MPC's
  /// prediction from a state estimate (x_{k|k} = x_k in the paper's OOP). @throws sdk::Error before the first
  /// reset, for a wrong size or a non-finite entry.
  void SetState(const Eigen::VectorXd& state_W);

  /// Returns the state (6N, world frame). @throws sdk::Error before any reset.
  const Eigen::VectorXd& state() const;

  /// Replaces θ and rebuilds A and f. @throws sdk::Error for a bad θ (the model is unchanged).
  void SetParams(const Params& params);

  /// Holds nodal forces `force_W` [N] (3N, blocks [x; y; z], world frame) for the next Step()
  /// only; they act on the free nodes. @throws sdk::Error for a wrong size or a non-finite entry.
  void SetExternalForce(const Eigen::VectorXd& force_W);

  /// Advances one step T_s so that the grasped corners end at `grasp_W` (world) [m]:
  /// R_WL from the current upper corners, u = R_WL^T (grasp - current corners) per corner,
  /// x+ = A x + B u + T_s f (+ (T_s/m) F), all in the local frame, then rotated back.
  /// @throws sdk::Error when |dt_s - T_s| > tolerance or before any reset.
  void Step(const mesh::CornerPair& grasp_W, double dt_s);

  /// Returns A, B, f, C (local frame). @throws sdk::Error before any reset.
  const LinearMatrices& matrices() const;

  /// Returns R_WL for a world-frame state: LocalFrame() of its upper corners, or the identity
  /// when options().local_frame is false.
  Eigen::Matrix3d FrameOf(const Eigen::VectorXd& state_W) const;

  /// Computes next_L = A x_L + B u_L + T_s f (+ (T_s/m) force_L on the free nodes' velocities)
  /// in the local frame with the sparse copy of A. `force_L` may be null (3N otherwise).
  /// @pre is_reset(); next_L does not alias x_L.
  void AdvanceLocal(const Eigen::VectorXd& x_L, const Vector6d& u_L,
                    const Eigen::VectorXd* force_L, Eigen::VectorXd& next_L) const;

 private:
  void RequireReset(const char* what) const;
  void RebuildA();
  void RebuildF();

  mesh::Grid grid_;
  Physics physics_;
  Params params_;
  Options options_;
  std::array<int, 6> cc_{};
  std::vector<bool> is_controlled_node_;
  bool is_reset_ = false;
  Eigen::VectorXd rest_positions_L_;  // 3N, before the Δl0z lift
  Eigen::VectorXd state_W_;           // 6N
  LinearMatrices matrices_;
  Eigen::SparseMatrix<double, Eigen::RowMajor> A_sparse_;
  Eigen::VectorXd ts_f_;  // T_s f, added at every step
  std::optional<Eigen::VectorXd> pending_force_W_;
  Eigen::VectorXd work_x_L_, work_next_L_, work_force_L_;  // reused by Step(), no allocation
};

/// One row of the authors' parameter LUT (`ThetaMdl_LUT.csv`, docs/method.md §1.8).
struct LutRow {
  int n = 0;          ///< mesh side (square meshes only)
  double ts_s = 0.0;  ///< T_s [s]
  Params params;
};

/// Reads the LUT: no header (a first line starting with a letter is taken as the header of the
/// tfm_matlab copy), 9 columns n, Ts, kx, ky, kz, bx, by, bz, Δl0z.
/// @throws sdk::Error naming the file (and the line) when it is missing or malformed.
std::vector<LutRow> ReadParamsLut(const std::filesystem::path& path);

/// Returns θ of the row whose n equals `n` and whose Ts is within `ts_tolerance_s` of `ts_s`
/// (never float equality; docs/method.md §7 item 18). @throws sdk::Error naming the file, n and
/// Ts, listing every (n, Ts) row present and how to give the values explicitly.
Params LookupParams(const std::vector<LutRow>& rows, const std::filesystem::path& path, int n,
                    double ts_s, double ts_tolerance_s);

/// Values given explicitly in the configuration; each one overrides the LUT.
struct ExplicitParams {
  std::optional<Eigen::Vector3d> stiffness_n_per_m;
  std::optional<Eigen::Vector3d> damping_n_s_per_m;
  std::optional<double> delta_l0z_m;
  bool complete() const {
    return stiffness_n_per_m.has_value() && damping_n_s_per_m.has_value() &&
           delta_l0z_m.has_value();
  }
};

/// Resolves θ: explicit values override the LUT row of (n, Ts). The LUT at `lut_path` is read
/// only when some value is missing; then an empty path, a missing file, a non-square grid or a
/// missing row is an error (never a silent fallback). The result is checked by CheckParams().
/// @throws sdk::Error
Params ResolveParams(const ExplicitParams& explicit_params, const mesh::Grid& grid, double ts_s,
                     double ts_tolerance_s, const std::filesystem::path& lut_path);

}  // namespace clothmpc::linear_com

#endif  // CLOTHMPC_PLUGINS_MODEL_LINEAR_COM_LINEAR_CLOTH_MODEL_H_
