// model/bullet_som: a Bullet soft-body cloth (btSoftBody in a btSoftRigidDynamicsWorld) that
// plays the real cloth in simulation, the simulation-oriented model (SOM) of the paper,
// Sec. IV-B. Parses and checks the component entry and adapts BulletCloth to the SDK.
//
// ## Which Bullet parameter is which physical property
//
// | config key / parameter | Bullet field | physical property | unit | range (default) |
// |---|---|---|---|---|
// | `mass_kg` (param) | `Node::m_im = N / mass_kg` on every free node (`uniform`) | total mass of the cloth, M/N per node (corners included in N; their share is carried by the gripper) | kg | > 0 (0.018: 0.3 m x 0.3 m at 0.2 kg/m^2) |
// | `mass_distribution` | `Node::m_im` of every free node | `uniform`: M/N each (Bullet's convention: the edges as heavy as the inside); `area`: each node its share of the area, M w / ((n_r-1)(n_c-1)), w = 1 inside, 1/2 on an edge, 1/4 at a corner (the FEM SOM's lumping: the same cloth at any mesh) | enum | uniform, area (uniform) |
// | `gravity_m_per_s2` | `btSoftBodyWorldInfo::m_gravity = (0, 0, -g)` (and the world's) | gravity along world -z | m/s^2 | >= 0 (9.81) |
// | `structural_stiffness` (param) | `Material::m_kLST` of the row and column links | stretch resistance: fraction of a link's length error removed per position iteration (position-based, not a spring constant) | 1 | (0, 1] (1) |
// | `shear_stiffness` (param) | `m_kLST` of the two diagonals of every quad | in-plane shear resistance | 1 | (0, 1] (0.5) |
// | `bending_stiffness` (param) | `m_kLST` of the links two nodes apart along rows and columns | bending (and compression) resistance | 1 | (0, 1] (0.05) |
// | `shear_links`, `bending_links` | whether those links exist | | bool | (true, true) |
// | `damping_per_s` (param) | `m_cfg.kDP = 1 - exp(-gamma h)` every internal step h | velocity damping rate gamma: without other forces \|v\| decays as exp(-gamma t), whatever T_s and `substeps` | 1/s | >= 0 (1.0) |
// | `drag_coefficient` (param) | `m_cfg.kDG` | air drag coefficient C_d (dimensionless in the *LiftDrag models; in V_TwoSided, F_TwoSided the force grows with \|v\|^3 and kDG carries s/m) | 1 | >= 0 (1.2: flat plate broadside) |
// | `lift_coefficient` (param) | `m_cfg.kLF` | air lift coefficient | 1 | >= 0 (0) |
// | `aero_model` | `m_cfg.aeromodel` | which aerodynamic law (see below) | enum | V_Point ... F_OneSided (F_TwoSidedLiftDrag) |
// | `air_density_kg_per_m3` | `btSoftBodyWorldInfo::air_density` | density of the air | kg/m^3 | >= 0 (1.2) |
// | `substeps` | `stepSimulation(h, 1, h)` called `substeps` times per step, h = dt/substeps | internal time step | 1 | >= 1 (20) |
// | `position_iterations` | `m_cfg.piterations` | link (position) solver sweeps per internal step: more = stiffer | 1 | >= 1 (4) |
// | `velocity_iterations` | `m_cfg.viterations` | velocity solver sweeps per internal step | 1 | >= 0 (0) |
// | `drift_iterations` | `m_cfg.diterations` | drift-correction sweeps per internal step | 1 | >= 0 (0) |
// | (fixed) | `m_cfg.kMT = 0`, no `setPose` | no pose matching | | |
// | (fixed) | `m_cfg.collisions = 0` | no contacts, no self-collision | | |
// | (fixed) | `m_cfg.kPR = kVC = 0` | no pressure / volume (a cloth) | | |
//
// Aerodynamics (measured on Bullet 3.24, rho = air density, v = node or face velocity,
// n = normal flipped to face v, A = area): V_TwoSided per node F = -1/2 rho kDG A_node
// (v.n)|v|^2 v/|v| (A_node = mean over its triangles of twice their area); F_TwoSided per
// triangle F = -rho kDG 2A (v.n)|v|^2 v/|v| shared by its nodes; F_TwoSidedLiftDrag per
// triangle the textbook drag F = -1/2 rho kDG A |v|^2 cos(angle) v/|v| (plus a lift scaled by
// kLF; not measured here, the default kLF is 0); V_TwoSidedLiftDrag the same per node with
// A = A_node/2; V_Point, V_OneSided and F_OneSided act on one side of the cloth only. Areas are
// those of the rest shape. The grasped corners feel no force.
//
// Defaults and why: a 0.3 m x 0.3 m cloth of 0.2 kg/m^2 (the paper's rho, docs/method.md §3)
// weighs 0.018 kg. structural_stiffness 1 with 20 substeps x 4 position iterations keeps it
// nearly inextensible like the paper's SOM (hanging: 0.2% stretch at n 10, 0.4% at n 13; in a
// 0.5 m/s swing <= 1.9% up to Ts 25 ms) at >= 10x real time for n 10 and 13. The textbook
// flat-plate drag (F_TwoSidedLiftDrag, C_d 1.2, air 1.2 kg/m^3) is a real effect for so light a
// cloth (its broadside terminal speed is 1.7 m/s). damping_per_s 1.0 lets a swing die out in
// a few periods; the paper's SOM damps far more (alpha/rho = 7.5 1/s, docs/method.md §3),
// clothilde-sim 2 1/s (§3.3). Large n needs more position iterations: at n 25 the defaults
// stretch 3% hanging (10 iterations: 1.2%).
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "bullet_cloth.h"
#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::bullet_som {
namespace {

constexpr const char* kName = "model/bullet_som";

// The options of the component entry (the host strips "plugin" before validating it). The
// defaults are those of Params{} and Options{}, so the schema cannot drift from the code.
const sdk::OptionTable& Table() {
  static const Options d;
  static const Params dp;
  static const sdk::OptionTable table =
      sdk::OptionTable(kName,
                       "Bullet soft-body cloth (btSoftBody, position-based links) as the "
                       "simulation-oriented model (paper Sec. IV-B). The grasped upper corners "
                       "are kinematic and follow the grasp along a straight line in every step.")
          .Closed()
          .Integer("n_rows", d.grid.n_rows, "nodes per column of the mesh (n for a square mesh)")
          .Range(3, 1000)
          .Integer("n_cols", 0, "nodes per row; 0 = n_rows (square mesh); else >= 3")
          .Range(3, 1000).OrZero("= n_rows")
          .Number("mass_kg", dp.mass_kg, "kg",
                  "total mass of the cloth, spread over the nodes as mass_distribution says; "
                  "default 0.3 m x 0.3 m at 0.2 kg/m^2. Learnable.")
          .Above(0)
          .Enum("mass_distribution", MassDistributionNames()[static_cast<size_t>(d.mass_distribution)],
                MassDistributionNames(),
                "how mass_kg is spread over the nodes: uniform = M/N each (Bullet's "
                "convention; the edges as heavy as the inside, so another mesh is another "
                "cloth); area = each node its share of the cloth's area (1 inside, 1/2 on an "
                "edge, 1/4 at a corner, of M/((n_rows-1)(n_cols-1))), as the FEM SOM lumps it")
          .Number("gravity_m_per_s2", d.gravity_m_per_s2, "m/s^2", "gravity, along world -z")
          .Min(0)
          .Integer("substeps", d.substeps,
                   "internal Bullet steps per model step, each of dt/substeps (exactly one "
                   "btSoftRigidDynamicsWorld::stepSimulation(h, 1, h) each)")
          .Range(1, 100000)
          .Boolean("shear_links", d.shear_links, "add both diagonals of every quad (shear links)")
          .Boolean("bending_links", d.bending_links,
                   "add links between nodes two apart along rows and columns (bending links)")
          .Number("structural_stiffness", dp.structural_stiffness, "",
                  "Bullet Material m_kLST of the row/column links: fraction of the length error "
                  "removed per position iteration. Learnable.")
          .Above(0).Max(1)
          .Number("shear_stiffness", dp.shear_stiffness, "",
                  "m_kLST of the diagonal links. Learnable.")
          .Above(0).Max(1)
          .Number("bending_stiffness", dp.bending_stiffness, "",
                  "m_kLST of the distance-2 links. Learnable.")
          .Above(0).Max(1)
          .Number("damping_per_s", dp.damping_per_s, "1/s",
                  "velocity damping rate gamma; Bullet's kDP = 1 - exp(-gamma h) per internal "
                  "step h, so it does not depend on Ts or substeps. Learnable.")
          .Min(0)
          .Number("drag_coefficient", dp.drag_coefficient, "",
                  "Bullet kDG: the drag coefficient C_d of the *LiftDrag aerodynamic models "
                  "(1.2: a flat plate broadside to the flow); in V_TwoSided/F_TwoSided the force "
                  "grows with |v|^3 and kDG carries s/m. Learnable.")
          .Min(0)
          .Number("lift_coefficient", dp.lift_coefficient, "",
                  "Bullet kLF: the lift coefficient. Learnable.")
          .Min(0)
          .Enum("aero_model", AeroModelNames()[static_cast<size_t>(d.aero_model)],
                AeroModelNames(),
                "Bullet aerodynamic model (m_cfg.aeromodel): V_* per node, F_* per triangle; "
                "*TwoSided act on both sides of the cloth; *LiftDrag use the textbook drag 1/2 "
                "rho C_d A |v|^2")
          .Number("air_density_kg_per_m3", d.air_density_kg_per_m3, "kg/m^3",
                  "density of the air (btSoftBodyWorldInfo::air_density); 0 = vacuum")
          .Min(0)
          .Integer("position_iterations", d.position_iterations,
                   "Bullet m_cfg.piterations: link solver sweeps per internal step")
          .Range(1, 10000)
          .Integer("velocity_iterations", d.velocity_iterations,
                   "Bullet m_cfg.viterations: velocity solver sweeps per internal step")
          .Range(0, 10000)
          .Integer("drift_iterations", d.drift_iterations,
                   "Bullet m_cfg.diterations: drift solver sweeps per internal step")
          .Range(0, 10000);
  return table;
}

constexpr const char* kSummary =
    "Bullet soft-body cloth (btSoftBody) as the simulation-oriented model (Luque et al. "
    "Sec. IV-B); kinematic grasped corners, Bullet damping and aerodynamics";

struct Built {
  Options options;
  Params params;
};

Built ReadEntry(const nlohmann::json& entry) {
  const sdk::Entry read(Table(), entry);
  Built b;
  b.options.grid.n_rows = read.Integer("n_rows");
  const int n_cols = read.Integer("n_cols");
  b.options.grid.n_cols = n_cols == 0 ? b.options.grid.n_rows : n_cols;
  b.options.substeps = read.Integer("substeps");
  b.options.shear_links = read.Boolean("shear_links");
  b.options.bending_links = read.Boolean("bending_links");
  b.options.aero_model = static_cast<AeroModel>(read.Choice("aero_model"));
  b.options.mass_distribution = static_cast<MassDistribution>(read.Choice("mass_distribution"));
  b.options.air_density_kg_per_m3 = read.Number("air_density_kg_per_m3");
  b.options.gravity_m_per_s2 = read.Number("gravity_m_per_s2");
  b.options.position_iterations = read.Integer("position_iterations");
  b.options.velocity_iterations = read.Integer("velocity_iterations");
  b.options.drift_iterations = read.Integer("drift_iterations");

  std::vector<double> params;
  for (const std::string& key : ParamNames()) params.push_back(read.Number(key));
  b.params = FromVector(params);
  return b;
}

/// The Bullet cloth behind the SDK model interface. World-frame state in and out.
class BulletSomModel final : public sdk::Model {
 public:
  /// Reads the component entry (see Table()) and the context (ts_s, cloth_width_m).
  /// @throws sdk::Error naming the key and the value.
  BulletSomModel(const nlohmann::json& config, const sdk::Context& context)
      : BulletSomModel(ReadEntry(config), context) {}

  int n_rows() const override { return cloth_.grid().n_rows; }
  int n_cols() const override { return cloth_.grid().n_cols; }
  double ts_s() const override { return ts_s_; }

  void Reset(const double* state) override {
    cloth_.Reset(Eigen::Map<const Eigen::VectorXd>(state, 6 * cloth_.num_nodes()));
  }

  void GetState(double* state) const override { cloth_.GetState(state); }

  void SetState(const double* state) override {
    cloth_.SetState(Eigen::Map<const Eigen::VectorXd>(state, 6 * cloth_.num_nodes()));
  }

  void Step(const clothmpc_grasp& grasp, double dt_s) override {
    cloth_.Step({Eigen::Vector3d(grasp.left_W), Eigen::Vector3d(grasp.right_W)}, dt_s);
  }

  void SetNodeMass(const double* extra_kg) override {
    cloth_.SetExtraNodeMass(Eigen::Map<const Eigen::VectorXd>(extra_kg, cloth_.num_nodes()));
  }

  void SetExternalForce(const double* force_N) override {
    cloth_.SetExternalForce(Eigen::Map<const Eigen::VectorXd>(force_N, 3 * cloth_.num_nodes()));
  }

  std::vector<std::string> ParamNames() const override { return bullet_som::ParamNames(); }
  std::vector<double> GetParams() const override { return ToVector(cloth_.params()); }
  void SetParams(const std::vector<double>& values) override {
    cloth_.SetParams(FromVector(values));
  }

 private:
  BulletSomModel(const Built& built, const sdk::Context& context)
      : cloth_(built.options, built.params), ts_s_(context.ts_s) {
    // Before any reset: the flat vertical square of the reference width, yaw 0, centred at
    // the origin (as model/linear_com).
    if (context.cloth_width_m > 0.0) cloth_.ResetFlat(context.cloth_width_m);
  }

  BulletCloth cloth_;
  double ts_s_ = 0.0;  // only reported: any dt > 0 may be stepped
};

}  // namespace
}  // namespace clothmpc::bullet_som

CLOTHMPC_EXPORT_MODEL(clothmpc::bullet_som::BulletSomModel, "model/bullet_som", "0.1.0",
                      clothmpc::bullet_som::kSummary,
                      clothmpc::bullet_som::Table().schema_text())
