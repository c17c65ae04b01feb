// model/rigid_sheet: a third-party cloth model that does not deform. Every node keeps its
// offset from the grasped corners' midpoint, turning with the corner line's yaw; velocities
// are finite differences. Written against the installed clothmpc SDK only.
#include <cmath>
#include <vector>

#include <clothmpc/sdk/plugin.h>

namespace {

using clothmpc::sdk::Error;

class RigidSheet final : public clothmpc::sdk::Model {
 public:
  RigidSheet(const nlohmann::json& config, const clothmpc::sdk::Context& context)
      : n_rows_(config.value("n_rows", 4)), n_cols_(config.value("n_cols", 4)), ts_(context.ts_s) {
    if (n_rows_ < 2 || n_cols_ < 2) throw Error("model/rigid_sheet: n_rows and n_cols must be >= 2");
    if (ts_ <= 0) throw Error("model/rigid_sheet: the context has no Ts");
    state_.assign(6 * num_nodes(), 0.0);
  }
  int n_rows() const override { return n_rows_; }
  int n_cols() const override { return n_cols_; }
  double ts_s() const override { return ts_; }

  void Reset(const double* state) override { state_.assign(state, state + 6 * num_nodes()); }
  void GetState(double* state) const override {
    for (size_t i = 0; i < state_.size(); ++i) state[i] = state_[i];
  }

  void Step(const clothmpc_grasp& g, double dt_s) override {
    const int n = num_nodes(), ul = n - n_cols_, ur = n - 1;
    // Old and new midpoint and yaw of the corner line.
    const double om[3] = {(P(ul, 0) + P(ur, 0)) / 2, (P(ul, 1) + P(ur, 1)) / 2, (P(ul, 2) + P(ur, 2)) / 2};
    const double nm[3] = {(g.left_W[0] + g.right_W[0]) / 2, (g.left_W[1] + g.right_W[1]) / 2,
                          (g.left_W[2] + g.right_W[2]) / 2};
    const double dyaw = std::atan2(g.right_W[1] - g.left_W[1], g.right_W[0] - g.left_W[0]) -
                        std::atan2(P(ur, 1) - P(ul, 1), P(ur, 0) - P(ul, 0));
    const double c = std::cos(dyaw), s = std::sin(dyaw);
    for (int k = 0; k < n; ++k) {
      const double rx = P(k, 0) - om[0], ry = P(k, 1) - om[1], rz = P(k, 2) - om[2];
      const double p[3] = {nm[0] + c * rx - s * ry, nm[1] + s * rx + c * ry, nm[2] + rz};
      for (int a = 0; a < 3; ++a) {
        state_[3 * n + a * n + k] = (p[a] - P(k, a)) / dt_s;
        state_[a * n + k] = p[a];
      }
    }
  }

 private:
  double P(int k, int axis) const { return state_[axis * num_nodes() + k]; }
  int n_rows_, n_cols_;
  double ts_;
  std::vector<double> state_;
};

}  // namespace

CLOTHMPC_EXPORT_MODEL(RigidSheet, "model/rigid_sheet", "1.0.0",
                      "third-party example: a cloth that moves rigidly with its grasp",
                      R"json({"type": "object", "properties": {
  "n_rows": {"type": "integer", "minimum": 2, "default": 4},
  "n_cols": {"type": "integer", "minimum": 2, "default": 4}
}})json")
