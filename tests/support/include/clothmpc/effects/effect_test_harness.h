// For the effect plug-ins' unit tests only: loads a built effect plug-in through the host's
// loader (so every call crosses the C ABI as in a run) and offers the cloth states the tests
// use. Tests link clothmpc::effect_test_harness (tests/support).
#ifndef CLOTHMPC_EFFECTS_EFFECT_TEST_HARNESS_H_
#define CLOTHMPC_EFFECTS_EFFECT_TEST_HARNESS_H_

#include <memory>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/loader/components.h"
#include "clothmpc/loader/registry.h"
#include "clothmpc/mesh/mesh.h"

namespace clothmpc::effects::testing {

/// An effect created from `entry` with the context of a `rows` x `cols` model at `ts_s`.
inline std::unique_ptr<loader::EffectComponent> MakeEffect(const std::string& plugin_file,
                                                           nlohmann::json entry, int rows,
                                                           int cols, double ts_s = 0.02,
                                                           nlohmann::json extra_context = {}) {
  auto plugin = loader::LoadPluginFile(plugin_file);
  entry["plugin"] = plugin->name;
  nlohmann::json context = {{"ts_s", ts_s}, {"n_rows", rows}, {"n_cols", cols}, {"seed", 0},
                            {"role", "test"}, {"cloth_mass_kg", 0.0}};
  for (auto it = extra_context.begin(); it != extra_context.end(); ++it) context[it.key()] = it.value();
  return std::make_unique<loader::EffectComponent>(plugin, entry, context);
}

/// A view of `state` (6N) of a rows x cols mesh at t_s; `state` must outlive it.
inline clothmpc_cloth_view View(const Eigen::VectorXd& state, int rows, int cols, double t_s = 0) {
  clothmpc_cloth_view v{};
  v.struct_size = sizeof(v);
  v.n_rows = rows;
  v.n_cols = cols;
  v.state = state.data();
  v.t_s = t_s;
  return v;
}

/// The flat vertical cloth (x–z plane, normal ±y) of width w and height h, centred at 0.
inline Eigen::VectorXd Flat(int rows, int cols, double w, double h) {
  return mesh::FlatMesh({rows, cols}, w, h, Eigen::Vector3d::Zero(), 0.0);
}

inline clothmpc_grasp Grasp(const Eigen::Vector3d& left, const Eigen::Vector3d& right) {
  clothmpc_grasp g{};
  g.struct_size = sizeof(g);
  for (int a = 0; a < 3; ++a) {
    g.left_W[a] = left[a];
    g.right_W[a] = right[a];
  }
  return g;
}

/// The force of `effect` (3N) on `state`.
inline Eigen::VectorXd Force(loader::EffectComponent& effect, const Eigen::VectorXd& state,
                             int rows, int cols, double t_s = 0) {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * rows * cols);
  effect.AddForce(View(state, rows, cols, t_s), f);
  return f;
}

/// The total force (Σ over nodes) of a 3N force vector.
inline Eigen::Vector3d Total(const Eigen::VectorXd& f) {
  const Eigen::Index n = f.size() / 3;
  return {f.head(n).sum(), f.segment(n, n).sum(), f.tail(n).sum()};
}

}  // namespace clothmpc::effects::testing

#endif  // CLOTHMPC_EFFECTS_EFFECT_TEST_HARNESS_H_
