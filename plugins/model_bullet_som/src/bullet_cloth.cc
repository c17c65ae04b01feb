#include "bullet_cloth.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include "clothmpc/sdk/plugin.h"

// Bullet is used in double precision (libBullet*-float64): the grasp and the reset state must
// come back bit for bit, which single precision (~6e-8 relative) cannot do.
static_assert(sizeof(btScalar) == sizeof(double),
              "model/bullet_som needs Bullet built with BT_USE_DOUBLE_PRECISION (float64)");

namespace clothmpc::bullet_som {
namespace {

constexpr const char* kName = "model/bullet_som";

std::string Num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.12g", v);
  return buffer;
}

[[noreturn]] void Fail(const std::string& what) {
  throw sdk::Error(std::string(kName) + ": " + what);
}

void CheckRange(const std::string& what, double value, double lo, bool lo_open, double hi,
                bool hi_open) {
  const bool has_hi = std::isfinite(hi);
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) &&
                  (!has_hi || (hi_open ? value < hi : value <= hi));
  if (ok) return;
  std::string allowed;
  if (has_hi) {
    allowed = std::string("a number in ") + (lo_open ? "(" : "[") + Num(lo) + ", " + Num(hi) +
              (hi_open ? ")" : "]");
  } else {
    allowed = std::string("a number ") + (lo_open ? "> " : ">= ") + Num(lo);
  }
  Fail(what + " = " + Num(value) + "; expected " + allowed);
}

void CheckInteger(const std::string& what, int value, int lo, int hi) {
  if (value < lo || value > hi) {
    Fail(what + " = " + std::to_string(value) + "; expected an integer in [" +
         std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

btVector3 Bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }

constexpr double kInf = HUGE_VAL;

}  // namespace

const std::vector<std::string>& AeroModelNames() {
  static const std::vector<std::string> names = {
      "V_Point",    "V_TwoSided",         "V_TwoSidedLiftDrag", "V_OneSided",
      "F_TwoSided", "F_TwoSidedLiftDrag", "F_OneSided"};
  return names;
}

const std::vector<std::string>& MassDistributionNames() {
  static const std::vector<std::string> names = {"uniform", "area"};
  return names;
}

namespace {

// Every learnable parameter once, in the order of the vector: its name (the entry key too), its
// member and its range. m_kLST = 0 would divide by zero in Bullet's link constants
// (c0 = (im_a + im_b) / kLST), so the stiffnesses are in (0, 1]; links are switched off with
// shear_links / bending_links instead.
struct ParamField {
  const char* name;
  double Params::*member;
  double lo;
  bool lo_open;
  double hi;
  bool hi_open;
};
constexpr ParamField kParamFields[kNumParams] = {
    {"damping_per_s", &Params::damping_per_s, 0.0, false, kInf, false},
    {"drag_coefficient", &Params::drag_coefficient, 0.0, false, kInf, false},
    {"lift_coefficient", &Params::lift_coefficient, 0.0, false, kInf, false},
    {"structural_stiffness", &Params::structural_stiffness, 0.0, true, 1.0, false},
    {"shear_stiffness", &Params::shear_stiffness, 0.0, true, 1.0, false},
    {"bending_stiffness", &Params::bending_stiffness, 0.0, true, 1.0, false},
    {"mass_kg", &Params::mass_kg, 0.0, true, kInf, false},
};

}  // namespace

const std::vector<std::string>& ParamNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> all;
    for (const ParamField& f : kParamFields) all.emplace_back(f.name);
    return all;
  }();
  return names;
}

std::vector<double> ToVector(const Params& p) {
  std::vector<double> v;
  for (const ParamField& f : kParamFields) v.push_back(p.*f.member);
  return v;
}

Params FromVector(const std::vector<double>& v) {
  if (v.size() != static_cast<size_t>(kNumParams)) {
    std::string names;
    for (const ParamField& f : kParamFields) names += std::string(names.empty() ? "" : ", ") + f.name;
    Fail("parameter vector of " + std::to_string(v.size()) + " values, expected " +
         std::to_string(kNumParams) + " (" + names + ")");
  }
  Params p;
  for (int i = 0; i < kNumParams; ++i) p.*kParamFields[i].member = v[i];
  return p;
}

void CheckParams(const Params& p) {
  for (const ParamField& f : kParamFields) {
    CheckRange(std::string("parameter ") + f.name, p.*f.member, f.lo, f.lo_open, f.hi, f.hi_open);
  }
}

void CheckOptions(const Options& o) {
  CheckInteger("n_rows", o.grid.n_rows, 3, 1000);
  CheckInteger("n_cols", o.grid.n_cols, 3, 1000);
  CheckInteger("substeps", o.substeps, 1, 100000);
  CheckInteger("position_iterations", o.position_iterations, 1, 10000);
  CheckInteger("velocity_iterations", o.velocity_iterations, 0, 10000);
  CheckInteger("drift_iterations", o.drift_iterations, 0, 10000);
  const int distribution = static_cast<int>(o.mass_distribution);
  if (distribution < 0 || distribution >= static_cast<int>(MassDistributionNames().size())) {
    Fail("mass_distribution = " + std::to_string(distribution) + " is not a mass distribution");
  }
  const int model = static_cast<int>(o.aero_model);
  if (model < 0 || model >= static_cast<int>(AeroModelNames().size())) {
    Fail("aero_model = " + std::to_string(model) + " is not a Bullet aerodynamic model");
  }
  CheckRange("air_density_kg_per_m3", o.air_density_kg_per_m3, 0.0, false, kInf, false);
  CheckRange("gravity_m_per_s2", o.gravity_m_per_s2, 0.0, false, kInf, false);
}

// ---------------------------------------------------------------------------------------------
// The Bullet world and patch
// ---------------------------------------------------------------------------------------------

struct BulletCloth::Impl {
  // Declaration order = construction order; the destructor tears down in reverse, after the
  // soft body has been taken out of the world.
  std::unique_ptr<btSoftBodyRigidBodyCollisionConfiguration> collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btSoftRigidDynamicsWorld> world;
  btSoftBody* body = nullptr;  // owned; see DestroyBody()
  btSoftBody::Material* material[3] = {nullptr, nullptr, nullptr};  // by LinkKind
  std::vector<LinkKind> link_kinds;  // parallel to body->m_links
  Eigen::VectorXd force_N;           // 3N, applied over the next Step() when pending
  bool force_pending = false;

  explicit Impl(const Options& options) {
    collision_config = std::make_unique<btSoftBodyRigidBodyCollisionConfiguration>();
    dispatcher = std::make_unique<btCollisionDispatcher>(collision_config.get());
    broadphase = std::make_unique<btDbvtBroadphase>();
    solver = std::make_unique<btSequentialImpulseConstraintSolver>();
    world = std::make_unique<btSoftRigidDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                       solver.get(), collision_config.get());
    const btVector3 gravity(0, 0, -options.gravity_m_per_s2);
    world->setGravity(gravity);  // rigid bodies (none here)
    btSoftBodyWorldInfo& info = world->getWorldInfo();
    info.m_gravity = gravity;  // soft bodies read gravity from here
    info.air_density = options.air_density_kg_per_m3;
    info.water_density = 0;  // no medium but air
  }

  ~Impl() {
    DestroyBody();
    world.reset();
    solver.reset();
    broadphase.reset();
    dispatcher.reset();
    collision_config.reset();
  }

  void DestroyBody() {
    if (body == nullptr) return;
    world->removeSoftBody(body);
    delete body;
    body = nullptr;
    link_kinds.clear();
  }
};

BulletCloth::BulletCloth(const Options& options, const Params& params)
    : options_(options), params_(params) {
  CheckOptions(options_);
  CheckParams(params_);
  impl_ = std::make_unique<Impl>(options_);
}

BulletCloth::~BulletCloth() = default;
BulletCloth::BulletCloth(BulletCloth&&) noexcept = default;
BulletCloth& BulletCloth::operator=(BulletCloth&&) noexcept = default;

bool BulletCloth::has_cloth() const { return impl_->body != nullptr; }

void BulletCloth::ResetFlat(double width_m) {
  if (!(width_m > 0.0) || !std::isfinite(width_m)) {
    Fail("cloth width = " + Num(width_m) + " m; expected a finite number > 0");
  }
  Reset(mesh::FlatMesh(options_.grid, width_m, width_m, Eigen::Vector3d::Zero(), 0.0));
}

void BulletCloth::Reset(const Eigen::VectorXd& x) {
  const mesh::Grid& g = options_.grid;
  const int n = g.num_nodes();
  if (x.size() != 6 * n) {
    Fail("reset: state of " + std::to_string(x.size()) + " values, expected 6N = " +
         std::to_string(6 * n) + " for a " + std::to_string(g.n_rows) + "x" +
         std::to_string(g.n_cols) + " mesh");
  }
  for (int i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      Fail("reset: state[" + std::to_string(i) + "] = " + Num(x[i]) + "; expected a finite number");
    }
  }
  const int kul = g.upper_left(), kur = g.upper_right();
  auto kinematic = [&](int k) { return k == kul || k == kur; };

  // The links of the patch, in a fixed order: structural (rows, then columns), shear (both
  // diagonals of every quad), bending (two apart along rows, then columns). A link between the
  // two grasped corners (n_cols = 3 with bending) is left out: both ends are kinematic, and
  // Bullet's velocity solver would compute 0 * inf for it.
  struct Pair {
    int a, b;
    LinkKind kind;
  };
  std::vector<Pair> pairs;
  auto add = [&](int a, int b, LinkKind kind) {
    if (kinematic(a) && kinematic(b)) return;
    pairs.push_back({a, b, kind});
  };
  for (int r = 0; r < g.n_rows; ++r) {
    for (int c = 0; c + 1 < g.n_cols; ++c) add(g.node(r, c), g.node(r, c + 1), LinkKind::kStructural);
  }
  for (int r = 0; r + 1 < g.n_rows; ++r) {
    for (int c = 0; c < g.n_cols; ++c) add(g.node(r, c), g.node(r + 1, c), LinkKind::kStructural);
  }
  if (options_.shear_links) {
    for (int r = 0; r + 1 < g.n_rows; ++r) {
      for (int c = 0; c + 1 < g.n_cols; ++c) {
        add(g.node(r, c), g.node(r + 1, c + 1), LinkKind::kShear);
        add(g.node(r, c + 1), g.node(r + 1, c), LinkKind::kShear);
      }
    }
  }
  if (options_.bending_links) {
    for (int r = 0; r < g.n_rows; ++r) {
      for (int c = 0; c + 2 < g.n_cols; ++c) add(g.node(r, c), g.node(r, c + 2), LinkKind::kBending);
    }
    for (int r = 0; r + 2 < g.n_rows; ++r) {
      for (int c = 0; c < g.n_cols; ++c) add(g.node(r, c), g.node(r + 2, c), LinkKind::kBending);
    }
  }
  auto position = [&](int k) { return Eigen::Vector3d(x[k], x[n + k], x[2 * n + k]); };
  for (const Pair& p : pairs) {
    const double length = (position(p.a) - position(p.b)).norm();
    // Bullet's link solver divides by the squared length; a zero rest length has no direction.
    if (!(length > 1e-9)) {
      Fail("reset: nodes " + std::to_string(p.a) + " and " + std::to_string(p.b) +
           " are linked but " + Num(length) + " m apart; expected linked nodes > 1e-9 m apart");
    }
  }

  Impl& im = *impl_;
  im.DestroyBody();
  im.force_pending = false;

  // Nodes in canonical order: Bullet node k IS canonical node k (no index map anywhere).
  std::vector<btVector3> xs(n);
  for (int k = 0; k < n; ++k) xs[k] = Bt(position(k));
  const std::vector<btScalar> masses(n, params_.mass_kg / n);
  btSoftBody* body = new btSoftBody(&im.world->getWorldInfo(), n, xs.data(), masses.data());
  im.body = body;

  btSoftBody::Config& cfg = body->m_cfg;
  cfg.aeromodel = static_cast<btSoftBody::eAeroModel::_>(options_.aero_model);
  cfg.kDG = params_.drag_coefficient;
  cfg.kLF = params_.lift_coefficient;
  cfg.kDP = 0;   // set by every Step() from damping_per_s and h
  cfg.kMT = 0;   // no pose matching (and no setPose)
  cfg.kPR = 0;   // no pressure, no volume conservation: a cloth
  cfg.kVC = 0;
  cfg.timescale = 1;
  cfg.piterations = options_.position_iterations;
  cfg.viterations = options_.velocity_iterations;
  cfg.diterations = options_.drift_iterations;
  cfg.collisions = 0;  // no contacts (nothing to touch) and no self-collision, as the paper's SOM
  // Only the link solvers: anchors and contact solvers have nothing to do and Bullet's
  // defaults would run them first.
  cfg.m_vsequence.clear();
  cfg.m_vsequence.push_back(btSoftBody::eVSolver::Linear);
  cfg.m_psequence.clear();
  cfg.m_psequence.push_back(btSoftBody::ePSolver::Linear);
  cfg.m_dsequence.clear();
  cfg.m_dsequence.push_back(btSoftBody::ePSolver::Linear);

  // Material 0 (made by the constructor) is the structural one.
  im.material[0] = body->m_materials[0];
  im.material[1] = body->appendMaterial();
  im.material[2] = body->appendMaterial();
  im.link_kinds.clear();
  for (const Pair& p : pairs) {
    body->appendLink(p.a, p.b, im.material[static_cast<int>(p.kind)], false);
    im.link_kinds.push_back(p.kind);
  }
  // Two triangles per quad; they give the nodes their normals and areas for the aerodynamic
  // models (faces are not constraints in Bullet).
  for (int r = 0; r + 1 < g.n_rows; ++r) {
    for (int c = 0; c + 1 < g.n_cols; ++c) {
      body->appendFace(g.node(r, c), g.node(r, c + 1), g.node(r + 1, c + 1), im.material[0]);
      body->appendFace(g.node(r, c), g.node(r + 1, c + 1), g.node(r + 1, c), im.material[0]);
    }
  }
  // The grasped corners are kinematic: zero inverse mass, moved by Step().
  body->setMass(kul, 0);
  body->setMass(kur, 0);
  for (int k = 0; k < n; ++k) body->m_nodes[k].m_v = btVector3(x[3 * n + k], x[4 * n + k], x[5 * n + k]);
  SetParams(params_);  // materials, coefficients, masses

  // Rest lengths, link constants and node areas from the reset positions, now. Bullet would
  // otherwise do it lazily at the next step through updateConstants(), which also re-takes
  // every rest length from the CURRENT positions; the flag is cleared so that never happens
  // later (SetParams uses updateLinkConstants(), which keeps them).
  body->updateConstants();
  body->updateNormals();
  body->m_bUpdateRtCst = false;
  body->setActivationState(DISABLE_DEACTIVATION);
  im.world->addSoftBody(body);
}

void BulletCloth::SetState(const Eigen::VectorXd& x) {
  if (!has_cloth()) Fail("set_state: reset the model first (no cloth yet)");
  const int n = num_nodes();
  if (x.size() != 6 * n) {
    Fail("set_state: state of " + std::to_string(x.size()) + " values, expected 6N = " + std::to_string(6 * n));
  }
  if (!x.allFinite()) Fail("set_state: the state holds a non-finite entry");
  btSoftBody* body = impl_->body;
  for (int k = 0; k < n; ++k) {
    btSoftBody::Node& node = body->m_nodes[k];
    node.m_x = btVector3(x[k], x[n + k], x[2 * n + k]);
    node.m_q = node.m_x;  // the previous position: Bullet's position solvers start from it
    node.m_v = btVector3(x[3 * n + k], x[4 * n + k], x[5 * n + k]);
    node.m_f = btVector3(0, 0, 0);
  }
  body->updateNormals();
  body->updateBounds();
  impl_->force_pending = false;
}

Eigen::VectorXd BulletCloth::State() const {
  Eigen::VectorXd x(6 * num_nodes());
  GetState(x.data());
  return x;
}

void BulletCloth::GetState(double* x) const {
  if (!has_cloth()) Fail("get_state: reset the model first (no cloth yet)");
  const int n = num_nodes();
  const btSoftBody::tNodeArray& nodes = impl_->body->m_nodes;
  for (int k = 0; k < n; ++k) {
    for (int a = 0; a < 3; ++a) {
      x[a * n + k] = nodes[k].m_x[a];
      x[3 * n + a * n + k] = nodes[k].m_v[a];
    }
  }
}

double BulletCloth::BulletDampingFor(double dt_s) const {
  const double h = dt_s / options_.substeps;
  // v <- (1 - kDP) v per internal step = exp(-gamma h) per step.
  return -std::expm1(-params_.damping_per_s * h);
}

void BulletCloth::Step(const mesh::CornerPair& grasp, double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    Fail("step dt_s = " + Num(dt_s) + " s; expected a finite number > 0");
  }
  if (!grasp.left_W.allFinite() || !grasp.right_W.allFinite()) {
    Fail("step: the grasp is not finite: left (" + Num(grasp.left_W.x()) + ", " +
         Num(grasp.left_W.y()) + ", " + Num(grasp.left_W.z()) + "), right (" +
         Num(grasp.right_W.x()) + ", " + Num(grasp.right_W.y()) + ", " + Num(grasp.right_W.z()) +
         ")");
  }
  if (!has_cloth()) Fail("step: reset the model first (no cloth yet)");
  Impl& im = *impl_;
  btSoftBody* body = im.body;
  const int n = num_nodes();
  const int kul = options_.grid.upper_left(), kur = options_.grid.upper_right();
  const int substeps = options_.substeps;
  const double h = dt_s / substeps;
  body->m_cfg.kDP = BulletDampingFor(dt_s);

  btSoftBody::Node& left = body->m_nodes[kul];
  btSoftBody::Node& right = body->m_nodes[kur];
  const btVector3 start_left = left.m_x, start_right = right.m_x;
  const btVector3 end_left = Bt(grasp.left_W), end_right = Bt(grasp.right_W);
  // The matching constant velocity of the straight-line motion.
  const btVector3 v_left = (end_left - start_left) / dt_s;
  const btVector3 v_right = (end_right - start_right) / dt_s;

  for (int i = 1; i <= substeps; ++i) {
    // Bullet integrates x += v h for every node, kinematic ones included, so the corners get
    // the line velocity; the link solvers see them as immovable (zero inverse mass).
    left.m_v = v_left;
    right.m_v = v_right;
    if (im.force_pending) {
      for (int k = 0; k < n; ++k) {
        if (k == kul || k == kur) continue;
        body->addForce(btVector3(im.force_N[k], im.force_N[n + k], im.force_N[2 * n + k]), k);
      }
    }
    // Fixed-step mode with the step itself as the fixed step: m_localTime += h; h / h = 1
    // exactly, so exactly one internal step of h runs, for any h > 0 (the variable-step call
    // stepSimulation(h, 0) would skip an h below machine epsilon).
    const int taken = im.world->stepSimulation(h, 1, h);
    if (taken != 1) {
      Fail("internal error: Bullet took " + std::to_string(taken) +
           " internal steps for one substep of " + Num(h) + " s; expected 1");
    }
    // On the line, exactly: the rounding of x += v h must not accumulate, and the last
    // substep ends exactly at the grasp.
    if (i == substeps) {
      left.m_x = end_left;
      right.m_x = end_right;
    } else {
      const double t = static_cast<double>(i) / substeps;
      left.m_x = start_left + (end_left - start_left) * t;
      right.m_x = start_right + (end_right - start_right) * t;
    }
    // Bullet recomputed their velocity as (x - q)/h (1 - kDP); the corner moves at v.
    left.m_v = v_left;
    right.m_v = v_right;
  }
  im.force_pending = false;
}

void BulletCloth::SetExternalForce(const Eigen::VectorXd& force_N) {
  const int n = num_nodes();
  if (force_N.size() != 3 * n) {
    Fail("set_external_force: " + std::to_string(force_N.size()) + " values, expected 3N = " +
         std::to_string(3 * n));
  }
  for (int i = 0; i < force_N.size(); ++i) {
    if (!std::isfinite(force_N[i])) {
      Fail("set_external_force: force[" + std::to_string(i) + "] = " + Num(force_N[i]) +
           " N; expected a finite number");
    }
  }
  impl_->force_N = force_N;
  impl_->force_pending = true;
}

void BulletCloth::SetParams(const Params& params) {
  CheckParams(params);
  params_ = params;
  btSoftBody* body = impl_->body;
  if (body == nullptr) return;  // applied when the patch is built
  body->m_cfg.kDG = params.drag_coefficient;
  body->m_cfg.kLF = params.lift_coefficient;
  const double stiffness[3] = {params.structural_stiffness, params.shear_stiffness,
                               params.bending_stiffness};
  for (int kind = 0; kind < 3; ++kind) {
    btSoftBody::Material* m = impl_->material[kind];
    m->m_kLST = stiffness[kind];  // the only coefficient Bullet's link solver reads
    m->m_kAST = stiffness[kind];  // area/angular: unused by links, kept equal for clarity
    m->m_kVST = 1;                // volume: unused by a cloth
  }
  // The node masses of the mass distribution on every free node (the grasped corners stay
  // kinematic). Written into m_im directly: btSoftBody::setMass() would flag updateConstants(),
  // which resets every rest length to the current (deformed) length.
  const int n = num_nodes();
  const int kul = options_.grid.upper_left(), kur = options_.grid.upper_right();
  const bool extra = extra_mass_kg_.size() == n;
  const bool area = options_.mass_distribution == MassDistribution::kArea;
  const int n_rows = options_.grid.n_rows, n_cols = options_.grid.n_cols;
  for (int k = 0; k < n; ++k) {
    // An extra point mass (set_node_mass: a hem) adds to the node's own mass; Bullet applies
    // gravity as an acceleration, so it brings its weight as well as its inertia.
    if (k == kul || k == kur) {
      body->m_nodes[k].m_im = 0.0;
    } else if (area) {
      const int r = k / n_cols, c = k % n_cols;
      const double w = (r == 0 || r == n_rows - 1 ? 0.5 : 1.0) * (c == 0 || c == n_cols - 1 ? 0.5 : 1.0);
      const double own = params.mass_kg * w / ((n_rows - 1) * (n_cols - 1));
      body->m_nodes[k].m_im = 1.0 / (own + (extra ? extra_mass_kg_[k] : 0.0));
    } else {
      // The uniform expressions as they always were, so that a uniform cloth keeps its bits.
      body->m_nodes[k].m_im = extra ? 1.0 / (params.mass_kg / n + extra_mass_kg_[k]) : n / params.mass_kg;
    }
  }
  body->updateLinkConstants();  // c0 = (im_a + im_b)/kLST, c1 = rest length^2
}

void BulletCloth::SetExtraNodeMass(const Eigen::VectorXd& extra_kg) {
  if (extra_kg.size() != num_nodes() || !extra_kg.allFinite() || (extra_kg.array() < 0).any()) {
    Fail("extra node masses: expected " + std::to_string(num_nodes()) + " finite values >= 0 kg");
  }
  if ((extra_kg.array() == 0).all()) {
    extra_mass_kg_.resize(0);
  } else {
    extra_mass_kg_ = extra_kg;
  }
  SetParams(params_);
}

std::vector<LinkInfo> BulletCloth::Links() const {
  std::vector<LinkInfo> out;
  if (!has_cloth()) return out;
  const btSoftBody* body = impl_->body;
  const btSoftBody::Node* first = &body->m_nodes[0];
  for (int i = 0; i < body->m_links.size(); ++i) {
    const btSoftBody::Link& l = body->m_links[i];
    LinkInfo info;
    info.node_a = static_cast<int>(l.m_n[0] - first);
    info.node_b = static_cast<int>(l.m_n[1] - first);
    info.kind = impl_->link_kinds[i];
    info.rest_length_m = l.m_rl;
    out.push_back(info);
  }
  return out;
}

double BulletCloth::InverseMass(int k) const {
  if (!has_cloth()) Fail("reset the model first (no cloth yet)");
  if (k < 0 || k >= num_nodes()) {
    Fail("node " + std::to_string(k) + " out of range [0, " + std::to_string(num_nodes()) + ")");
  }
  return impl_->body->m_nodes[k].m_im;
}

}  // namespace clothmpc::bullet_som
