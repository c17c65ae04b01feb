// One control step (Ts 20 ms) of the FEM SOM while the grasp moves: tools run it with
// --benchmark_repetitions to report medians and the real-time factor (20 ms / median).
// BM_FemSomStep runs the plug-in's code; BM_FemSomStepFourRowFactor the same cloth with the
// band factorisation it had before (tests/four_row_band_ldlt.h), for a comparison in one
// run on a shared machine. Both take the same steps bit for bit.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>

#include "clothmpc/mesh/mesh.h"
#include "fem_cloth.h"
#include "four_row_band_ldlt.h"

static void RunSteps(benchmark::State& state, bool four_row_factor) {
  const int n = static_cast<int>(state.range(0));
  const clothmpc::mesh::Grid g{n, n};
  const Eigen::VectorXd x0 = clothmpc::mesh::InitialStateFromLowerCorners(g, {-0.15, -0.4, -0.05}, {0.15, -0.4, -0.05});
  clothmpc::fem_som::FemCloth fem(n, n, x0.head(3 * n * n), {n * n - n, n * n - 1}, {});
  if (four_row_factor) fem.SetSchurFactorisation(clothmpc::fem_som::FourRowBandLdlt());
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
static void BM_FemSomStep(benchmark::State& state) { RunSteps(state, false); }
static void BM_FemSomStepFourRowFactor(benchmark::State& state) { RunSteps(state, true); }
BENCHMARK(BM_FemSomStep)->Arg(10)->Arg(13)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_FemSomStepFourRowFactor)->Arg(10)->Arg(13)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The factorisation alone, on the J M⁻¹ Jᵀ that the projection factorises 50th in the swing
// above: arg 1 is 0 for BandLdlt with the widest vectors, 1 with SSE2, 2 for the four-row
// factorisation it replaced. Each iteration copies the matrix back in first.
static void BM_BandFactorisation(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const clothmpc::mesh::Grid g{n, n};
  const Eigen::VectorXd x0 = clothmpc::mesh::InitialStateFromLowerCorners(g, {-0.15, -0.4, -0.05}, {0.15, -0.4, -0.05});
  clothmpc::fem_som::FemCloth fem(n, n, x0.head(3 * n * n), {n * n - n, n * n - 1}, {});
  clothmpc::fem_som::BandLdlt matrix;
  int seen = 0;
  fem.SetSchurFactorisation([&](clothmpc::fem_som::BandLdlt& band) {
    if (++seen == 50) matrix = band;
    return band.Factorise();
  });
  const int N = n * n;
  for (int k = 1; seen < 50; ++k) {
    Eigen::VectorXd t(6);
    const double dy = 0.05 * std::sin(0.05 * k);
    t << x0[N - n], x0[2 * N - n] + dy, x0[3 * N - n], x0[N - 1], x0[2 * N - 1] + dy, x0[3 * N - 1];
    fem.Step(t, 0.02, {});
  }
  clothmpc::fem_som::BandLdlt band = matrix;
  clothmpc::fem_som::FourRowBandLdlt four_rows;
  for (auto _ : state) {
    std::copy(matrix.values(), matrix.values() + matrix.num_values(), band.values());
    switch (state.range(1)) {
      case 0: benchmark::DoNotOptimize(band.Factorise()); break;
      case 1: benchmark::DoNotOptimize(band.Factorise(clothmpc::fem_som::BandLdlt::Vectors::kSse2)); break;
      default: benchmark::DoNotOptimize(four_rows(band)); break;
    }
  }
}
BENCHMARK(BM_BandFactorisation)->ArgsProduct({{10, 13}, {0, 1, 2}})->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
