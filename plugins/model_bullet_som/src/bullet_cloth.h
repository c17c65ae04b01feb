// The Bullet soft-body cloth: a btSoftBody patch in a btSoftRigidDynamicsWorld that plays the
// real cloth in simulation (the paper's simulation-oriented model, SOM, Sec. IV-B). The math
// lives here, in a static library that the plug-in, its tests and its benchmark link; the
// plug-in (bullet_som_plugin.cc) only parses the configuration and adapts this class to the SDK.
// Bullet stays behind a pimpl: no Bullet header is needed to use this one.
#ifndef CLOTHMPC_PLUGINS_MODEL_BULLET_SOM_BULLET_CLOTH_H_
#define CLOTHMPC_PLUGINS_MODEL_BULLET_SOM_BULLET_CLOTH_H_

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"

namespace clothmpc::bullet_som {

/// Bullet's aerodynamic models (btSoftBody::eAeroModel), in Bullet's order. V_*: per node,
/// with the node normal; F_*: per triangle, with the face normal. *TwoSided: the normal is
/// flipped to face the relative air velocity; *OneSided / V_Point: one side only.
/// *LiftDrag: the textbook drag 1/2 rho C_d A |v|^2 cos(angle); the others grow with |v|^3.
enum class AeroModel {
  kVPoint = 0,
  kVTwoSided,
  kVTwoSidedLiftDrag,
  kVOneSided,
  kFTwoSided,
  kFTwoSidedLiftDrag,
  kFOneSided,
};

/// Returns the Bullet names of the aerodynamic models ("V_Point", ..., "F_OneSided"), indexed
/// by AeroModel.
const std::vector<std::string>& AeroModelNames();

/// The learnable parameters (the vector of ParamNames()).
struct Params {
  /// Velocity damping rate gamma [1/s], >= 0. Bullet's kDP (a fraction of the velocity removed
  /// per internal step h) is set to 1 - exp(-gamma h), so the same gamma damps the same at
  /// any T_s and any number of substeps: without other forces |v| decays as exp(-gamma t).
  double damping_per_s = 1.0;
  /// Bullet's drag coefficient kDG, >= 0 (C_d of the *LiftDrag models, dimensionless).
  double drag_coefficient = 1.2;
  /// Bullet's lift coefficient kLF, >= 0.
  double lift_coefficient = 0.0;
  /// Material stiffness m_kLST of the structural links, in (0, 1].
  double structural_stiffness = 1.0;
  /// m_kLST of the shear (diagonal) links, in (0, 1].
  double shear_stiffness = 0.5;
  /// m_kLST of the bending (distance-2) links, in (0, 1].
  double bending_stiffness = 0.05;
  /// Total mass of the cloth [kg], > 0, spread equally over all N nodes (M/N each).
  double mass_kg = 0.018;
};

/// Number of entries of the parameter vector.
inline constexpr int kNumParams = 7;

/// Returns the names of the parameter vector, in the order of ToVector(): damping_per_s,
/// drag_coefficient, lift_coefficient, structural_stiffness, shear_stiffness,
/// bending_stiffness, mass_kg.
const std::vector<std::string>& ParamNames();

/// Flattens the parameters in the order of ParamNames().
std::vector<double> ToVector(const Params& params);

/// Inverse of ToVector(). @throws sdk::Error when values.size() != kNumParams.
Params FromVector(const std::vector<double>& values);

/// Checks every parameter is finite and in its range. @throws sdk::Error
/// "model/bullet_som: parameter mass_kg = -1; expected a number > 0".
void CheckParams(const Params& params);

/// How the cloth's mass is spread over the nodes.
enum class MassDistribution {
  /// M/N on every node (Bullet's btSoftBody convention): the edges carry as much as the inside,
  /// so the same cloth at another resolution has another mass distribution.
  kUniform = 0,
  /// Each node its share of the cloth's area, M w / ((n_r - 1)(n_c - 1)) with w = 1 inside, 1/2
  /// on an edge, 1/4 at a corner, as the FEM SOM lumps its masses: the same cloth at any mesh.
  kArea = 1,
};

/// The names of MassDistribution, in its order ("uniform", "area").
const std::vector<std::string>& MassDistributionNames();

/// What is fixed when the model is made (a new value needs a new model).
struct Options {
  mesh::Grid grid{10, 10};          ///< n_rows x n_cols, each >= 3
  int substeps = 20;                ///< internal steps per Step(), each of dt/substeps, >= 1
  bool shear_links = true;          ///< diagonal links in every quad (both diagonals)
  bool bending_links = true;        ///< links between nodes two apart along rows and columns
  AeroModel aero_model = AeroModel::kFTwoSidedLiftDrag;
  double air_density_kg_per_m3 = 1.2;  ///< btSoftBodyWorldInfo::air_density, >= 0
  double gravity_m_per_s2 = 9.81;   ///< along world -z, >= 0
  int position_iterations = 4;      ///< m_cfg.piterations, >= 1 (the link solver)
  int velocity_iterations = 0;      ///< m_cfg.viterations, >= 0
  int drift_iterations = 0;         ///< m_cfg.diterations, >= 0
  MassDistribution mass_distribution = MassDistribution::kUniform;
};

/// Checks the options. @throws sdk::Error naming the field, its value and the allowed range.
void CheckOptions(const Options& options);

/// The kind of a link of the patch.
enum class LinkKind { kStructural = 0, kShear = 1, kBending = 2 };

/// One link as Bullet holds it (for tests and diagnostics).
struct LinkInfo {
  int node_a = 0;  ///< canonical node index
  int node_b = 0;
  LinkKind kind = LinkKind::kStructural;
  double rest_length_m = 0.0;
};

/// A btSoftBody cloth patch. Node k of Bullet's patch is canonical node k = r*n_cols + c
/// (r from the bottom edge, c from the left). The two upper corners N-n_cols and N-1 are
/// kinematic (zero inverse mass) and follow the grasp. Not thread-safe; one world per object.
class BulletCloth {
 public:
  /// Makes the world and the patch. Until Reset()/ResetFlat() there is no cloth.
  /// @throws sdk::Error when the options or parameters are out of range.
  BulletCloth(const Options& options, const Params& params);
  ~BulletCloth();
  BulletCloth(const BulletCloth&) = delete;
  BulletCloth& operator=(const BulletCloth&) = delete;
  BulletCloth(BulletCloth&&) noexcept;
  BulletCloth& operator=(BulletCloth&&) noexcept;

  const Options& options() const { return options_; }
  const Params& params() const { return params_; }
  const mesh::Grid& grid() const { return options_.grid; }
  int num_nodes() const { return options_.grid.num_nodes(); }
  bool has_cloth() const;

  /// Rebuilds the patch with the positions of `state_W` (6N, world, canonical order) as the
  /// rest shape (every rest length from them) and its velocities as the initial velocities.
  /// Clears a pending external force. @throws sdk::Error for a wrong size, a non-finite entry
  /// or two linked nodes at the same point.
  void Reset(const Eigen::VectorXd& state_W);

  /// Resets to the flat vertical square of side `width_m`, yaw 0, centred at the origin
  /// (mesh::FlatMesh), at rest.
  void ResetFlat(double width_m);

  /// Sets positions and velocities (6N, world) and keeps the links, their rest lengths and the
  /// node masses of the last Reset: a state estimate, not a new cloth. Clears a pending
  /// external force. @throws sdk::Error before the first reset, for a wrong size or a
  /// non-finite entry.
  void SetState(const Eigen::VectorXd& state_W);

  /// Returns positions and velocities of every node (6N, world, canonical order).
  /// @throws sdk::Error before the first reset.
  Eigen::VectorXd State() const;

  /// Writes State() into `state` (6N doubles).
  void GetState(double* state) const;

  /// Advances dt_s > 0 in `substeps` internal steps of h = dt_s/substeps. The grasped corners
  /// move along the straight line from where they are to `grasp` (world) with the constant
  /// velocity (grasp - start)/dt_s and end exactly at it.
  /// @throws sdk::Error for dt_s <= 0, a non-finite grasp, or before the first reset.
  void Step(const mesh::CornerPair& grasp, double dt_s);

  /// Sets nodal forces [N] (3N, world, blocks [Fx; Fy; Fz]) held constant over the next
  /// Step() only. Forces on the grasped corners have no effect.
  void SetExternalForce(const Eigen::VectorXd& force_N);

  /// Replaces the parameters from the next Step() on; the state and the rest lengths stay.
  void SetParams(const Params& params);

  /// Extra point masses [kg] (N) on top of M/N per free node, with weight and inertia; kept
  /// across Reset. All zero (the default) leaves every step bit-identical.
  void SetExtraNodeMass(const Eigen::VectorXd& extra_kg);

  /// Returns every link with its kind and Bullet's rest length.
  std::vector<LinkInfo> Links() const;

  /// Returns Bullet's inverse mass of node k [1/kg] (0 for the grasped corners).
  double InverseMass(int k) const;

  /// Returns Bullet's kDP for a step of dt_s (what Step() sets).
  double BulletDampingFor(double dt_s) const;

 private:
  struct Impl;
  Options options_;
  Params params_;
  Eigen::VectorXd extra_mass_kg_;  // empty = none
  std::unique_ptr<Impl> impl_;
};

}  // namespace clothmpc::bullet_som

#endif  // CLOTHMPC_PLUGINS_MODEL_BULLET_SOM_BULLET_CLOTH_H_
