// One capture of sensor/rgbd_sim (vertex update + refit, ray casting of the ROI, depth noise,
// grid recovery) of the paper's 0.3 m cloth hanging 1 m in front of the default camera, for
// n = 10 and 13 and each Embree ray mode (1 = rtcIntersect1, 4/8/16 = packets). The cloth
// swings a little between iterations so that every capture refits a moved mesh. Counters:
// rays per capture and the ROI size. Run with --benchmark_repetitions=N for medians.
#include <cmath>

#include <benchmark/benchmark.h>

#include "clothmpc/mesh/mesh.h"
#include "rgbd_sim.h"

namespace clothmpc::rgbd_sim {
namespace {

void BM_Capture(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Options o;
  o.ray_packet = static_cast<int>(state.range(1));
  o.noise = state.range(2) != 0;
  RgbdSim sim(o, 1);
  const mesh::Grid g{n, n};
  const Eigen::VectorXd x = mesh::InitialStateFromLowerCorners(
      g, Eigen::Vector3d(-0.15, -0.4, 0.1), Eigen::Vector3d(0.15, -0.4, 0.1));
  Eigen::Matrix3Xd p0(3, g.num_nodes());
  for (int k = 0; k < g.num_nodes(); ++k) p0.col(k) = mesh::NodePosition(x, g.num_nodes(), k);
  long i = 0;
  long rays = 0;
  for (auto _ : state) {
    Eigen::Matrix3Xd p = p0;
    const double s = 0.05 * std::sin(0.3 * i++);
    for (int k = 0; k < g.num_nodes(); ++k) p(1, k) += s * (0.4 - p0(2, k));  // swing in depth
    const RecoveredMesh m = sim.Capture(g, p, 0.0);
    benchmark::DoNotOptimize(m.p_C.data());
    rays = sim.image().rays_cast;
  }
  state.counters["rays"] = static_cast<double>(rays);
  state.counters["roi_px"] = static_cast<double>((sim.image().u1 - sim.image().u0) *
                                                 (sim.image().v1 - sim.image().v0));
}

BENCHMARK(BM_Capture)
    ->ArgNames({"n", "packet", "noise"})
    ->ArgsProduct({{10, 13}, {1, 4, 8, 16}, {1}})
    ->Args({10, 1, 0})
    ->Args({13, 1, 0})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace clothmpc::rgbd_sim

BENCHMARK_MAIN();
