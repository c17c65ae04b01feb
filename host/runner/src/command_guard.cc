#include "clothmpc/runner/command_guard.h"

#include <algorithm>
#include <string>
#include <utility>

#include "clothmpc/common/error.h"
#include "clothmpc/config/schema.h"

namespace clothmpc::runner {

GuardedCommand GuardCommand(const mesh::CornerPair& from, const mesh::CornerPair& proposed, double max_step_m,
                            const Workspace& box) {
  GuardedCommand out;
  out.corners = proposed;
  mesh::CornerPair& next = out.corners;
  if (!next.left_W.allFinite() || !next.right_W.allFinite()) next = from;
  const Eigen::Matrix3d R_WL = mesh::LocalFrame(from);
  const double ub = max_step_m;
  for (Eigen::Vector3d* corner : {&next.left_W, &next.right_W}) {
    const Eigen::Vector3d& start = corner == &next.left_W ? from.left_W : from.right_W;
    const Eigen::Vector3d d = R_WL.transpose() * (*corner - start);
    *corner = start + R_WL * d.cwiseMax(-ub).cwiseMin(ub);
    const Eigen::Vector3d step = *corner - start;
    double scale = 1.0;
    for (int a = 0; a < 3; ++a) {
      if (start[a] + step[a] > box.max_m[a]) scale = std::min(scale, (box.max_m[a] - start[a]) / step[a]);
      if (start[a] + step[a] < box.min_m[a]) scale = std::min(scale, (box.min_m[a] - start[a]) / step[a]);
    }
    if (scale < 1.0) {
      *corner = start + std::max(0.0, scale) * step;
      out.workspace_clamped = true;
    }
  }
  return out;
}

void SetUpperCornersToCommand(Eigen::VectorXd& x_com_W, const mesh::Grid& com_grid, const mesh::CornerPair& command,
                              bool estimator) {
  constexpr double kRoundingM = 1e-9;  // the B-SOM's bring-forward, to rounding
  const int n = com_grid.num_nodes();
  for (const auto& [node, p] : {std::pair<int, Eigen::Vector3d>{com_grid.upper_left(), command.left_W},
                                std::pair<int, Eigen::Vector3d>{com_grid.upper_right(), command.right_W}}) {
    const Eigen::Vector3d seen(x_com_W[node], x_com_W[n + node], x_com_W[2 * n + node]);
    if (estimator && (seen - p).lpNorm<Eigen::Infinity>() <= kRoundingM) continue;
    for (int a = 0; a < 3; ++a) x_com_W[a * n + node] = p[a];
  }
}

Workspace ReadWorkspace(const WorkspaceSpec& spec, const config::Document& doc, const mesh::CornerPair& start) {
  Workspace box;
  if (!spec.enabled) return box;
  box.min_m = spec.min_m;
  box.max_m = spec.max_m;
  for (const Eigen::Vector3d& c : {start.left_W, start.right_W}) {
    if ((c.array() < box.min_m.array()).any() || (c.array() > box.max_m.array()).any()) {
      throw InputError(config::FormatIssue(
          doc, "/controller/workspace", spec.text,
          "the start of the reference puts an upper corner at [" + std::to_string(c[0]) + ", " +
              std::to_string(c[1]) + ", " + std::to_string(c[2]) + "] m, outside the box"));
    }
  }
  return box;
}

}  // namespace clothmpc::runner
