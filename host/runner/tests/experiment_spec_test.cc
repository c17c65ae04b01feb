// The typed experiment (experiment_spec.h): the parse of a default config, of a config with
// every section set, a bad value (the schema refuses it before the parse), and the rule that
// every default and every range is written once, in the schema (experiment_schema.cc).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/experiment_spec.h"

namespace clothmpc::runner {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// A config with only what the schema requires: every other value is the schema's default.
class ExperimentSpecTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("clothmpc_spec_test_" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
    fs::create_directories(dir_);
    config_ = dir_ / "minimal.json";
    std::ofstream(config_) << R"({
  "reference": {"trajectory": 6},
  "com": {"plugin": "model/linear_com", "n_rows": 4},
  "som": {"plugin": "model/linear_com", "n_rows": 4},
  "solver": {"plugin": "solver/sqp"}
})";
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  ValidatedConfig Load(const std::vector<std::string>& sets = {}) const { return LoadAndValidate(config_, sets); }
  // The InputError of f() ("" when it throws none).
  template <typename F>
  static std::string InputErrorOf(F&& f) {
    try {
      f();
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_, config_;
};

// Every property of the host's schema below `pointer` that has a "default", depth first
// (component entries are the plug-ins' schemas' business; /plugin_path is resolved before the
// validation, by PluginFolders, since the plug-ins it names are needed to validate).
void ForEachDefault(const json& schema, const std::string& pointer,
                    const std::function<void(const std::string&, const json&)>& f) {
  if (!schema.contains("properties")) return;
  for (const auto& [key, sub] : schema["properties"].items()) {
    const std::string p = pointer + "/" + key;
    if (sub.contains("x-component") || p == "/plugin_path") continue;
    if (sub.contains("default")) f(p, sub);
    ForEachDefault(sub, p, f);
  }
}

TEST_F(ExperimentSpecTest, ADefaultConfigGivesTheSchemasDefaults) {
  const ValidatedConfig cfg = Load();
  const ExperimentSpec s = ParseExperimentSpec(cfg.doc);
  const json& schema = ExperimentSchema()["properties"];
  const json& ctl = schema["controller"]["properties"];
  EXPECT_EQ(s.config_path, config_);
  EXPECT_EQ(s.seed, schema["seed"]["default"].get<uint64_t>());
  EXPECT_FALSE(s.wall_clock);
  EXPECT_EQ(s.reference.kind, ReferenceSpec::Trajectory::kNumbered);
  EXPECT_EQ(s.reference.number, 6);
  EXPECT_EQ(s.reference.source, "auto");
  EXPECT_EQ(s.reference.lead_steps, 0);
  EXPECT_EQ(s.controller.ts_s, ctl["ts_s"]["default"].get<double>());
  EXPECT_FALSE(s.controller.ts_s_stated);
  EXPECT_EQ(s.controller.horizon_steps, ctl["horizon_steps"]["default"].get<int>());
  EXPECT_TRUE((s.controller.q.array() == ctl["q"]["default"].get<double>()).all());
  EXPECT_TRUE((s.controller.r.array() == ctl["r"]["default"].get<double>()).all());
  EXPECT_FALSE(s.controller.kappa_set);
  EXPECT_EQ(s.controller.max_step_m, ctl["max_step_m"]["default"].get<double>());
  EXPECT_FALSE(s.controller.workspace.enabled);
  EXPECT_EQ(s.controller.parametrisation, mpc::Parametrisation::kCorners);
  EXPECT_TRUE(s.controller.rigid_link);
  EXPECT_FALSE(s.controller.state_bounds.enabled);
  EXPECT_EQ(s.controller.state_bounds.position_min_m, Eigen::Vector3d(-2, -2, -2));
  EXPECT_EQ(s.controller.tcp_offset_m, ctl["tcp_offset_m"]["default"].get<double>());
  EXPECT_EQ(s.vision.camera_pose, VisionSpec::CameraPose::kCalibrate);
  EXPECT_EQ(s.vision.calibration_duration_s, 2.0);
  EXPECT_FALSE(s.vision.offset_along_cloth_z);
  EXPECT_EQ(s.disturbances.camera_block, json::array());
  EXPECT_EQ(s.disturbances.wind.velocity_m_per_s, Eigen::Vector3d::Zero());
  EXPECT_EQ(s.output.progress, OutputSpec::Progress::kAuto);
  EXPECT_EQ(s.output.dir, "");
  EXPECT_FALSE(s.output.rosbag);
  EXPECT_EQ(s.components.observer, json({{"plugin", "observer/none"}}));
  EXPECT_TRUE(s.components.bsom.is_null());
}

// The design rule: the schema alone writes defaults and ranges. A parse that supplied a default
// of its own would still parse a document without the key; a parse that ignored a key the schema
// defaults would not notice it gone; a parse with a range of its own would refuse a bound value.
TEST_F(ExperimentSpecTest, EveryDefaultAndEveryRangeIsWrittenOnlyInTheSchema) {
  const ValidatedConfig cfg = Load();
  int defaults = 0, bounds = 0;
  ForEachDefault(ExperimentSchema(), "", [&](const std::string& pointer, const json& sub) {
    config::Document doc = cfg.doc;
    const json::json_pointer p(pointer);
    ASSERT_TRUE(doc.value.contains(p)) << pointer << ": the validator did not fill the schema's default";
    if (!sub["default"].is_object()) {  // objects get their keys' defaults
      EXPECT_EQ(doc.value[p], sub["default"]) << pointer;
    }
    doc.value[p.parent_pointer()].erase(p.back());
    EXPECT_THROW(ParseExperimentSpec(doc), RuntimeError)
        << pointer << ": parsed without the key (a default written in the parse, or a key the spec does not read)";
    ++defaults;
    for (const char* bound : {"minimum", "maximum"}) {
      if (!sub.contains(bound)) continue;
      config::Document at_bound = cfg.doc;
      at_bound.value[p] = sub[bound];
      EXPECT_NO_THROW(ParseExperimentSpec(at_bound)) << pointer << " = " << sub[bound] << " (the schema's " << bound << ")";
      ++bounds;
    }
  });
  EXPECT_GE(defaults, 35);  // every section's keys, not a walk that stopped at the top
  EXPECT_GE(bounds, 10);
}

TEST_F(ExperimentSpecTest, EverySectionSet) {
  const std::vector<std::string> sets = {
      "/description=\"every section\"", "/seed=7", "/clock=\"wall\"",
      "/reference/alignment=\"matlab\"", "/reference/source=\"project\"", "/reference/extra_hold_s=0.5",
      "/controller/ts_s=0.025", "/controller/horizon_steps=12", "/controller/q=[1,2,3]", "/controller/kappa=1",
      "/controller/penalty=\"u\"", "/controller/adaptive_q=\"per_corner\"", "/controller/max_step_m=0.02",
      R"(/controller/workspace={"min_m":[-1,-1,-1],"max_m":[1,1,1]})", "/controller/rigid_link=false",
      "/controller/link_tolerance_m2=0.001", "/controller/state_bounds/enabled=true",
      "/controller/state_bounds/position_max_m=[1,2,3]", "/controller/state_bounds/speed_max_m_per_s=0.4",
      "/controller/warm_start=\"reference\"", "/controller/timeout_s=0.1", "/controller/time_align_sequences=true",
      "/controller/tcp_offset_m=0.1",
      R"(/vision/camera_pose={"position_m":[0.1,-1.4,0],"rotation_rows":[[1,0,0],[0,0,1],[0,-1,0]]})",
      "/vision/calibration/duration_s=3", "/vision/calibration/gate=0.05", "/vision/calibration/orthonormalise=false",
      "/vision/calibration/offset_axis=\"cloth_z\"",
      R"(/disturbances/wind={"velocity_m_per_s":[1,2,0],"t_start_s":1,"t_end_s":2,"drag_coefficient":1.1,"air_density_kg_per_m3":1.3})",
      "/disturbances/observer_offset_m=[0.01,0,0]", "/output/dir=\"runs/x\"", "/output/progress=\"off\"",
      "/output/rosbag=true", R"(/bsom={"plugin":"model/linear_com","n_rows":4})"};
  const ExperimentSpec s = ParseExperimentSpec(Load(sets).doc);
  EXPECT_EQ(s.description, "every section");
  EXPECT_EQ(s.seed, 7u);
  EXPECT_TRUE(s.wall_clock);
  EXPECT_EQ(s.reference.lead_steps, 1);
  EXPECT_EQ(s.reference.source, "project");
  EXPECT_EQ(s.reference.extra_hold_s, 0.5);
  const ControllerSpec& c = s.controller;
  EXPECT_EQ(c.ts_s, 0.025);
  EXPECT_TRUE(c.ts_s_stated);
  EXPECT_EQ(c.horizon_steps, 12);
  EXPECT_EQ(c.q, (mpc::Vec6() << 1, 1, 2, 2, 3, 3).finished());
  EXPECT_TRUE(c.kappa_set);
  EXPECT_NEAR(c.r[5], 30.0, 1e-12);  // R = Q 10^kappa (structure W3)
  EXPECT_EQ(c.penalty, mpc::Penalty::kU);
  EXPECT_EQ(c.adaptive_q, mpc::AdaptiveQ::kPerCorner);
  EXPECT_EQ(c.max_step_m, 0.02);
  EXPECT_TRUE(c.workspace.enabled);
  EXPECT_EQ(c.workspace.max_m, Eigen::Vector3d(1, 1, 1));
  EXPECT_FALSE(c.rigid_link);
  EXPECT_EQ(c.link_tolerance_m2, 0.001);
  EXPECT_TRUE(c.state_bounds.enabled);
  EXPECT_EQ(c.state_bounds.position_max_m, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(c.state_bounds.speed_max_m_per_s, 0.4);
  EXPECT_EQ(c.warm_start, mpc::WarmStart::kReference);
  EXPECT_EQ(c.timeout_s, 0.1);
  EXPECT_TRUE(c.time_align_sequences);
  EXPECT_EQ(c.tcp_offset_m, 0.1);
  EXPECT_EQ(s.vision.camera_pose, VisionSpec::CameraPose::kGiven);
  EXPECT_EQ(s.vision.T_WC_given(0, 3), 0.1);
  EXPECT_EQ(s.vision.T_WC_given(2, 1), -1.0);
  EXPECT_EQ(s.vision.calibration_duration_s, 3.0);
  EXPECT_EQ(s.vision.calibration_gate, 0.05);
  EXPECT_FALSE(s.vision.calibration_orthonormalise);
  EXPECT_TRUE(s.vision.offset_along_cloth_z);
  EXPECT_EQ(s.disturbances.wind.velocity_m_per_s, Eigen::Vector3d(1, 2, 0));
  EXPECT_EQ(s.disturbances.wind.t_end_s, 2.0);
  EXPECT_EQ(s.disturbances.wind.drag_coefficient, 1.1);
  EXPECT_EQ(s.disturbances.wind.air_density_kg_per_m3, 1.3);
  EXPECT_EQ(s.disturbances.observer_offset_m, Eigen::Vector3d(0.01, 0, 0));
  EXPECT_EQ(s.output.dir, "runs/x");
  EXPECT_EQ(s.output.progress, OutputSpec::Progress::kOff);
  EXPECT_TRUE(s.output.rosbag);
  EXPECT_EQ(s.components.bsom["plugin"], "model/linear_com");
  EXPECT_EQ(&s.components.At("/bsom"), &s.components.bsom);
}

TEST_F(ExperimentSpecTest, ABadValueIsRefusedByTheSchemaBeforeTheParse) {
  const std::string e = InputErrorOf([&] { Load({"/controller/horizon_steps=0"}); });
  EXPECT_NE(e.find("/controller/horizon_steps"), std::string::npos) << "horizon_steps 0: " << e;
  EXPECT_THROW(Load({"/controller/ts_s=2"}), InputError);
  EXPECT_THROW(Load({"/output/progress=\"loud\""}), InputError);
}

TEST_F(ExperimentSpecTest, CombinationsTheSchemaCannotStateAreInputErrorsOfTheParse) {
  const ValidatedConfig tcp = Load({"/controller/parametrisation=\"tcp_pose\"", "/controller/rigid_link=false"});
  const std::string e = InputErrorOf([&] { ParseExperimentSpec(tcp.doc); });
  EXPECT_NE(e.find("/controller/parametrisation"), std::string::npos) << "tcp_pose without the rigid link: " << e;
  const ValidatedConfig box = Load({R"(/controller/workspace={"min_m":[0,0,0],"max_m":[0,1,1]})"});
  EXPECT_THROW(ParseExperimentSpec(box.doc), InputError);
  EXPECT_THROW(ParseExperimentSpec(Load({"/vision/camera_pose=\"somewhere\""}).doc), InputError);
}

TEST_F(ExperimentSpecTest, AModelledSolveTimeIsForTheDeterministicClockOnly) {
  EXPECT_EQ(ParseExperimentSpec(Load().doc).controller.solve_time_s, 0.0);
  EXPECT_EQ(ParseExperimentSpec(Load({"/controller/solve_time_s=0.06"}).doc).controller.solve_time_s, 0.06);
  const ValidatedConfig wall = Load({"/controller/solve_time_s=0.06", "/clock=\"wall\""});
  const std::string e = InputErrorOf([&] { ParseExperimentSpec(wall.doc); });
  EXPECT_NE(e.find("/controller/solve_time_s"), std::string::npos) << "a modelled solve time on the wall clock: " << e;
  EXPECT_NE(e.find("deterministic"), std::string::npos) << e;
  EXPECT_THROW(Load({"/controller/solve_time_s=-0.01"}), InputError);
}

}  // namespace
}  // namespace clothmpc::runner
