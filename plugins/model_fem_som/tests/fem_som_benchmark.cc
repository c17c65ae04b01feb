// One control step (Ts 20 ms) of the FEM SOM while the grasp moves: tools run it with
// --benchmark_repetitions to report medians and the real-time factor (20 ms / median).
#include <benchmark/benchmark.h>

#include <cmath>

#include "clothmpc/mesh/mesh.h"
#include "fem_cloth.h"

static void BM_FemSomStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const clothmpc::mesh::Grid g{n, n};
  const Eigen::VectorXd x0 = clothmpc::mesh::InitialStateFromLowerCorners(g, {-0.15, -0.4, -0.05}, {0.15, -0.4, -0.05});
  clothmpc::fem_som::FemCloth fem(n, n, x0.head(3 * n * n), {n * n - n, n * n - 1}, {});
  const int N = n * n;
  int k = 0;
  double iterations = 0;
  const int factorisations0 = fem.schur_factorisations();
  for (auto _ : state) {
    Eigen::VectorXd t(6);
    const double dy = 0.05 * std::sin(0.05 * ++k);
    t << x0[N - n], x0[2 * N - n] + dy, x0[3 * N - n], x0[N - 1], x0[2 * N - 1] + dy, x0[3 * N - 1];
    fem.Step(t, 0.02, {});
    iterations += fem.last_projection_iterations();
    benchmark::DoNotOptimize(fem.positions().data());
  }
  state.counters["projection_iterations"] = iterations / static_cast<double>(state.iterations());
  state.counters["factorisations"] =
      (fem.schur_factorisations() - factorisations0) / static_cast<double>(state.iterations());
  state.counters["real_time_factor"] = benchmark::Counter(0.02 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FemSomStep)->Arg(10)->Arg(13)->Unit(benchmark::kMillisecond)->MinTime(2.0);

BENCHMARK_MAIN();
