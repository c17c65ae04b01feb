// A finished run folder read as a run reads its config (run_record.h): a good folder, a bad
// value named by file and pointer, an unfinished run, and what a record relaxes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/run_record.h"

namespace clothmpc::runner {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

void Write(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

std::string Read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A run folder as `clothmpc run` leaves it: config.resolved.json is the shipped default scheme
// resolved by the validator (with a camera block, which the host hands to the sensor), kpis.json.
class RunRecordTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("clothmpc_run_record_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const ValidatedConfig cfg = LoadAndValidate(
        fs::path(CLOTHMPC_SOURCE_DIR) / "configs" / "default.json",
        {"/controller/ts_s=0.025", "/controller/tcp_offset_m=0.07",
         R"(/disturbances/camera_block=[{"t_start_s": 1, "t_end_s": 2, "size_m": [0.1, 0.1, 0.1], )"
         R"("center_start_m": [1, 0, 0], "center_end_m": [1, 1, 0]}])"});
    Write(config(), cfg.doc.value.dump(2) + "\n");
    Write(dir_ / "kpis.json", R"({"kpi1_m": 0.0012, "steps": 10})");
    Write(dir_ / "log.csv", "t_s\n0.025\n");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path config() const { return dir_ / "config.resolved.json"; }
  // The recorded config with the first `from` replaced by `to`.
  void Edit(const std::string& from, const std::string& to) const {
    std::string text = Read(config());
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    Write(config(), text);
  }

  fs::path dir_;
};

TEST_F(RunRecordTest, AFinishedRunReadsTypedWithItsFiles) {
  const RunRecord r = ReadRunRecord(dir_);
  EXPECT_EQ(r.spec.controller.ts_s, 0.025);
  EXPECT_EQ(r.spec.controller.tcp_offset_m, 0.07);
  EXPECT_EQ(r.spec.reference.number, 10);  // configs/default.json's
  EXPECT_EQ(r.spec.components.sensor["plugin"], "sensor/rgbd_sim");
  EXPECT_EQ(r.kpis["kpi1_m"], 0.0012);
  EXPECT_EQ(r.config_file, config());
  EXPECT_EQ(r.log_file, dir_ / "log.csv");
  EXPECT_EQ(r.kpis_file, dir_ / "kpis.json");
  EXPECT_TRUE(r.mesh_log_file.empty());
  EXPECT_TRUE(r.bag_file.empty());
  // The camera block once: the record holds it in /disturbances and, handed on by the run, in
  // the sensor's occluders; reading it does not hand it on a second time.
  ASSERT_EQ(r.spec.disturbances.camera_block.size(), 1u);
  EXPECT_EQ(r.spec.disturbances.camera_block[0]["t_end_s"], 2);
  ASSERT_EQ(r.spec.components.sensor["occluders"].size(), 1u);
  // The document is the recorded one, validated again without a change.
  EXPECT_EQ(r.cfg.doc.value, json::parse(Read(config())));
}

TEST_F(RunRecordTest, AWrongTypeNamesTheFileAndThePointer) {
  Edit("\"ts_s\": 0.025", "\"ts_s\": \"fast\"");
  try {
    ReadRunRecord(dir_);
    FAIL() << "a string /controller/ts_s was read";
  } catch (const InputError& e) {
    ASSERT_EQ(e.issues().size(), 1u) << e.what();
    EXPECT_THAT(e.issues()[0], StartsWith(config().string() + ":"));
    EXPECT_THAT(e.issues()[0], HasSubstr("/controller/ts_s = \"fast\""));
  }
}

TEST_F(RunRecordTest, AMissingKpisFileSaysTheRunDidNotFinish) {
  fs::remove(dir_ / "kpis.json");
  try {
    ReadRunRecord(dir_);
    FAIL() << "a run without kpis.json was read";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir_ / "kpis.json").string() + ": no such file; the run did not finish (kpis.json is written last)");
  }
  EXPECT_THROW(ReadRunRecord(dir_ / "missing"), InputError);
}

// What a record relaxes: a key the schema requires of a run (an older run's, or the form
// sim-vs-real gives a real run, may lack it) and the entry of a plug-in built elsewhere.
TEST_F(RunRecordTest, ARecordNeedsNoRequiredKeyAndKeepsAnUnknownPluginsEntry) {
  json doc = json::parse(Read(config()));
  doc["reference"].erase("trajectory");
  doc["sensor"] = {{"plugin", "sensor/lab_kinect"}, {"serial", "A00-123"}};
  doc["disturbances"]["camera_block"] = json::array();
  Write(config(), doc.dump(2));
  const RunRecord r = ReadRunRecord(dir_);
  EXPECT_EQ(r.spec.reference.kind, ReferenceSpec::Trajectory::kNone);
  EXPECT_EQ(r.spec.components.sensor, doc["sensor"]);
  // A value the host's schema refuses is still refused.
  doc["controller"]["horizon_steps"] = -1;
  Write(config(), doc.dump(2));
  EXPECT_THROW(ReadRunRecord(dir_), InputError);
}

}  // namespace
}  // namespace clothmpc::runner
