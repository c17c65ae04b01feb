// The command guard of the closed loop: whatever a sequence asks, the corners commanded at one
// step move at most max_step_m per axis of the local frame and stay in the workspace box.
#ifndef CLOTHMPC_RUNNER_COMMAND_GUARD_H_
#define CLOTHMPC_RUNNER_COMMAND_GUARD_H_

#include <limits>

#include <Eigen/Core>

#include "clothmpc/config/config.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/runner/experiment_spec.h"

namespace clothmpc::runner {

/// /controller/workspace: the box [m] every commanded corner stays in (world frame; the
/// default is no box).
struct Workspace {
  Eigen::Vector3d min_m = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  Eigen::Vector3d max_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
};

/// The corners to command and whether the box shortened the step.
struct GuardedCommand {
  mesh::CornerPair corners;
  bool workspace_clamped = false;
};

/// The command for one step from the last one `from` towards `proposed`: a non-finite corner
/// holds `from`; each corner's step is clamped to ±max_step_m per axis of the local frame of
/// `from` (the arm's velocity bound v_max of paper Sec. III-B, "System constraints", kept
/// whatever the sequence: a late absolute sequence can jump), then shortened along its own
/// direction until it is inside `box`, the workspace 𝕌 (`from` is inside, so both bounds hold;
/// clamping each world axis could break the local one). A pure function.
GuardedCommand GuardCommand(const mesh::CornerPair& from, const mesh::CornerPair& proposed, double max_step_m,
                            const Workspace& box);

/// The COM state the MPC plans from, with its upper corners at `command`: they are the COM's
/// input, held there by the gripper; the MPC's displacements start there and the rigid link is
/// kept there (the link rows take the corner distance of x_0). With a filter or no observer
/// (`estimator` false) the measured corners lag the command on a real arm (the MPC would add
/// displacements to a command already ahead): always set. A B-SOM (`estimator`) holds them at
/// the command after each step and a sample it brings forward ends there to rounding, left as
/// it is below 1 nm (so those runs stay bit for bit); a sample it blends without bringing it
/// forward moves them by W_V times the vision's error, and planned from there the commanded
/// corners broke the link by up to 1.5 cm (docs/architecture.md, step 7): set.
void SetUpperCornersToCommand(Eigen::VectorXd& x_com_W, const mesh::Grid& com_grid, const mesh::CornerPair& command,
                              bool estimator);

/// The box of /controller/workspace (`spec`; not enabled: no box), checked to hold `start`.
/// `doc` only names where the box was written. @throws InputError naming /controller/workspace
/// when a start corner is outside the box.
Workspace ReadWorkspace(const WorkspaceSpec& spec, const config::Document& doc, const mesh::CornerPair& start);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_COMMAND_GUARD_H_
