// model/rigid_sheet: a third-party cloth that moves rigidly with the grasped corners' midpoint
// and yaw (velocities by finite differences), written against the installed SDK and kit only.
#include <clothmpc/kit/grid_model.h>

namespace sdk = clothmpc::sdk;

const sdk::OptionTable& Table() {  // the options, written once: schema and checks
  static const sdk::OptionTable t = sdk::OptionTable("model/rigid_sheet")
      .Integer("n_rows", 4, "nodes per column").Min(2).Integer("n_cols", 4, "nodes per row").Min(2);
  return t;
}

struct RigidSheet final : clothmpc::kit::GridModel {
  RigidSheet(const nlohmann::json& config, const sdk::Context& c) : GridModel({Table(), config}, c) {}
  void Step(const clothmpc_grasp& g, double dt_s) override {
    const int n = num_nodes(), l = n - n_cols_, r = n - 1;  // the upper corners
    const double yaw = std::atan2(g.right_W[1] - g.left_W[1], g.right_W[0] - g.left_W[0]) -
                       std::atan2(P(r, 1) - P(l, 1), P(r, 0) - P(l, 0));
    const double c = std::cos(yaw), s = std::sin(yaw);
    double om[3], nm[3];  // old and new midpoint of the corner line
    for (int a = 0; a < 3; ++a) om[a] = (P(l, a) + P(r, a)) / 2, nm[a] = (g.left_W[a] + g.right_W[a]) / 2;
    for (int k = 0; k < n; ++k) {
      const double rx = P(k, 0) - om[0], ry = P(k, 1) - om[1];
      const double q[3] = {nm[0] + c * rx - s * ry, nm[1] + s * rx + c * ry, nm[2] + (P(k, 2) - om[2])};
      for (int a = 0; a < 3; ++a) x_[3 * n + a * n + k] = (q[a] - P(k, a)) / dt_s, x_[a * n + k] = q[a];
    }
  }
};

CLOTHMPC_EXPORT_MODEL(RigidSheet, "model/rigid_sheet", "1.0.0",
                      "third-party example: a cloth that moves rigidly with its grasp", Table().schema_text())
