// Measures how to apply x+ = A x + B u + Ts f: the dense 6N x 6N product against the sparse
// copy of A that LinearClothModel::AdvanceLocal uses, and the whole world-frame Step()
// (rotation in and out included), for the COM sizes of the paper (n = 4, 7) and n = 13.
#include <benchmark/benchmark.h>

#include "linear_cloth_model.h"
#include "lut_n4_ts002.h"

namespace clothmpc::linear_com {
namespace {

LinearClothModel MakeModel(int n) {
  Physics physics;
  physics.ts_s = 0.02;
  // The LUT row only sets the sparsity, not the cost.
  LinearClothModel model({n, n}, physics, LutN4Ts002(), {});
  model.ResetFlat(0.3);
  return model;
}

void BM_DenseProduct(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const LinearClothModel model = MakeModel(n);
  const LinearMatrices& m = model.matrices();
  const Eigen::VectorXd x = model.state();
  const Eigen::VectorXd ts_f = model.physics().ts_s * m.f;
  Vector6d u = Vector6d::Constant(1e-3);
  Eigen::VectorXd next(x.size());
  for (auto _ : state) {
    next.noalias() = m.A * x;
    next.noalias() += m.B * u;
    next += ts_f;
    benchmark::DoNotOptimize(next.data());
  }
}

void BM_SparseAdvance(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const LinearClothModel model = MakeModel(n);
  const Eigen::VectorXd x = model.state();
  Vector6d u = Vector6d::Constant(1e-3);
  Eigen::VectorXd next(x.size());
  for (auto _ : state) {
    model.AdvanceLocal(x, u, nullptr, next);
    benchmark::DoNotOptimize(next.data());
  }
}

void BM_Step(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  LinearClothModel model = MakeModel(n);
  const int nodes = n * n;
  mesh::CornerPair grasp;
  grasp.left_W = mesh::NodePosition(model.state(), nodes, nodes - n);
  grasp.right_W = mesh::NodePosition(model.state(), nodes, nodes - 1);
  for (auto _ : state) {
    model.Step(grasp, 0.02);
    benchmark::DoNotOptimize(model.state().data());
  }
}

BENCHMARK(BM_DenseProduct)->Arg(4)->Arg(7)->Arg(13);
BENCHMARK(BM_SparseAdvance)->Arg(4)->Arg(7)->Arg(13);
BENCHMARK(BM_Step)->Arg(4)->Arg(7)->Arg(13);

}  // namespace
}  // namespace clothmpc::linear_com

BENCHMARK_MAIN();
