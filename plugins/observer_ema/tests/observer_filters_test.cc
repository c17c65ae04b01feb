// observer/ema, observer/sma, observer/wma through their C vtables (loaded by the host's
// loader): the numbers of each filter on hand-made sequences, the filtered measurement the
// host receives, reset, invalid samples, size changes and the pinned config errors.
//
// Tolerance: 1e-12 on O(1) numbers. Each filtered value is a few multiply-adds and one
// division, so round-off is ~1e-15; 1e-12 leaves room without hiding a wrong weight (the
// smallest difference a wrong weight makes here is > 1e-2).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/common/error.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/loader/registry.h"

namespace clothmpc {
namespace {

using nlohmann::json;

constexpr double kTol = 1e-12;

const loader::Registry& Plugins() {
  static const loader::Registry* registry = [] {
    auto* r = new loader::Registry;
    for (const char* path :
         {CLOTHMPC_EMA_PLUGIN_PATH, CLOTHMPC_SMA_PLUGIN_PATH, CLOTHMPC_WMA_PLUGIN_PATH}) {
      r->Add(loader::LoadPluginFile(path));
    }
    return r;
  }();
  return *registry;
}

std::unique_ptr<loader::ObserverComponent> MakeFilter(const json& entry) {
  return loader::Create<loader::ObserverComponent>(Plugins(), CLOTHMPC_KIND_OBSERVER, entry,
                                                   json{{"ts_s", 0.02}, {"role", "observer"}});
}

// A measured mesh that owns its buffers.
struct Sample {
  std::vector<double> positions, velocities;
  clothmpc_measurement m{};

  Sample(int rows, int cols, double capture_s, const std::vector<double>& p,
         int frame = CLOTHMPC_FRAME_WORLD)
      : positions(p), velocities(p.size(), 0.0) {
    m.struct_size = sizeof(m);
    m.capture_time_s = capture_s;
    m.delivery_time_s = capture_s + 0.1;
    m.n_rows = rows;
    m.n_cols = cols;
    m.frame = frame;
    m.has_velocity = 0;
    m.positions = positions.data();
    m.velocities = velocities.data();
    m.capacity_nodes = static_cast<uint32_t>(p.size() / 3);
  }
};

// The host's `filtered` buffers.
struct Output {
  std::vector<double> positions, velocities;
  clothmpc_measurement m{};

  explicit Output(int nodes) : positions(3 * nodes, -99.0), velocities(3 * nodes, -99.0) {
    m.struct_size = sizeof(m);
    m.positions = positions.data();
    m.velocities = velocities.data();
    m.capacity_nodes = static_cast<uint32_t>(nodes);
  }
};

// The positions of a 2x2 mesh (12 entries): entry i = level + 0.1 i, so every entry of a
// sequence follows the same hand-made levels, shifted.
std::vector<double> Level(double level) {
  std::vector<double> p(12);
  for (int i = 0; i < 12; ++i) p[i] = level + 0.1 * i;
  return p;
}

// Feeds levels at the capture times and returns the filtered entry 0 after each sample; checks
// that every entry i equals entry 0 + 0.1 i (the filters are linear and normalised).
std::vector<double> Feed(loader::ObserverComponent& f, const std::vector<double>& levels,
                         const std::vector<double>& times) {
  std::vector<double> out;
  for (size_t k = 0; k < levels.size(); ++k) {
    Sample s(2, 2, times[k], Level(levels[k]));
    Output o(4);
    EXPECT_EQ(f.Correct(s.m, times[k] + 0.1, &o.m), CLOTHMPC_FEEDBACK_PASSED);
    for (int i = 0; i < 12; ++i) EXPECT_NEAR(o.positions[i], o.positions[0] + 0.1 * i, kTol);
    out.push_back(o.positions[0]);
  }
  return out;
}

void ResetFlat(loader::ObserverComponent& f, int rows, int cols, double value) {
  f.Reset(Eigen::VectorXd::Constant(6 * rows * cols, value), rows, cols, 0.0);
}

TEST(FilterPlugins, AreFiltersAndEveryKeyHasADefaultAndADescription) {
  for (const char* name : {"observer/ema", "observer/sma", "observer/wma"}) {
    SCOPED_TRACE(name);
    const loader::Plugin& p = Plugins().Get(CLOTHMPC_KIND_OBSERVER, name);
    ASSERT_TRUE(p.schema.contains("properties"));
    for (auto it = p.schema["properties"].begin(); it != p.schema["properties"].end(); ++it) {
      EXPECT_TRUE(it.value().contains("default")) << it.key();
      EXPECT_TRUE(it.value().contains("description")) << it.key();
    }
    auto f = MakeFilter({{"plugin", name}});
    EXPECT_EQ(f->info().role, CLOTHMPC_OBSERVER_FILTER);
    EXPECT_EQ(f->info().n_rows, 0) << "a filter's estimate has the measurement's size";
  }
}

TEST(Ema, FollowsEquation4FiltereqWithTheDefaultAlpha) {
  auto f = MakeFilter({{"plugin", "observer/ema"}});  // α = 0.66
  ResetFlat(*f, 2, 2, 0.0);
  const std::vector<double> y = Feed(*f, {1, 2, 4}, {0.1, 0.2, 0.35});
  // y_f(1) = y(1); y_f(2) = 0.66*2 + 0.34*1; y_f(3) = 0.66*4 + 0.34*1.66.
  EXPECT_NEAR(y[0], 1.0, kTol);
  EXPECT_NEAR(y[1], 1.66, kTol);
  EXPECT_NEAR(y[2], 3.2044, kTol);
}

TEST(Ema, AlphaIsTheWeightOfTheNewestSample) {
  auto f = MakeFilter({{"plugin", "observer/ema"}, {"alpha", 0.5}});
  ResetFlat(*f, 2, 2, 0.0);
  const std::vector<double> y = Feed(*f, {1, 2, 4, 0}, {0.1, 0.2, 0.3, 0.4});
  EXPECT_NEAR(y[1], 1.5, kTol);
  EXPECT_NEAR(y[2], 2.75, kTol);
  EXPECT_NEAR(y[3], 1.375, kTol);
  auto none = MakeFilter({{"plugin", "observer/ema"}, {"alpha", 1.0}});
  ResetFlat(*none, 2, 2, 0.0);
  EXPECT_THAT(Feed(*none, {1, 2, 4}, {0.1, 0.2, 0.3}),
              ::testing::Pointwise(::testing::DoubleNear(kTol), std::vector<double>{1, 2, 4}));
}

TEST(Ema, WritesTheFilteredMeasurementWithTimesSizeFrameAndBackwardDifferenceVelocities) {
  auto f = MakeFilter({{"plugin", "observer/ema"}});
  ResetFlat(*f, 2, 2, 0.0);
  Sample a(2, 2, 0.10, Level(1.0), CLOTHMPC_FRAME_CAMERA);
  Sample b(2, 2, 0.25, Level(2.0), CLOTHMPC_FRAME_CAMERA);
  Output oa(4), ob(4);
  ASSERT_EQ(f->Correct(a.m, 0.2, &oa.m), CLOTHMPC_FEEDBACK_PASSED);
  ASSERT_EQ(f->Correct(b.m, 0.36, &ob.m), CLOTHMPC_FEEDBACK_PASSED);
  EXPECT_EQ(ob.m.capture_time_s, 0.25);
  EXPECT_EQ(ob.m.delivery_time_s, b.m.delivery_time_s);
  EXPECT_EQ(ob.m.n_rows, 2);
  EXPECT_EQ(ob.m.n_cols, 2);
  EXPECT_EQ(ob.m.frame, CLOTHMPC_FRAME_CAMERA) << "filters work in the frame they are given";
  EXPECT_EQ(ob.m.has_velocity, 1);
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(oa.velocities[i], 0.0) << "the first sample has no predecessor";
    // (1.66 - 1) / (0.25 - 0.10): the filtered positions over the capture times.
    EXPECT_NEAR(ob.velocities[i], 0.66 / 0.15, 1e-10);
  }
  // The estimate is the last filtered state [positions; velocities].
  const Eigen::VectorXd x = f->Estimate(24);
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(x[i], ob.positions[i]);
    EXPECT_EQ(x[12 + i], ob.velocities[i]);
  }
}

TEST(Sma, IsThePlainMeanOfTheLastWindow) {
  auto f = MakeFilter({{"plugin", "observer/sma"}});  // w = 3
  ResetFlat(*f, 2, 2, 0.0);
  const std::vector<double> y = Feed(*f, {1, 2, 4, 8, 16}, {0.1, 0.2, 0.3, 0.4, 0.5});
  const std::vector<double> expected = {1.0, 1.5, 7.0 / 3, 14.0 / 3, 28.0 / 3};
  EXPECT_THAT(y, ::testing::Pointwise(::testing::DoubleNear(kTol), expected));
  auto two = MakeFilter({{"plugin", "observer/sma"}, {"window_samples", 2}});
  ResetFlat(*two, 2, 2, 0.0);
  EXPECT_THAT(Feed(*two, {1, 2, 4}, {0.1, 0.2, 0.3}),
              ::testing::Pointwise(::testing::DoubleNear(kTol), std::vector<double>{1, 1.5, 3}));
}

TEST(Wma, WeighsTheNewestFirstAndNormalises) {
  auto f = MakeFilter({{"plugin", "observer/wma"}});  // [3, 2, 1]
  ResetFlat(*f, 2, 2, 0.0);
  const std::vector<double> y = Feed(*f, {1, 2, 4, 8}, {0.1, 0.2, 0.3, 0.4});
  // (3*2 + 2*1)/5, (3*4 + 2*2 + 1*1)/6, (3*8 + 2*4 + 1*2)/6.
  const std::vector<double> expected = {1.0, 8.0 / 5, 17.0 / 6, 34.0 / 6};
  EXPECT_THAT(y, ::testing::Pointwise(::testing::DoubleNear(kTol), expected));
  auto g = MakeFilter({{"plugin", "observer/wma"}, {"weights", {1, 0, 3}}});
  ResetFlat(*g, 2, 2, 0.0);
  // (1*4 + 3*1)/4 once the window is full; (1*2 + 0*1)/1 while only two samples exist.
  EXPECT_THAT(Feed(*g, {1, 2, 4}, {0.1, 0.2, 0.3}),
              ::testing::Pointwise(::testing::DoubleNear(kTol), std::vector<double>{1, 2, 1.75}));
}

TEST(Filters, ResetClearsTheHistoryAndTheEstimateIsTheResetStateUntilAMeasurement) {
  for (const char* name : {"observer/ema", "observer/sma", "observer/wma"}) {
    SCOPED_TRACE(name);
    auto f = MakeFilter({{"plugin", name}});
    ResetFlat(*f, 2, 2, 7.0);
    EXPECT_EQ(f->Estimate(24), Eigen::VectorXd::Constant(24, 7.0));
    Feed(*f, {1, 2}, {0.1, 0.2});
    ResetFlat(*f, 2, 2, 5.0);
    EXPECT_EQ(f->Estimate(24), Eigen::VectorXd::Constant(24, 5.0));
    EXPECT_NEAR(Feed(*f, {10}, {0.3})[0], 10.0, kTol)
        << "the first sample after a reset initialises";
  }
}

TEST(Filters, ANonFiniteMeasurementIsInvalidAndChangesNothing) {
  for (const char* name : {"observer/ema", "observer/sma", "observer/wma"}) {
    SCOPED_TRACE(name);
    auto f = MakeFilter({{"plugin", name}});
    ResetFlat(*f, 2, 2, 0.0);
    Feed(*f, {1}, {0.1});
    std::vector<double> p = Level(50.0);
    p[5] = std::numeric_limits<double>::quiet_NaN();
    Sample bad(2, 2, 0.2, p);
    Output o(4);
    EXPECT_EQ(f->Correct(bad.m, 0.3, &o.m), CLOTHMPC_FEEDBACK_INVALID);
    EXPECT_EQ(o.positions[0], -99.0) << "an invalid sample writes no filtered measurement";
    EXPECT_NEAR(f->Estimate(24)[0], 1.0, kTol);
    // The next valid sample filters against the last valid one, as if the NaN never came.
    EXPECT_NEAR(Feed(*f, {1}, {0.3})[0], 1.0, kTol);
  }
}

TEST(Filters, AMeshOfAnotherSizeRestartsTheHistory) {
  auto f = MakeFilter({{"plugin", "observer/ema"}});
  ResetFlat(*f, 2, 2, 0.0);
  Feed(*f, {1, 2}, {0.1, 0.2});
  Sample big(3, 3, 0.3, std::vector<double>(27, 4.0));
  Output o(9);
  ASSERT_EQ(f->Correct(big.m, 0.4, &o.m), CLOTHMPC_FEEDBACK_PASSED);
  EXPECT_EQ(o.positions[26], 4.0);
  EXPECT_EQ(o.velocities[26], 0.0);
  EXPECT_EQ(f->Estimate(54).size(), 54);
  EXPECT_THROW(f->Estimate(24), RuntimeError);
}

TEST(Filters, ASmallFilteredBufferIsAHostError) {
  auto f = MakeFilter({{"plugin", "observer/ema"}});
  ResetFlat(*f, 2, 2, 0.0);
  Sample s(2, 2, 0.1, Level(1.0));
  Output small(3);
  try {
    f->Correct(s.m, 0.2, &small.m);
    FAIL() << "expected an error";
  } catch (const RuntimeError& e) {
    EXPECT_STREQ(e.what(), "observer/ema: correct: the filtered measurement holds 3 "
                           "nodes, the measurement has 4");
  }
}

TEST(Filters, RejectBadValuesNamingTheKeyAndTheValue) {
  const std::vector<std::pair<json, std::string>> cases = {
      {{{"plugin", "observer/ema"}, {"alpha", 0}}, "/alpha = 0; expected a number in (0, 1]"},
      {{{"plugin", "observer/ema"}, {"alpha", 1.5}}, "/alpha = 1.5; expected a number in (0, 1]"},
      {{{"plugin", "observer/ema"}, {"alpha", "0.5"}},
       "/alpha = \"0.5\"; expected a number in (0, 1]"},
      {{{"plugin", "observer/ema"}, {"alpah", 0.5}}, "/alpah is not a known key (did you mean \"alpha\"?); known: alpha"},
      {{{"plugin", "observer/sma"}, {"window_samples", 0}},
       "/window_samples = 0; expected an integer in [1, 1000]"},
      {{{"plugin", "observer/sma"}, {"window_samples", 2.5}},
       "/window_samples = 2.5; expected an integer in [1, 1000]"},
      {{{"plugin", "observer/wma"}, {"weights", json::array()}},
       "/weights = []; expected an array of 1 to 1000 numbers >= 0, newest first, the first > 0"},
      {{{"plugin", "observer/wma"}, {"weights", {0, 1}}},
       "/weights/0 = 0; expected a number > 0 (the newest measurement must count)"},
      {{{"plugin", "observer/wma"}, {"weights", {1, -1}}},
       "/weights/1 = -1; expected a number >= 0"},
  };
  for (const auto& [entry, message] : cases) {
    SCOPED_TRACE(entry.dump());
    const std::string name = entry["plugin"].get<std::string>();
    try {
      MakeFilter(entry);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), name + " failed to create: " + name + ": " + message);
    }
  }
}

}  // namespace
}  // namespace clothmpc
