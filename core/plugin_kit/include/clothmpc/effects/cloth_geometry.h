// Geometry of the cloth mesh that the force effects share: node positions and velocities of
// a 6N state, the node normals, each node's share of the area, and the normal-pressure law of
// a thin plate in air (drag, wind). State layout (abi.h): [px; py; pz; vx; vy; vz], blocks of
// N, node k = r n_cols + c, r from the bottom edge.
#ifndef CLOTHMPC_EFFECTS_CLOTH_GEOMETRY_H_
#define CLOTHMPC_EFFECTS_CLOTH_GEOMETRY_H_

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "clothmpc/sdk/abi.h"
#include "clothmpc/sdk/error.h"

namespace clothmpc::effects {

struct Mesh {
  int n_rows = 0, n_cols = 0;
  int num_nodes() const { return n_rows * n_cols; }
  int node(int r, int c) const { return r * n_cols + c; }
};

inline Mesh MeshOf(const clothmpc_cloth_view& v) { return {v.n_rows, v.n_cols}; }

inline Eigen::Vector3d Position(const double* x, int n, int k) {
  return {x[k], x[n + k], x[2 * n + k]};
}
inline Eigen::Vector3d Velocity(const double* x, int n, int k) {
  return {x[3 * n + k], x[4 * n + k], x[5 * n + k]};
}
inline void Add(double* f, int n, int k, const Eigen::Vector3d& F) {
  f[k] += F.x();
  f[n + k] += F.y();
  f[2 * n + k] += F.z();
}

/// The unnormalised normal of node (r, c): the cross product of the row tangent (towards
/// higher columns) and the column tangent (towards higher rows), central differences inside,
/// one-sided on the edges (the normal of the local surface patch).
inline Eigen::Vector3d NodeNormal(const double* x, const Mesh& m, int r, int c) {
  const int n = m.num_nodes();
  const Eigen::Vector3d t_row = Position(x, n, m.node(r, std::min(c + 1, m.n_cols - 1))) -
                                Position(x, n, m.node(r, std::max(c - 1, 0)));
  const Eigen::Vector3d t_col = Position(x, n, m.node(std::min(r + 1, m.n_rows - 1), c)) -
                                Position(x, n, m.node(std::max(r - 1, 0), c));
  return t_row.cross(t_col);
}

/// Each node's share of the cloth's area [m²]: every quad's area (½ |d1 × d2|, exact for a
/// plane quad) split equally between its 4 nodes. Sums to the cloth's area.
inline std::vector<double> NodeAreas(const double* x, const Mesh& m) {
  const int n = m.num_nodes();
  std::vector<double> a(static_cast<size_t>(n), 0.0);
  for (int r = 0; r + 1 < m.n_rows; ++r) {
    for (int c = 0; c + 1 < m.n_cols; ++c) {
      const int k00 = m.node(r, c), k01 = m.node(r, c + 1), k10 = m.node(r + 1, c),
                k11 = m.node(r + 1, c + 1);
      const Eigen::Vector3d d1 = Position(x, n, k11) - Position(x, n, k00);
      const Eigen::Vector3d d2 = Position(x, n, k10) - Position(x, n, k01);
      const double quarter = 0.125 * d1.cross(d2).norm();
      for (int k : {k00, k01, k10, k11}) a[static_cast<size_t>(k)] += quarter;
    }
  }
  return a;
}

/// Adds the normal pressure of a thin plate moving through air of velocity `air` (world) to
/// `force` (3N): F_i = −A_i (c1 v_n + c2 |v_n| v_n) n_i, v_n = (v_i − air)·n_i, n_i the unit
/// node normal (Hoerner, Fluid-Dynamic Drag, ch. 3: a plate's drag is normal to it; c1 is a
/// linear, viscous-like term, c2 = ½ ρ C_d the quadratic pressure drag). The law is the same
/// for either orientation of n. Nodes with a degenerate normal get nothing.
inline void AddNormalPressure(const clothmpc_cloth_view& v, const std::vector<double>& areas,
                              const Eigen::Vector3d& air, double c1, double c2, double* force) {
  const Mesh m = MeshOf(v);
  const int n = m.num_nodes();
  for (int r = 0; r < m.n_rows; ++r) {
    for (int c = 0; c < m.n_cols; ++c) {
      const int k = m.node(r, c);
      const Eigen::Vector3d nn = NodeNormal(v.state, m, r, c);
      const double len = nn.norm();
      if (!(len > 1e-12)) continue;
      const Eigen::Vector3d unit = nn / len;
      const double vn = (Velocity(v.state, n, k) - air).dot(unit);
      Add(force, n, k, -areas[static_cast<size_t>(k)] * (c1 * vn + c2 * std::abs(vn) * vn) * unit);
    }
  }
}

/// The node areas of the reset (rest) mesh, which the normal-pressure effects (drag, wind) hold
/// between reset and every force: the areas stay those of the rest shape, the normals are the
/// current ones.
class RestAreas {
 public:
  void Reset(const clothmpc_cloth_view& initial) {
    areas_ = NodeAreas(initial.state, MeshOf(initial));
  }
  /// The areas for a force on `cloth`. @throws sdk::Error "<effect>: force before reset ..."
  /// when no reset gave the areas of this mesh.
  const std::vector<double>& For(const clothmpc_cloth_view& cloth,
                                 const std::string& effect) const {
    if (areas_.size() != static_cast<size_t>(cloth.n_rows * cloth.n_cols)) {
      throw sdk::Error(effect + ": force before reset (the node areas come from the initial "
                                "state)");
    }
    return areas_;
  }

 private:
  std::vector<double> areas_;
};

}  // namespace clothmpc::effects

#endif  // CLOTHMPC_EFFECTS_CLOTH_GEOMETRY_H_
