// The inextensible FEM cloth the paper ran as its SOM (Coltraro et al.; docs/method.md §3):
// bilinear quads on the n_r x n_c mesh, lumped mass, the surface Laplacian and the bending
// operator K_ben = L' M^-1 L, Rayleigh damping D = α M + β K_ben, gravity scaled by the
// "aerodynamic" virtual-mass density δ, and quasi-isometry constraints (stretch and angle per
// node, boundary edge lengths, grasp) enforced by projection after an implicit Euler step.
#ifndef CLOTHMPC_MODEL_FEM_SOM_FEM_CLOTH_H_
#define CLOTHMPC_MODEL_FEM_SOM_FEM_CLOTH_H_

#include <array>
#include <functional>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "band_ldlt.h"

namespace clothmpc::fem_som {

struct FemParameters {
  double rho_kg_per_m2 = 0.2;    ///< ρ, surface density (inertia)
  double delta_kg_per_m2 = 0.2;  ///< δ, gravitational mass density (δ < ρ: air slows the fall)
  double bending = 0.0;          ///< θ, bending stiffness (K = θ K_ben)
  double alpha_per_s = 1.5;      ///< α, mass-proportional damping
  double beta_s = 0.0;           ///< β, bending-proportional damping
  double gravity_m_per_s2 = 9.8;
  double tolerance_percent = 0.1;  ///< projection stops at 100 max|err/ref| <= this
  int max_projection_iterations = 50;
  int substeps = 1;              ///< internal steps per control step (the paper: 1)
};

/// One quadratic constraint c(φ) = Σ coef φ_a·φ_b over node pairs (a, b).
struct QuadraticConstraint {
  std::vector<std::array<int, 2>> pairs;
  std::vector<double> coef;
  double target = 0;  ///< c(φ_0)
  double scale = 1;   ///< reference for the relative stopping test
};

class FemCloth {
 public:
  /// `reference` (3N, blocks x, y, z) is the undeformed configuration: mass, Laplacian and the
  /// constraint targets are computed on it. `fixed` are the grasped nodes.
  FemCloth(int n_rows, int n_cols, const Eigen::VectorXd& reference, std::vector<int> fixed,
           const FemParameters& p);

  int num_nodes() const { return n_rows_ * n_cols_; }
  int num_constraints() const { return static_cast<int>(constraints_.size()); }
  const FemParameters& parameters() const { return p_; }
  void SetParameters(const FemParameters& p);

  /// Positions and velocities (3N each).
  void SetState(const Eigen::VectorXd& positions, const Eigen::VectorXd& velocities);
  const Eigen::VectorXd& positions() const { return phi_; }
  const Eigen::VectorXd& velocities() const { return phi_dot_; }
  const Eigen::VectorXd& lumped_mass() const { return mass_; }  ///< area per node [m²]

  /// Extra point masses [kg] (N) on top of ρ × lumped area: they add to the inertia, to the
  /// weight and to the projection's mass weighting, not to the damping (a hem's weight adds
  /// no air damping). All zero (the default) leaves every step bit-identical.
  void SetExtraNodeMass(const Eigen::VectorXd& extra_kg);

  /// One control step of dt: `substeps` implicit steps, the grasped nodes moving linearly to
  /// `fixed_targets` (3 per fixed node, in the order of `fixed`). `external_force` (3N) [N]
  /// acts during the whole step (empty = none).
  void Step(const Eigen::VectorXd& fixed_targets, double dt, const Eigen::VectorXd& external_force);

  /// max over constraints of |c(φ) - c(φ_0)| / scale, in percent.
  double MaxConstraintErrorPercent() const;
  int last_projection_iterations() const { return last_iterations_; }
  /// Numeric factorisations of J M⁻¹ Jᵀ so far (one per projection iteration).
  int schur_factorisations() const { return factorisations_; }
  /// Kinetic + gravitational potential energy [J] (inertia ρ, gravity δ).
  double Energy() const;

  /// Replaces the factorisation of the projection's J M⁻¹ Jᵀ: it gets the assembled band in
  /// values(), leaves L there and D in pivots(), and returns false on a zero pivot. Tests and
  /// the benchmark run the cloth with a reference factorisation this way; empty (the
  /// default) is BandLdlt::Factorise.
  void SetSchurFactorisation(std::function<bool(BandLdlt&)> factorise) { factorise_schur_ = std::move(factorise); }

 private:
  void BuildOperators();
  void Factorise(double h);
  void SubStep(const Eigen::VectorXd& targets, double h, const Eigen::VectorXd& external_force);
  void Project(double h);
  double Evaluate(const QuadraticConstraint& c, const Eigen::VectorXd& phi) const;
  void BuildProjectionPattern();
  void BuildSchurPattern(const std::vector<std::vector<int>>& column_slots);  // node -> its slots
  void FillJacobian();
  void AssembleSchur();
  double Residual(Eigen::VectorXd& r);  // fills J at φ and r = c(φ) - c0; returns the % error
  void NewtonStep(const Eigen::VectorXd& r);

  // The projection's fixed sparsity (built once per mesh, filled in place every iteration).
  // A "slot" is one structural non-zero (constraint row, node) of the per-axis Jacobian J_d
  // (J = [J_x J_y J_z], the same pattern for the three axes). Every array is laid out in the
  // order it is read, so that an iteration streams through memory (docs/models.md, speed).
  struct FillTerm {
    int other_node;
    double coef;
  };
  std::vector<int> slot_row_, slot_node_;
  std::vector<int> row_begin_;  // row i's slots: [row_begin_[i], row_begin_[i + 1])
  std::vector<int> node_slot_begin_, node_slots_;  // node k's slots: node_slots_[node_slot_begin_[k] ..]
  std::vector<FillTerm> fill_terms_;  // sorted by slot
  std::vector<int> fill_begin_;       // slot s's terms: [fill_begin_[s], fill_begin_[s + 1])
  // S = Σ_k w_k J(:, k) J(:, k)ᵀ over the free nodes k = free_nodes_[f]: the slots of node k
  // (ascending rows, -1 for an empty slot in a one-row gap) are column_slots_[column_begin_[f]
  // .. column_begin_[f + 1]), and the pairs (a, b <= a) of them, a not empty, in runs of
  // consecutive rows b at the band storage index of (a, first b), are
  // schur_runs_[run_begin_[f] .. run_begin_[f + 1]).
  struct SchurRun {
    int index, a, b, length;
  };
  std::vector<int> free_nodes_, column_begin_, column_slots_, run_begin_;
  std::vector<SchurRun> schur_runs_;
  std::vector<int> schur_diagonal_;  // storage index of S(i, i)
  std::vector<int> schur_first_;     // column of row i's first structural non-zero
  std::vector<double> jac_;           // J_d[s] at jac_[3 s + d]
  std::vector<double> weighted_jac_;  // M⁻¹ J: w_node(s) J_d[s], same layout
  std::vector<double> column_scratch_;  // one node's J values, by axis
  Eigen::VectorXd node_weight_;        // M⁻¹ per node, 0 for grasped nodes
  Eigen::VectorXd newton_rhs_;         // the Newton step's right-hand side, then its solution

  int n_rows_, n_cols_;
  Eigen::VectorXd reference_;
  std::vector<int> fixed_;
  std::vector<char> is_fixed_;
  FemParameters p_;
  Eigen::VectorXd mass_;  // lumped ∫ N_i dS
  Eigen::VectorXd extra_mass_;  // [kg] per node, empty = none
  void UpdateNodeWeights();
  Eigen::SparseMatrix<double> L_, Kben_;
  std::vector<QuadraticConstraint> constraints_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> implicit_;  // ρM + h D + h² K
  Eigen::SparseMatrix<double> implicit_rhs_;                     // ρM + h D (+ the extra mass)
  double factorised_h_ = -1;
  Eigen::SparseMatrix<double> D_, K_;
  Eigen::VectorXd phi_, phi_dot_;
  int last_iterations_ = 0;
  BandLdlt schur_;  // J M⁻¹ Jᵀ, the lower band
  std::function<bool(BandLdlt&)> factorise_schur_;  // empty: schur_.Factorise()
  int factorisations_ = 0;
};

}  // namespace clothmpc::fem_som

#endif  // CLOTHMPC_MODEL_FEM_SOM_FEM_CLOTH_H_
