// Every observer plug-in (the feedback filters of Eq. (10), the B-SOM of Algorithm 1) and every
// effect plug-in (the physical effects a model may be augmented with) found, through the C
// vtable only.
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "conformance.h"

namespace clothmpc::conformance {
namespace {

using ::testing::HasSubstr;

// --- observers ----------------------------------------------------------------------------------

// A world-frame measurement of `state` (positions and velocities) captured at t.
struct MeasurementBuffers {
  std::vector<double> positions, velocities;
  clothmpc_measurement m{};
  MeasurementBuffers(const std::vector<double>& state, int n_rows, int n_cols, double t) {
    const size_t n = static_cast<size_t>(n_rows) * n_cols;
    positions.assign(state.begin(), state.begin() + static_cast<long>(3 * n));
    velocities.assign(state.begin() + static_cast<long>(3 * n), state.end());
    m.struct_size = sizeof(m);
    m.capture_time_s = t;
    m.delivery_time_s = t;
    m.n_rows = n_rows;
    m.n_cols = n_cols;
    m.frame = CLOTHMPC_FRAME_WORLD;
    m.has_velocity = 1;
    m.positions = positions.data();
    m.velocities = velocities.data();
    m.capacity_nodes = static_cast<uint32_t>(n);
  }
  explicit MeasurementBuffers(size_t nodes) : positions(3 * nodes), velocities(3 * nodes) {
    m.struct_size = sizeof(m);
    m.positions = positions.data();
    m.velocities = velocities.data();
    m.capacity_nodes = static_cast<uint32_t>(nodes);
  }
};

class ObserverConformance : public ::testing::TestWithParam<Plugin> {
 protected:
  void SetUp() override {
    ASSERT_EQ(PrepareEnvironment(GetParam()), "");
    observer_ = Make();
    ASSERT_TRUE(observer_->ok()) << observer_->message();
    clothmpc_observer_info info{};
    info.struct_size = sizeof(info);
    ASSERT_EQ(v().get_info(observer_->get(), &info, observer_->error()), CLOTHMPC_OK)
        << observer_->message();
    info_ = info;
    // An estimator's estimate has its own size; a filter's is its input's (4 x 4 here).
    rows_ = info.n_rows > 0 ? info.n_rows : 4;
    cols_ = info.n_cols > 0 ? info.n_cols : rows_;
  }
  std::unique_ptr<Instance> Make() {
    return std::make_unique<Instance>(GetParam(), Entry(GetParam()), Context(GetParam(), "observer"));
  }
  const clothmpc_observer_vtable& v() const {
    return VtableOf<clothmpc_observer_vtable>(GetParam());
  }
  // reset, one predicted step with the grasp held, one measurement of the true state.
  int32_t Cycle(Instance& o, const std::vector<double>& measured) {
    const std::vector<double> x0 = FlatHangingState(rows_, cols_);
    EXPECT_EQ(v().reset(o.get(), x0.data(), static_cast<uint32_t>(x0.size()), rows_, cols_, 0.0,
                        o.error()),
              CLOTHMPC_OK)
        << o.message();
    const clothmpc_grasp g = GraspOf(x0, rows_, cols_);
    EXPECT_EQ(v().predict(o.get(), &g, 0.02, o.error()), CLOTHMPC_OK) << o.message();
    MeasurementBuffers in(measured, rows_, cols_, 0.02);
    MeasurementBuffers filtered(static_cast<size_t>(rows_) * cols_);
    int32_t outcome = -1;
    EXPECT_EQ(v().correct(o.get(), &in.m, 0.02, &filtered.m, &outcome, o.error()), CLOTHMPC_OK)
        << o.message();
    return outcome;
  }
  std::vector<double> Estimate(Instance& o) {
    std::vector<double> x(6 * static_cast<size_t>(rows_) * cols_);
    EXPECT_EQ(v().get_estimate(o.get(), x.data(), static_cast<uint32_t>(x.size()), o.error()),
              CLOTHMPC_OK)
        << o.message();
    return x;
  }
  std::unique_ptr<Instance> observer_;
  clothmpc_observer_info info_{};
  int rows_ = 4, cols_ = 4;
};

TEST_P(ObserverConformance, HasARole) {
  EXPECT_TRUE(info_.role == CLOTHMPC_OBSERVER_FILTER || info_.role == CLOTHMPC_OBSERVER_ESTIMATOR)
      << info_.role;
}

TEST_P(ObserverConformance, TakesAGoodMeasurementAndKeepsAFiniteEstimate) {
  const int32_t outcome = Cycle(*observer_, FlatHangingState(rows_, cols_));
  EXPECT_EQ(outcome, info_.role == CLOTHMPC_OBSERVER_FILTER ? CLOTHMPC_FEEDBACK_PASSED
                                                            : CLOTHMPC_FEEDBACK_ACCEPTED);
  for (double value : Estimate(*observer_)) ASSERT_TRUE(std::isfinite(value));
}

TEST_P(ObserverConformance, RefusesANaNMeasurementWithoutLosingItsEstimate) {
  std::vector<double> bad = FlatHangingState(rows_, cols_);
  bad[0] = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> x0 = FlatHangingState(rows_, cols_);
  ASSERT_EQ(v().reset(observer_->get(), x0.data(), static_cast<uint32_t>(x0.size()), rows_, cols_,
                      0.0, observer_->error()),
            CLOTHMPC_OK);
  MeasurementBuffers in(bad, rows_, cols_, 0.0);
  MeasurementBuffers filtered(static_cast<size_t>(rows_) * cols_);
  int32_t outcome = -1;
  const clothmpc_status status =
      v().correct(observer_->get(), &in.m, 0.0, &filtered.m, &outcome, observer_->error());
  if (status == CLOTHMPC_OK) {
    EXPECT_EQ(outcome, CLOTHMPC_FEEDBACK_INVALID) << "a NaN sample is INVALID, not blended";
  } else {
    EXPECT_FALSE(observer_->message().empty());
  }
  for (double value : Estimate(*observer_)) ASSERT_TRUE(std::isfinite(value));
}

TEST_P(ObserverConformance, RefusesAWrongEstimateBuffer) {
  Cycle(*observer_, FlatHangingState(rows_, cols_));
  std::vector<double> x(6 * static_cast<size_t>(rows_) * cols_ - 1);
  EXPECT_EQ(v().get_estimate(observer_->get(), x.data(), static_cast<uint32_t>(x.size()),
                             observer_->error()),
            CLOTHMPC_ERROR);
  EXPECT_FALSE(observer_->message().empty());
  std::vector<double> state = FlatHangingState(rows_, cols_);
  EXPECT_EQ(v().reset(observer_->get(), state.data(), static_cast<uint32_t>(state.size() - 1),
                      rows_, cols_, 0.0, observer_->error()),
            CLOTHMPC_ERROR);
  EXPECT_THAT(observer_->message(), HasSubstr("reset: buffer of"));
}

TEST_P(ObserverConformance, IsDeterministic) {
  std::vector<double> measured = FlatHangingState(rows_, cols_);
  for (size_t i = 0; i < measured.size() / 2; ++i) measured[i] += 0.001 * std::sin(double(i));
  auto other = Make();
  ASSERT_TRUE(other->ok());
  Cycle(*observer_, measured);
  Cycle(*other, measured);
  EXPECT_EQ(Estimate(*observer_), Estimate(*other));
}

INSTANTIATE_TEST_SUITE_P(Every, ObserverConformance,
                         ::testing::ValuesIn(OfKind(CLOTHMPC_KIND_OBSERVER)),
                         [](const auto& info) { return TestName(info.param); });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(ObserverConformance);

// --- effects ------------------------------------------------------------------------------------

class EffectConformance : public ::testing::TestWithParam<Plugin> {
 protected:
  static constexpr int kRows = 5, kCols = 5, kNodes = kRows * kCols;
  void SetUp() override {
    ASSERT_EQ(PrepareEnvironment(GetParam()), "");
    effect_ = std::make_unique<Instance>(GetParam(), Entry(GetParam()), Context(GetParam(), "som"));
    ASSERT_TRUE(effect_->ok()) << effect_->message();
    clothmpc_effect_info info{};
    info.struct_size = sizeof(info);
    ASSERT_EQ(v().get_info(effect_->get(), &info, effect_->error()), CLOTHMPC_OK);
    info_ = info;
    rest_ = FlatHangingState(kRows, kCols);
    view_ = {sizeof(clothmpc_cloth_view), kRows, kCols, rest_.data(), 0.0};
    ASSERT_EQ(v().reset(effect_->get(), &view_, effect_->error()), CLOTHMPC_OK) << effect_->message();
  }
  const clothmpc_effect_vtable& v() const { return VtableOf<clothmpc_effect_vtable>(GetParam()); }
  std::unique_ptr<Instance> effect_;
  clothmpc_effect_info info_{};
  std::vector<double> rest_;
  clothmpc_cloth_view view_{};
};

TEST_P(EffectConformance, DeclaresKnownHooks) {
  const uint32_t known = CLOTHMPC_EFFECT_FORCE | CLOTHMPC_EFFECT_GRASP | CLOTHMPC_EFFECT_OUTPUT |
                         CLOTHMPC_EFFECT_MASS;
  EXPECT_NE(info_.hooks, 0u) << "an effect with no hook does nothing";
  EXPECT_EQ(info_.hooks & ~known, 0u);
  EXPECT_GE(info_.num_params, 0);
  if (info_.hooks & CLOTHMPC_EFFECT_MASS) {
    EXPECT_GE(v().struct_size, offsetof(clothmpc_effect_vtable, node_mass) + sizeof(void*));
    EXPECT_NE(v().node_mass, nullptr);
  }
}

// Every default is "no effect" on a cloth at rest: the host may list an effect in a config
// before it is fitted, and the model must not change.
TEST_P(EffectConformance, AtItsDefaultsDoesNothingToAStillCloth) {
  if (info_.hooks & CLOTHMPC_EFFECT_FORCE) {
    std::vector<double> force(3 * kNodes, 1.0);
    ASSERT_EQ(v().force(effect_->get(), &view_, force.data(), static_cast<uint32_t>(force.size()),
                        effect_->error()),
              CLOTHMPC_OK)
        << effect_->message();
    for (double f : force) ASSERT_NEAR(f, 1.0, 1e-12) << "force adds into the sum, zero at rest";
  }
  if (info_.hooks & CLOTHMPC_EFFECT_GRASP) {
    const clothmpc_grasp g = GraspOf(rest_, kRows, kCols);
    clothmpc_grasp out{};
    out.struct_size = sizeof(out);
    ASSERT_EQ(v().transform_grasp(effect_->get(), &g, 0.02, &out, effect_->error()), CLOTHMPC_OK)
        << effect_->message();
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(out.left_W[a], g.left_W[a], 1e-12);
      EXPECT_NEAR(out.right_W[a], g.right_W[a], 1e-12);
    }
  }
  if (info_.hooks & CLOTHMPC_EFFECT_OUTPUT) {
    std::vector<double> observed(rest_.size());
    ASSERT_EQ(v().transform_output(effect_->get(), &view_, observed.data(),
                                   static_cast<uint32_t>(observed.size()), effect_->error()),
              CLOTHMPC_OK)
        << effect_->message();
    for (size_t i = 0; i < observed.size(); ++i) ASSERT_NEAR(observed[i], rest_[i], 1e-12);
  }
  if (info_.hooks & CLOTHMPC_EFFECT_MASS) {
    std::vector<double> extra(kNodes, 0.0);
    ASSERT_EQ(v().node_mass(effect_->get(), kRows, kCols, extra.data(),
                            static_cast<uint32_t>(extra.size()), effect_->error()),
              CLOTHMPC_OK);
    for (double m : extra) ASSERT_EQ(m, 0.0);
  }
}

TEST_P(EffectConformance, ParametersRoundTripAndAreNamed) {
  const size_t count = static_cast<size_t>(info_.num_params);
  std::vector<double> p(count);
  ASSERT_EQ(v().get_params(effect_->get(), p.data(), static_cast<uint32_t>(count), effect_->error()),
            CLOTHMPC_OK);
  for (size_t i = 0; i < count; ++i) {
    const char* name = v().param_name(effect_->get(), static_cast<uint32_t>(i));
    ASSERT_NE(name, nullptr) << i;
    EXPECT_FALSE(std::string(name).empty());
  }
  EXPECT_EQ(v().param_name(effect_->get(), static_cast<uint32_t>(count)), nullptr);
  ASSERT_EQ(v().set_params(effect_->get(), p.data(), static_cast<uint32_t>(count), effect_->error()),
            CLOTHMPC_OK)
      << effect_->message();
  std::vector<double> back(count);
  ASSERT_EQ(v().get_params(effect_->get(), back.data(), static_cast<uint32_t>(count),
                           effect_->error()),
            CLOTHMPC_OK);
  EXPECT_EQ(back, p);
  std::vector<double> wrong(count + 1);
  EXPECT_EQ(v().set_params(effect_->get(), wrong.data(), static_cast<uint32_t>(wrong.size()),
                           effect_->error()),
            CLOTHMPC_ERROR);
  EXPECT_THAT(effect_->message(), HasSubstr("set_params: buffer of"));
}

TEST_P(EffectConformance, WrongBufferSizesGiveThePinnedMessage) {
  if (info_.hooks & CLOTHMPC_EFFECT_FORCE) {
    std::vector<double> force(3 * kNodes - 1);
    EXPECT_EQ(v().force(effect_->get(), &view_, force.data(), static_cast<uint32_t>(force.size()),
                        effect_->error()),
              CLOTHMPC_ERROR);
    EXPECT_THAT(effect_->message(), HasSubstr("force: buffer of"));
  }
  if (info_.hooks & CLOTHMPC_EFFECT_OUTPUT) {
    std::vector<double> observed(rest_.size() - 1);
    EXPECT_EQ(v().transform_output(effect_->get(), &view_, observed.data(),
                                   static_cast<uint32_t>(observed.size()), effect_->error()),
              CLOTHMPC_ERROR);
    EXPECT_THAT(effect_->message(), HasSubstr("transform_output: buffer of"));
  }
}

INSTANTIATE_TEST_SUITE_P(Every, EffectConformance,
                         ::testing::ValuesIn(OfKind(CLOTHMPC_KIND_EFFECT)),
                         [](const auto& info) { return TestName(info.param); });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(EffectConformance);

}  // namespace
}  // namespace clothmpc::conformance
