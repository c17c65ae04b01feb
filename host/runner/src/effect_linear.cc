// get_linear of a linear model wrapped with force effects, so that the controller (COM) and a
// linear B-SOM predict with the effects. The effects' forces are linearised at the reset
// state x0 (world): F(x) ≈ F0 + J (x − x0), J by central differences (the force hooks are
// pure functions of the state). How a force enters one step of the model, x1 += G F, is
// measured on the model itself (one step per unit force from x0, then a reset back to x0), so
// any linear model plug-in works. In the local frame L0 of x0's upper corners (abi.h: the
// matrices are local), with R the per-node rotation R_WL0 of a state or force:
//   A' = A + Rᵀ G J R,   f' = f + Rᵀ G (F0 − J x0) / Ts.
// Gravity-like loads (hem mass, sag) are world-fixed; the controller's frame turns with the
// corner line, so they are exact while the corner line stays horizontal. Actuation and sensing
// effects (delay, compliance, latency) would need extra states: get_linear refuses them unless
// they are at zero magnitude, found by probing them (the B-SOM and the COM then predict
// exactly as without them).
#include <Eigen/Dense>

#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "effect_stack.h"

namespace clothmpc::runner {
namespace {

// Step of the central differences [m, m/s]: the forces are at most quadratic in the state,
// so the error is O(h²) of their curvature (drag: c2 h ≈ 1e-6 c2).
constexpr double kStep = 1e-6;

// The per-node rotation of `blocks` coordinate blocks of N: (R v)[a N + k] = Σ_b R_ab v[b N + k].
Eigen::MatrixXd BlockRotation(const Eigen::Matrix3d& R, int n, int blocks) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(3 * blocks * n, 3 * blocks * n);
  for (int g = 0; g < blocks; ++g) {
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        for (int k = 0; k < n; ++k) out((3 * g + a) * n + k, (3 * g + b) * n + k) = R(a, b);
      }
    }
  }
  return out;
}

}  // namespace

void EffectStack::RequireIdentityHooks() {
  const clothmpc_cloth_view initial = View(initial_, 0.0);
  const int ul = n_ - base_->n_cols(), ur = n_ - 1;
  const double ts = base_->info().ts_s > 0 ? base_->info().ts_s : 0.02;
  for (auto& e : effects_) {
    bool identity = true;
    if (e->Has(CLOTHMPC_EFFECT_GRASP)) {
      // Three distinct commands, not on a line in time (a compliance sees an acceleration).
      for (int j = 1; j <= 3 && identity; ++j) {
        clothmpc_grasp g{};
        g.struct_size = sizeof(g);
        for (int a = 0; a < 3; ++a) {
          g.left_W[a] = initial_[a * n_ + ul] + 1e-3 * j * j * (a + 1);
          g.right_W[a] = initial_[a * n_ + ur] - 2e-3 * j * (a + 1);
        }
        const clothmpc_grasp out = e->TransformGrasp(g, j * ts);
        for (int a = 0; a < 3; ++a) {
          identity = identity && out.left_W[a] == g.left_W[a] && out.right_W[a] == g.right_W[a];
        }
      }
    }
    if (e->Has(CLOTHMPC_EFFECT_OUTPUT)) {
      Eigen::VectorXd x = initial_;
      for (int j = 1; j <= 3 && identity; ++j) {
        x.array() += 1e-3 * j;
        e->TransformOutput(View(x, j * ts), work_);
        identity = work_ == x;
      }
    }
    e->Reset(initial);  // the probes are forgotten
    if (!identity) {
      throw RuntimeError(e->name() +
                         " changes the model's grasp or output, which its linear matrices "
                         "x+ = A x + B u + Ts f cannot hold; use it on a nonlinear model, or "
                         "at zero magnitude");
    }
  }
}

loader::ModelComponent::Linear EffectStack::Linearise() {
  loader::ModelComponent::Linear lin = base_->GetLinear();
  if (has_grasp_ || has_output_) RequireIdentityHooks();
  if (!has_force_) return lin;
  const Eigen::Index ns = 6 * n_, nf = 3 * n_;
  Eigen::VectorXd f0 = Eigen::VectorXd::Zero(nf);
  EffectForces(initial_, 0.0, f0);
  Eigen::MatrixXd J(nf, ns);
  Eigen::VectorXd x = initial_, fp(nf), fm(nf);
  for (Eigen::Index j = 0; j < ns; ++j) {
    x[j] = initial_[j] + kStep;
    fp.setZero();
    EffectForces(x, 0.0, fp);
    x[j] = initial_[j] - kStep;
    fm.setZero();
    EffectForces(x, 0.0, fm);
    x[j] = initial_[j];
    J.col(j) = (fp - fm) / (2 * kStep);
  }
  // Zero-magnitude effects leave the matrices bit-identical.
  if ((f0.array() == 0.0).all() && (J.array() == 0.0).all()) return lin;

  // G: the response of one step from x0 (the corners held) to a unit force on each coordinate.
  const int ul = n_ - base_->n_cols(), ur = n_ - 1;
  clothmpc_grasp hold{};
  hold.struct_size = sizeof(hold);
  for (int a = 0; a < 3; ++a) {
    hold.left_W[a] = initial_[a * n_ + ul];
    hold.right_W[a] = initial_[a * n_ + ur];
  }
  const double ts = lin.ts_s > 0 ? lin.ts_s : base_->info().ts_s;
  base_->Reset(initial_);
  base_->Step(hold, ts);
  const Eigen::VectorXd free_step = base_->State();
  Eigen::MatrixXd G(ns, nf);
  Eigen::VectorXd unit = Eigen::VectorXd::Zero(nf);
  for (Eigen::Index j = 0; j < nf; ++j) {
    unit[j] = 1.0;
    base_->Reset(initial_);
    base_->SetExternalForce(unit);
    base_->Step(hold, ts);
    G.col(j) = base_->State() - free_step;
    unit[j] = 0.0;
  }
  base_->Reset(initial_);  // the state the caller reset to

  const mesh::CornerPair corners{mesh::NodePosition(initial_, n_, ul),
                                 mesh::NodePosition(initial_, n_, ur)};
  const Eigen::Matrix3d R_WL = mesh::LocalFrame(corners);
  const Eigen::MatrixXd R6 = BlockRotation(R_WL, n_, 2);
  const Eigen::MatrixXd GJ = G * J;
  lin.A += R6.transpose() * GJ * R6;
  lin.f += R6.transpose() * (G * (f0 - J * initial_)) / ts;
  return lin;
}

void EffectStack::GetLinear(clothmpc_linear_model& out) {
  RequireReset("get_linear");
  if (!linear_) {
    if (stepped_ && (has_force_ || has_grasp_ || has_output_)) {
      throw RuntimeError("after a step: the effects are linearised at the reset "
                         "state; call get_linear right after reset");
    }
    linear_ = Linearise();
  }
  const loader::ModelComponent::Linear& lin = *linear_;
  if (out.A == nullptr || out.B == nullptr || out.f == nullptr || out.C == nullptr) {
    throw RuntimeError("A, B, f and C must all point at host buffers");
  }
  Eigen::Map<Eigen::MatrixXd>(out.A, lin.A.rows(), lin.A.cols()) = lin.A;
  Eigen::Map<Eigen::MatrixXd>(out.B, lin.B.rows(), lin.B.cols()) = lin.B;
  Eigen::Map<Eigen::VectorXd>(out.f, lin.f.size()) = lin.f;
  Eigen::Map<Eigen::MatrixXd>(out.C, lin.C.rows(), lin.C.cols()) = lin.C;
  out.ts_s = lin.ts_s;
}

}  // namespace clothmpc::runner
