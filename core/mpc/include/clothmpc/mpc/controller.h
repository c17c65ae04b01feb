// The MPC of the paper around one CornerProblem: local cloth frame in, absolute world corner
// sequence out (docs/method.md §1.6, §2.2, §2.3). Stateless between steps except for the warm
// start, so it can live on the optimiser thread while the control loop plays sequences.
#ifndef CLOTHMPC_MPC_CONTROLLER_H_
#define CLOTHMPC_MPC_CONTROLLER_H_

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/mpc/problem.h"

namespace clothmpc::mpc {

/// The decision variables: the paper's per-step corner displacements (with the rigid link as
/// an equality when on), or clothmpc's TCP-pose variables (link by construction).
enum class Parametrisation { kCorners, kTcpPose };

enum class WarmStart {
  kShifted,   ///< previous solution shifted by one step, rotated into the new local frame
  kReference  ///< the authors' guess: reference increments (docs/method.md §2.1)
};

/// What the control loop hands the optimiser at step k (the RT node's OptiData).
struct PlanRequest {
  Eigen::VectorXd x_com_W;          ///< COM-size state estimate, world frame
  mesh::CornerPair command_W;       ///< current absolute corner command u_abs
  Vec6 u_prev_local = Vec6::Zero(); ///< last applied displacement, in its own local frame
  std::vector<Vec6> window_W;       ///< reference rows k..k+Hp (world, interleaved)
  int step = 0;                     ///< control step k the request was made at
};

/// A solved horizon: Hp absolute corner positions (world) and the local inputs they came from.
struct Sequence {
  std::vector<mesh::CornerPair> absolute_W;
  std::vector<Vec6> inputs_local;
  int id = -1;        ///< solve counter
  int made_at_step = 0;
};

class Controller {
 public:
  Controller(const LinearModel& com, const ProblemOptions& options, WarmStart warm_start,
             Parametrisation parametrisation = Parametrisation::kCorners);

  /// Rotates the request into the local frame of its command, updates the problem and returns
  /// its C view. Pointers in the view stay valid until the next Prepare.
  clothmpc_problem Prepare(const PlanRequest& request, double time_limit_s,
                           int32_t (*should_stop)(void*) = nullptr, void* stop_user = nullptr);

  /// Turns a solution w of the last prepared problem into a sequence and keeps it for the next
  /// warm start (opti node: U(0) = u_bef + R Δ_0, U(i) = U(i-1) + R Δ_i).
  Sequence Accept(const double* w);

  /// Forgets the warm start (e.g. after a failed solve).
  void ResetWarmStart() { have_previous_ = false; }

  const MpcProblem& problem() const { return *problem_; }
  const Eigen::Matrix3d& R_WL() const { return R_WL_; }
  int horizon() const { return horizon_; }

 private:
  std::unique_ptr<MpcProblem> problem_;
  int horizon_;
  WarmStart warm_start_;
  int num_nodes_;
  Eigen::Matrix3d R_WL_ = Eigen::Matrix3d::Identity();
  mesh::CornerPair command_W_;
  Eigen::VectorXd guess_;
  bool have_previous_ = false;
  Eigen::VectorXd previous_w_;
  Eigen::Matrix3d previous_R_WL_ = Eigen::Matrix3d::Identity();
  int solves_ = 0;
  int step_ = 0;
};

}  // namespace clothmpc::mpc

#endif  // CLOTHMPC_MPC_CONTROLLER_H_
