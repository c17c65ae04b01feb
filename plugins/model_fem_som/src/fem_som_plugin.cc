// model/fem_som: the paper's simulation-oriented model, Coltraro's inextensible FEM cloth
// (docs/method.md §3), as an SDK model plug-in. The grasped corners are fixed nodes moved by
// the grasp; the reset state is the undeformed reference (mass, operators, constraint
// targets are computed on it).
#include <cmath>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "clothmpc/mesh/mesh.h"
#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"
#include "fem_cloth.h"
#include "rigid_grasp.h"

namespace clothmpc::fem_som {
namespace {

// The options of the component entry (the host strips "plugin" before validating it).
const sdk::OptionTable& Table() {
  static const sdk::OptionTable table =
      sdk::OptionTable("model/fem_som",
                       "Inextensible FEM cloth (Coltraro; the paper's SOM, docs/method.md §3)")
          .Integer("n_rows", 10, "nodes per column").Range(3, 60)
          .Integer("n_cols", 0, "nodes per row; 0 = n_rows").Range(3, 60).OrZero("= n_rows")
          .Number("rho_kg_per_m2", 0.2, "kg/m^2", "ρ, surface density (inertia)").Above(0)
          .Number("delta_kg_per_m2", 0.2, "kg/m^2",
                  "δ, gravitational mass density; δ < ρ models the air slowing the fall")
          .Min(0)
          .Number("bending", 0.0, "", "θ, bending stiffness (K = θ Lᵀ M⁻¹ L)").Min(0)
          .Number("alpha_per_s", 1.5, "1/s", "α, mass-proportional Rayleigh damping").Min(0)
          .Number("beta_s", 0.0, "s", "β, bending-proportional Rayleigh damping").Min(0)
          .Number("gravity_m_per_s2", 9.8, "m/s^2", "gravity along -z; the weight is δ g per area").Min(0)
          .Number("tolerance_percent", 0.1, "%",
                  "projection stops when every constraint is within this of its reference value")
          .Above(0)
          .Integer("max_projection_iterations", 50, "Newton iterations of the projection onto the constraints per step, at most").Min(1)
          .Integer("substeps", 1, "internal implicit steps per control step (the paper: 1)")
          .Range(1, 1000)
          .Boolean("rigid_grasp", true,
                   "hold the grasped corners at their distance at reset, as the rigid piece does: a "
                   "grasp of another width (a measured mesh's corners) is moved onto it about its midpoint");
  return table;
}

class FemSom final : public sdk::Model {
 public:
  FemSom(const nlohmann::json& c, const sdk::Context& context)
      : FemSom(sdk::Entry(Table(), c), context) {}
  FemSom(const sdk::Entry& read, const sdk::Context& context)
      : n_rows_(read.Integer("n_rows")), n_cols_(read.Integer("n_cols")), ts_(context.ts_s) {
    if (n_cols_ == 0) n_cols_ = n_rows_;
    p_.rho_kg_per_m2 = read.Number("rho_kg_per_m2");
    p_.delta_kg_per_m2 = read.Number("delta_kg_per_m2");
    p_.bending = read.Number("bending");
    p_.alpha_per_s = read.Number("alpha_per_s");
    p_.beta_s = read.Number("beta_s");
    p_.gravity_m_per_s2 = read.Number("gravity_m_per_s2");
    p_.tolerance_percent = read.Number("tolerance_percent");
    p_.max_projection_iterations = read.Integer("max_projection_iterations");
    p_.substeps = read.Integer("substeps");
    rigid_grasp_ = read.Boolean("rigid_grasp");
    force_ = Eigen::VectorXd::Zero(3 * num_nodes());
    if (context.cloth_width_m > 0) {
      const mesh::Grid g{n_rows_, n_cols_};
      Reset(mesh::FlatMesh(g, context.cloth_width_m, context.cloth_width_m, Eigen::Vector3d::Zero(), 0.0).data());
    }
  }

  int n_rows() const override { return n_rows_; }
  int n_cols() const override { return n_cols_; }
  double ts_s() const override { return ts_; }

  void Reset(const double* state) override {
    const int n = num_nodes();
    const Eigen::Map<const Eigen::VectorXd> x(state, 6 * n);
    cloth_ = std::make_unique<FemCloth>(n_rows_, n_cols_, x.head(3 * n),
                                        std::vector<int>{n - n_cols_, n - 1}, p_);
    cloth_->SetState(x.head(3 * n), x.tail(3 * n));
    if (extra_mass_.size() == n) cloth_->SetExtraNodeMass(extra_mass_);
    const int ul = n - n_cols_, ur = n - 1;
    grasp_width_m_ = Eigen::Vector3d(x[ur] - x[ul], x[n + ur] - x[n + ul], x[2 * n + ur] - x[2 * n + ul]).norm();
  }

  // A state estimate keeps the cloth built at the last reset (its rest lengths, the
  // inextensibility constraints' reference); a reset would take them from the estimate.
  void SetState(const double* state) override {
    Require();
    const int n = num_nodes();
    const Eigen::Map<const Eigen::VectorXd> x(state, 6 * n);
    if (!x.allFinite()) throw sdk::Error("model/fem_som: set_state: the state holds a non-finite entry");
    cloth_->SetState(x.head(3 * n), x.tail(3 * n));
    force_.setZero();
  }

  void SetNodeMass(const double* extra_kg) override {
    extra_mass_ = Eigen::Map<const Eigen::VectorXd>(extra_kg, num_nodes());
    if (!extra_mass_.allFinite() || (extra_mass_.array() < 0).any()) {
      extra_mass_.resize(0);
      throw sdk::Error("model/fem_som: extra node masses must be finite and >= 0 kg");
    }
    if (cloth_) cloth_->SetExtraNodeMass(extra_mass_);
  }

  void GetState(double* state) const override {
    Require();
    const int n = num_nodes();
    Eigen::Map<Eigen::VectorXd> x(state, 6 * n);
    x.head(3 * n) = cloth_->positions();
    x.tail(3 * n) = cloth_->velocities();
  }

  void Step(const clothmpc_grasp& g, double dt_s) override {
    Require();
    if (!(dt_s > 0)) throw sdk::Error("model/fem_som: step of " + std::to_string(dt_s) + " s; expected > 0");
    Eigen::Vector3d left(g.left_W[0], g.left_W[1], g.left_W[2]), right(g.right_W[0], g.right_W[1], g.right_W[2]);
    // A measured grasp's width follows the vision noise; the rigid piece's does not (rigid_grasp.h).
    if (rigid_grasp_) HoldGraspWidth(left, right, grasp_width_m_);
    Eigen::VectorXd targets(6);
    targets << left, right;
    cloth_->Step(targets, dt_s, force_);
    force_.setZero();
    if (!cloth_->positions().allFinite()) throw sdk::Error("model/fem_som: the simulation diverged (non-finite positions)");
  }

  void SetExternalForce(const double* f) override {
    force_ = Eigen::Map<const Eigen::VectorXd>(f, 3 * num_nodes());
  }

  std::vector<std::string> ParamNames() const override {
    return {"rho_kg_per_m2", "delta_kg_per_m2", "alpha_per_s", "beta_s", "bending"};
  }
  std::vector<double> GetParams() const override {
    return {p_.rho_kg_per_m2, p_.delta_kg_per_m2, p_.alpha_per_s, p_.beta_s, p_.bending};
  }
  void SetParams(const std::vector<double>& v) override {
    if (!(v[0] > 0) || v[1] < 0 || v[2] < 0 || v[3] < 0 || v[4] < 0) {
      throw sdk::Error("model/fem_som: parameters must be rho > 0 and the others >= 0");
    }
    p_.rho_kg_per_m2 = v[0];
    p_.delta_kg_per_m2 = v[1];
    p_.alpha_per_s = v[2];
    p_.beta_s = v[3];
    p_.bending = v[4];
    if (cloth_) cloth_->SetParameters(p_);
  }

 private:
  void Require() const {
    if (!cloth_) throw sdk::Error("model/fem_som: reset the model first (no cloth width in the context)");
  }
  int n_rows_, n_cols_;
  double ts_;
  bool rigid_grasp_ = true;
  double grasp_width_m_ = 0;  // the grasped corners' distance at the last reset
  FemParameters p_;
  std::unique_ptr<FemCloth> cloth_;
  Eigen::VectorXd force_;
  Eigen::VectorXd extra_mass_;  // set_node_mass, kept across Reset
};

}  // namespace
}  // namespace clothmpc::fem_som

CLOTHMPC_EXPORT_MODEL(clothmpc::fem_som::FemSom, "model/fem_som", "0.1.0",
                      "inextensible FEM cloth (Coltraro), the paper's SOM",
                      clothmpc::fem_som::Table().schema_text())
