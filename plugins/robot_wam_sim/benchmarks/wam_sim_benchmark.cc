// Speed of the simulated WAM: one IK solve and one 20 ms control step (IK + 10 servo substeps).
#include <benchmark/benchmark.h>

#include "wam_sim.h"

namespace clothmpc::wam {
namespace {

void BM_FkAndJacobian(benchmark::State& state) {
  const WamKinematics kin;
  const Vector7d q = StartPosture();
  for (auto _ : state) {
    benchmark::DoNotOptimize(kin.Fk(q));
    benchmark::DoNotOptimize(kin.GeometricJacobian(q));
  }
}
BENCHMARK(BM_FkAndJacobian);

// A 2 mm / 20 ms move per command (0.1 m/s), as in trajectory 10: IK from the previous target.
void BM_ControlStep(benchmark::State& state) {
  WamSim sim{WamSimOptions()};
  const Eigen::Isometry3d start = sim.kinematics().Fk(StartPosture());
  sim.Reset(start, 0.0);
  double t = 0.0;
  int k = 0;
  for (auto _ : state) {
    Eigen::Isometry3d X = start;
    X.translation().x() += 0.05 * std::sin(0.04 * k);
    X.translation().y() -= 0.05 * (1 - std::cos(0.04 * k));
    sim.Command(X, t);
    sim.Advance(0.02);
    t += 0.02;
    ++k;
  }
  state.counters["ik_iterations_mean"] = sim.ik_stats().mean();
}
BENCHMARK(BM_ControlStep);

}  // namespace
}  // namespace clothmpc::wam

BENCHMARK_MAIN();
