// bench_effects: the cost of the host's effect wrapper (host/runner effect_model.h) on one model
// step: the plain model, the model wrapped with one zero-magnitude effect, with all nine at zero,
// and with an active drag (forces computed and handed to the model every step). The grasp
// moves every step (a small sine), as in a run.
#include <benchmark/benchmark.h>

#include <cmath>

#include "clothmpc/loader/registry.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/runner/effect_model.h"

namespace {

using nlohmann::json;
namespace cl = clothmpc;

const cl::loader::Registry& Plugins() {
  static const cl::loader::Registry registry = [] {
    cl::loader::Registry r;
    r.Scan(cl::loader::SearchPath());
    return r;
  }();
  return registry;
}

json Effects(int which) {
  switch (which) {
    case 0: return nullptr;
    case 1: return json::parse(R"([{"plugin": "effect/drag"}])");
    case 2:
      return json::parse(R"([{"plugin": "effect/drag"}, {"plugin": "effect/wind", "drag_coefficient": 0},
        {"plugin": "effect/actuation_delay"}, {"plugin": "effect/sensor_latency"}, {"plugin": "effect/hem_mass"},
        {"plugin": "effect/bending"}, {"plugin": "effect/shear"}, {"plugin": "effect/sag_offset"},
        {"plugin": "effect/gripper_compliance"}])");
    default: return json::parse(R"([{"plugin": "effect/drag", "quadratic_n_s2_per_m4": 0.72}])");
  }
}

void Step(benchmark::State& state, json model) {
  const int which = static_cast<int>(state.range(0));
  if (which > 0) model["effects"] = Effects(which);
  // A linear model has no node masses: the hem (point masses with inertia) is the SOMs' only.
  if (model["plugin"] == "model/linear_com" && which == 2) {
    json kept = json::array();
    for (const json& e : model["effects"]) {
      if (e["plugin"] != "effect/hem_mass") kept.push_back(e);
    }
    model["effects"] = kept;
  }
  const json context = {{"ts_s", 0.02}, {"cloth_width_m", 0.3}, {"seed", 0}, {"role", "bench"}};
  auto m = cl::runner::CreateModelComponent(Plugins(), model, context);
  const cl::mesh::Grid g{m->n_rows(), m->n_cols()};
  const Eigen::VectorXd x0 = cl::mesh::FlatMesh(g, 0.3, 0.3, Eigen::Vector3d(0, -0.4, 0.2), 0.0);
  m->Reset(x0);
  const int n = g.num_nodes();
  int k = 0;
  for (auto _ : state) {
    ++k;
    clothmpc_grasp grasp{};
    grasp.struct_size = sizeof(grasp);
    const double dy = 0.02 * std::sin(0.05 * k);
    for (int a = 0; a < 3; ++a) {
      grasp.left_W[a] = x0[a * n + g.upper_left()] + (a == 1 ? dy : 0);
      grasp.right_W[a] = x0[a * n + g.upper_right()] + (a == 1 ? dy : 0);
    }
    m->Step(grasp, 0.02);
    benchmark::DoNotOptimize(m->State().data());
  }
  state.SetLabel(which == 0 ? "plain" : which == 1 ? "1 zero effect" : which == 2 ? "9 zero effects" : "active drag");
}

void LinearCom(benchmark::State& s) {
  Step(s, {{"plugin", "model/linear_com"}, {"n_rows", 4}, {"stiffness_n_per_m", {-41.8, -39.2, -91.5}},
           {"damping_n_s_per_m", {-1.73, -1.33, -2.26}}, {"delta_l0z_m", 0.071}});
}
void FemSom(benchmark::State& s) { Step(s, {{"plugin", "model/fem_som"}, {"n_rows", 10}}); }

BENCHMARK(LinearCom)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);
BENCHMARK(FemSom)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
