// Checks and conversions of clothmpc_measurement shared by the observer plug-ins.
#ifndef CLOTHMPC_OBSERVERS_MEASUREMENT_H_
#define CLOTHMPC_OBSERVERS_MEASUREMENT_H_

#include <cmath>
#include <cstddef>
#include <string>

#include <Eigen/Core>

#include "clothmpc/sdk/abi.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::observers {

/// Returns the number of nodes of `m` (0 when a dimension is not positive).
inline int NumNodes(const clothmpc_measurement& m) {
  return m.n_rows > 0 && m.n_cols > 0 ? m.n_rows * m.n_cols : 0;
}

/// Returns true when `m` can be used: a mesh of at least min_side x min_side nodes, finite
/// capture time, position buffer present and finite, and (when has_velocity) the velocity
/// buffer present and finite. Otherwise writes the reason into *why (when not null).
inline bool IsUsable(const clothmpc_measurement& m, int min_side, std::string* why) {
  auto fail = [&](const std::string& reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  if (m.n_rows < min_side || m.n_cols < min_side) {
    return fail("mesh " + std::to_string(m.n_rows) + "x" + std::to_string(m.n_cols) +
                " is smaller than " + std::to_string(min_side) + "x" + std::to_string(min_side));
  }
  if (!std::isfinite(m.capture_time_s)) return fail("capture time is not finite");
  const size_t n3 = 3 * static_cast<size_t>(NumNodes(m));
  if (m.positions == nullptr) return fail("no position buffer");
  for (size_t i = 0; i < n3; ++i) {
    if (!std::isfinite(m.positions[i])) {
      return fail("position " + std::to_string(i) + " is not finite");
    }
  }
  if (m.has_velocity) {
    if (m.velocities == nullptr) return fail("has_velocity is set but there is no velocity buffer");
    for (size_t i = 0; i < n3; ++i) {
      if (!std::isfinite(m.velocities[i])) {
        return fail("velocity " + std::to_string(i) + " is not finite");
      }
    }
  }
  return true;
}

/// Returns the 6N state [positions; velocities] of `m`; the velocities are zero when the
/// measurement carries none. @pre IsUsable(m, ...).
inline Eigen::VectorXd StateOf(const clothmpc_measurement& m) {
  const Eigen::Index n3 = 3 * static_cast<Eigen::Index>(NumNodes(m));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * n3);
  x.head(n3) = Eigen::Map<const Eigen::VectorXd>(m.positions, n3);
  if (m.has_velocity) x.tail(n3) = Eigen::Map<const Eigen::VectorXd>(m.velocities, n3);
  return x;
}

/// Writes a measurement shaped like `like` (times, size, frame) with the given positions and
/// velocities (3N each) into the caller-owned buffers of `out`; has_velocity is set.
/// @throws sdk::Error when a buffer is missing or smaller than N nodes (a host bug).
inline void WriteMeasurement(const clothmpc_measurement& like, const Eigen::VectorXd& positions,
                             const Eigen::VectorXd& velocities, clothmpc_measurement* out) {
  const int n = NumNodes(like);
  if (out->positions == nullptr || out->velocities == nullptr) {
    throw sdk::Error("the filtered measurement has no position or velocity buffer");
  }
  if (out->capacity_nodes < static_cast<uint32_t>(n)) {
    throw sdk::Error("the filtered measurement holds " +
                     std::to_string(out->capacity_nodes) + " nodes, the measurement has " +
                     std::to_string(n));
  }
  out->capture_time_s = like.capture_time_s;
  out->delivery_time_s = like.delivery_time_s;
  out->n_rows = like.n_rows;
  out->n_cols = like.n_cols;
  out->frame = like.frame;
  out->has_velocity = 1;
  Eigen::Map<Eigen::VectorXd>(out->positions, 3 * n) = positions;
  Eigen::Map<Eigen::VectorXd>(out->velocities, 3 * n) = velocities;
}

}  // namespace clothmpc::observers

#endif  // CLOTHMPC_OBSERVERS_MEASUREMENT_H_
