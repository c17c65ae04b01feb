// The grasp the FEM cloth is given: the robot holds the two upper corners with a rigid piece, so
// their distance is fixed (docs/models.md, "A grasp it cannot follow").
#ifndef CLOTHMPC_MODEL_FEM_SOM_RIGID_GRASP_H_
#define CLOTHMPC_MODEL_FEM_SOM_RIGID_GRASP_H_

#include <cmath>

#include <Eigen/Core>

namespace clothmpc::fem_som {

/// Moves `left` and `right` onto the distance `width_m` about their midpoint when their distance
/// differs from it by more than rounding (1e-9 of it); the rigid piece of a simulated run, exact
/// to rounding, is left bit for bit as it is. Returns whether it moved them.
///
/// Why: a measured grasp (the corners of a vision mesh) moves centimetres apart and together
/// with the segmentation's noise. The inextensible cloth can follow neither: stretched, its
/// constraints have no solution; pushed together from a straight top edge, the projection's
/// Newton step is singular (an edge's length does not change to first order across it). Even a
/// width within the projection's tolerance of the piece's is not passed: a grasp 0.1 % narrower
/// still meets the singular step (6 of 300 steps at the iteration limit in RigidGrasp.*).
inline bool HoldGraspWidth(Eigen::Vector3d& left, Eigen::Vector3d& right, double width_m) {
  constexpr double kRounding = 1e-9;
  const Eigen::Vector3d d = right - left;
  const double width = d.norm();
  if (!(width_m > 0 && width > 0) || std::abs(width - width_m) <= kRounding * width_m) return false;
  const Eigen::Vector3d mid = 0.5 * (left + right), half = (0.5 * width_m / width) * d;
  left = mid - half;
  right = mid + half;
  return true;
}

}  // namespace clothmpc::fem_som

#endif  // CLOTHMPC_MODEL_FEM_SOM_RIGID_GRASP_H_
