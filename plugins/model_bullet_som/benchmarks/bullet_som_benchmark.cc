// Measures one control step of model/bullet_som (Ts = 20 ms, default substeps and parameters)
// while the grasp moves, for n = 10, 13 and 25. The real-time factor is 20 ms / time per step;
// the counter "rt_factor" reports it per run (the goal is >= 10 for n = 10 on one core). It is
// simulated seconds per wall second, dimensionless, although Google Benchmark prints rates
// with a "/s" suffix. Run with --benchmark_repetitions=N to get the median.
#include <cmath>

#include <benchmark/benchmark.h>

#include "bullet_cloth.h"

namespace clothmpc::bullet_som {
namespace {

constexpr double kTs = 0.02;

void BM_ControlStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Options options;
  options.grid = {n, n};
  BulletCloth cloth(options, Params{});
  cloth.ResetFlat(0.3);
  const Eigen::VectorXd x0 = cloth.State();
  const int nodes = n * n;
  mesh::CornerPair start;
  start.left_W = mesh::NodePosition(x0, nodes, nodes - n);
  start.right_W = mesh::NodePosition(x0, nodes, nodes - 1);
  // The grasp keeps swinging (0.1 m out of plane at 0.8 Hz, 0.05 m along x at 0.5 Hz) so that
  // every step has the cloth in motion, as in a closed loop.
  long step = 0;
  for (auto _ : state) {
    ++step;
    const double t = step * kTs;
    const Eigen::Vector3d d(0.05 * std::sin(2 * M_PI * 0.5 * t), 0.1 * std::sin(2 * M_PI * 0.8 * t),
                            0.0);
    mesh::CornerPair g = start;
    g.left_W += d;
    g.right_W += d;
    cloth.Step(g, kTs);
  }
  state.counters["rt_factor"] =
      benchmark::Counter(kTs * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
  state.counters["substeps"] = options.substeps;
}

BENCHMARK(BM_ControlStep)->Arg(10)->Arg(13)->Arg(25)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace clothmpc::bullet_som

BENCHMARK_MAIN();
