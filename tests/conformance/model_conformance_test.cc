// Every model plug-in found: what the host relies on when it uses one as COM, B-SOM or SOM
// (paper Sec. III-A, IV-B), through the C vtable only.
#include <cmath>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "conformance.h"

namespace clothmpc::conformance {
namespace {

using ::testing::HasSubstr;

class ModelConformance : public ::testing::TestWithParam<Plugin> {
 protected:
  void SetUp() override {
    const std::string env = PrepareEnvironment(GetParam());
    ASSERT_EQ(env, "");
    model_ = std::make_unique<Instance>(GetParam(), Entry(GetParam()), Context(GetParam(), "som"));
    ASSERT_TRUE(model_->ok()) << "create with the entry " << Entry(GetParam()).dump() << ": "
                              << model_->message();
    clothmpc_model_info info{};
    info.struct_size = sizeof(info);
    ASSERT_EQ(v().get_info(model_->get(), &info, model_->error()), CLOTHMPC_OK) << model_->message();
    info_ = info;
    n_ = info.n_rows * info.n_cols;
  }
  const clothmpc_model_vtable& v() const { return VtableOf<clothmpc_model_vtable>(GetParam()); }
  bool HasSetState() const {
    return v().struct_size >= offsetof(clothmpc_model_vtable, set_state) + sizeof(void*) &&
           v().set_state != nullptr;
  }
  std::vector<double> State(Instance& m) {
    std::vector<double> x(6 * static_cast<size_t>(n_));
    EXPECT_EQ(v().get_state(m.get(), x.data(), static_cast<uint32_t>(x.size()), m.error()),
              CLOTHMPC_OK)
        << m.message();
    return x;
  }
  std::unique_ptr<Instance> model_;
  clothmpc_model_info info_{};
  int n_ = 0;
};

TEST_P(ModelConformance, ReportsAMeshAndAStep) {
  EXPECT_GE(info_.n_rows, 2);
  EXPECT_GE(info_.n_cols, 2);
  EXPECT_GT(info_.ts_s, 0.0);
  EXPECT_GE(info_.num_params, 0);
  EXPECT_TRUE(info_.is_linear == 0 || info_.is_linear == 1);
  if (info_.is_linear == 1) {
    EXPECT_NE(v().get_linear, nullptr) << "is_linear says get_linear works";
  }
}

TEST_P(ModelConformance, ResetThenGetStateGivesTheStateBack) {
  const std::vector<double> x0 = FlatHangingState(info_.n_rows, info_.n_cols);
  ASSERT_EQ(v().reset(model_->get(), x0.data(), static_cast<uint32_t>(x0.size()), model_->error()),
            CLOTHMPC_OK)
      << model_->message();
  const std::vector<double> back = State(*model_);
  for (size_t i = 0; i < x0.size(); ++i) ASSERT_NEAR(back[i], x0[i], 1e-12) << "entry " << i;
}

TEST_P(ModelConformance, SetStateKeepsTheStateItIsGiven) {
  if (!HasSetState()) return;  // optional since ABI 1.4: the host resets such a model instead
  const std::vector<double> x0 = FlatHangingState(info_.n_rows, info_.n_cols);
  ASSERT_EQ(v().reset(model_->get(), x0.data(), static_cast<uint32_t>(x0.size()), model_->error()),
            CLOTHMPC_OK);
  std::vector<double> x1 = x0;
  for (int k = 0; k < n_; ++k) {
    x1[static_cast<size_t>(n_ + k)] += 0.01;        // y moved 1 cm
    x1[static_cast<size_t>(3 * n_ + 2 * n_ + k)] = 0.05;  // vz 5 cm/s
  }
  ASSERT_EQ(v().set_state(model_->get(), x1.data(), static_cast<uint32_t>(x1.size()),
                          model_->error()),
            CLOTHMPC_OK)
      << model_->message();
  const std::vector<double> back = State(*model_);
  for (size_t i = 0; i < x1.size(); ++i) ASSERT_NEAR(back[i], x1[i], 1e-12) << "entry " << i;
}

// A buffer of the wrong size is refused with the SDK's message, never read past its end.
TEST_P(ModelConformance, WrongBufferSizesGiveThePinnedMessage) {
  const std::vector<double> x0 = FlatHangingState(info_.n_rows, info_.n_cols);
  const uint32_t wrong = static_cast<uint32_t>(x0.size() - 1);
  const std::string expected = "buffer of " + std::to_string(wrong) + " doubles, expected " +
                               std::to_string(x0.size());
  EXPECT_EQ(v().reset(model_->get(), x0.data(), wrong, model_->error()), CLOTHMPC_ERROR);
  EXPECT_THAT(model_->message(), HasSubstr("reset: " + expected));
  ASSERT_EQ(v().reset(model_->get(), x0.data(), static_cast<uint32_t>(x0.size()), model_->error()),
            CLOTHMPC_OK);
  std::vector<double> out(x0.size());
  EXPECT_EQ(v().get_state(model_->get(), out.data(), wrong, model_->error()), CLOTHMPC_ERROR);
  EXPECT_THAT(model_->message(), HasSubstr("get_state: " + expected));
  std::vector<double> force(3 * static_cast<size_t>(n_) + 1, 0.0);
  EXPECT_EQ(v().set_external_force(model_->get(), force.data(),
                                   static_cast<uint32_t>(force.size()), model_->error()),
            CLOTHMPC_ERROR);
  EXPECT_THAT(model_->message(), HasSubstr("set_external_force: buffer of"));
  std::vector<double> params(static_cast<size_t>(info_.num_params) + 1);
  EXPECT_EQ(v().get_params(model_->get(), params.data(), static_cast<uint32_t>(params.size()),
                           model_->error()),
            CLOTHMPC_ERROR);
  EXPECT_THAT(model_->message(), HasSubstr("get_params: buffer of"));
}

TEST_P(ModelConformance, ParametersRoundTripAndAreNamed) {
  const size_t count = static_cast<size_t>(info_.num_params);
  std::vector<double> p(count);
  ASSERT_EQ(v().get_params(model_->get(), p.data(), static_cast<uint32_t>(count), model_->error()),
            CLOTHMPC_OK)
      << model_->message();
  for (size_t i = 0; i < count; ++i) {
    EXPECT_TRUE(std::isfinite(p[i])) << i;
    const char* name = v().param_name(model_->get(), static_cast<uint32_t>(i));
    ASSERT_NE(name, nullptr) << "parameter " << i << " has no name";
    EXPECT_FALSE(std::string(name).empty());
  }
  EXPECT_EQ(v().param_name(model_->get(), static_cast<uint32_t>(count)), nullptr);
  if (count == 0) return;  // nothing to learn (the SDK's base refuses set_params then)
  ASSERT_EQ(v().set_params(model_->get(), p.data(), static_cast<uint32_t>(count), model_->error()),
            CLOTHMPC_OK)
      << model_->message();
  std::vector<double> back(count);
  ASSERT_EQ(v().get_params(model_->get(), back.data(), static_cast<uint32_t>(count),
                           model_->error()),
            CLOTHMPC_OK);
  EXPECT_EQ(back, p);
}

// The same entry and seed, the same calls: the same states, to the bit (runs are reproducible).
TEST_P(ModelConformance, IsDeterministic) {
  auto run = [&](Instance& m) {
    std::vector<double> x = FlatHangingState(info_.n_rows, info_.n_cols);
    EXPECT_EQ(v().reset(m.get(), x.data(), static_cast<uint32_t>(x.size()), m.error()),
              CLOTHMPC_OK);
    clothmpc_grasp g = GraspOf(x, info_.n_rows, info_.n_cols);
    for (int step = 0; step < 25; ++step) {
      g.left_W[1] += 0.002;  // a sideways move of the grasp, 10 cm/s at 20 ms
      g.right_W[1] += 0.002;
      EXPECT_EQ(v().step(m.get(), &g, 0.02, m.error()), CLOTHMPC_OK) << m.message();
    }
    return State(m);
  };
  Instance other(GetParam(), Entry(GetParam()), Context(GetParam(), "som"));
  ASSERT_TRUE(other.ok()) << other.message();
  const std::vector<double> a = run(*model_), b = run(other);
  EXPECT_EQ(a, b);
  for (double value : a) ASSERT_TRUE(std::isfinite(value));
}

// Held by still corners, a cloth comes to rest below them, its grasped corners on the grasp.
TEST_P(ModelConformance, ComesToRestUnderAHeldGrasp) {
  const std::vector<double> x0 = FlatHangingState(info_.n_rows, info_.n_cols);
  ASSERT_EQ(v().reset(model_->get(), x0.data(), static_cast<uint32_t>(x0.size()), model_->error()),
            CLOTHMPC_OK);
  const clothmpc_grasp g = GraspOf(x0, info_.n_rows, info_.n_cols);
  const double dt = 0.02;
  for (int step = 0; step < 500; ++step) {  // 10 s
    ASSERT_EQ(v().step(model_->get(), &g, dt, model_->error()), CLOTHMPC_OK) << model_->message();
  }
  const std::vector<double> x = State(*model_);
  double mean_speed = 0;
  for (int k = 0; k < n_; ++k) {
    const double vx = x[static_cast<size_t>(3 * n_ + k)], vy = x[static_cast<size_t>(4 * n_ + k)],
                 vz = x[static_cast<size_t>(5 * n_ + k)];
    mean_speed += std::sqrt(vx * vx + vy * vy + vz * vz) / n_;
  }
  for (double value : x) ASSERT_TRUE(std::isfinite(value));
  EXPECT_LT(mean_speed, Limit(GetParam(), "rest_mean_speed_m_per_s", 0.005))
      << "mean node speed [m/s] after 10 s under a held grasp";
  const int left = n_ - info_.n_cols, right = n_ - 1;
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(x[static_cast<size_t>(a * n_ + left)], g.left_W[a], 1e-9) << "upper left, axis " << a;
    EXPECT_NEAR(x[static_cast<size_t>(a * n_ + right)], g.right_W[a], 1e-9) << "upper right, axis " << a;
  }
  EXPECT_LT(x[static_cast<size_t>(2 * n_)], g.left_W[2]) << "the lower left corner hangs below";
  EXPECT_LT(x[static_cast<size_t>(2 * n_ + info_.n_cols - 1)], g.right_W[2]);
}

INSTANTIATE_TEST_SUITE_P(Every, ModelConformance,
                         ::testing::ValuesIn(OfKind(CLOTHMPC_KIND_MODEL)),
                         [](const auto& info) { return TestName(info.param); });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(ModelConformance);

}  // namespace
}  // namespace clothmpc::conformance
