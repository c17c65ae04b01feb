// The view's data and page without a browser: what a folder is, the bad-input line, the page's
// inlined parts (the browser test, browser_test.py, checks what the page draws).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "clothmpc/common/error.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/view/view.h"

namespace clothmpc::view {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

fs::path Fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("clothmpc_view_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(ViewInput, TellsRunsRecordingsAndDiagnosesApartAndNamesWhatEachNeeds) {
  const fs::path run = Fresh("run");
  for (const char* f : {"log.csv", "kpis.json", "config.resolved.json"}) std::ofstream(run / f) << "{}";
  EXPECT_EQ(DetectInput(run), InputKind::kRun);
  const fs::path rec = Fresh("rec");
  std::ofstream(rec / "meta.json") << R"({"format": "clothmpc-recording/1"})";
  std::ofstream(rec / "mesh.csv") << "t_s\n";
  EXPECT_EQ(DetectInput(rec), InputKind::kRecording);
  const fs::path diag = Fresh("diag");
  std::ofstream(diag / "diagnosis.json") << R"({"format": "clothmpc-diagnosis/1"})";
  std::ofstream(diag / "round1_heatmap.csv") << "t_s\n";
  EXPECT_EQ(DetectInput(diag), InputKind::kDiagnosis);
  // A recording's meta.json of another format is not a recording.
  std::ofstream(rec / "meta.json") << R"({"format": "something/2"})";
  EXPECT_THAT([&] { DetectInput(rec); },
              ThrowsMessage<InputError>(HasSubstr("rec: is neither a run folder (log.csv, kpis.json, config.resolved.json), a recording")));
  EXPECT_THROW(DetectInput(rec / "missing"), InputError);
  fs::remove_all(run.parent_path());
}

// A run folder of one logged step: config.resolved.json is the shipped default scheme resolved by
// the validator with another T_s and Δh, so that the page can only show them if it takes the
// run's settings (not a default of its own).
fs::path OneStepRun(const std::string& name) {
  const fs::path run = Fresh(name);
  const runner::ValidatedConfig cfg = runner::LoadAndValidate(fs::path(CLOTHMPC_SOURCE_DIR) / "configs" / "default.json",
                                                              {"/controller/ts_s=0.025", "/controller/tcp_offset_m=0.07"});
  std::ofstream(run / "config.resolved.json") << cfg.doc.value.dump(2) << "\n";
  std::ofstream(run / "kpis.json") << R"({"trajectory": "traj10", "kpi1_m": 0.001})";
  std::string header = "t_s", row = "0.025";
  for (const char* prefix : {"ref_", "y_", "vis_", "est_", "cmd_"}) {
    for (const char* side : {"L", "R"}) {
      for (const char* axis : {"x", "y", "z"}) header += std::string(",") + prefix + axis + side + "_m", row += ",0";
    }
  }
  for (const char* prefix : {"tcp_act_", "tcp_des_"}) {
    for (const char* k : {"x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"}) header += std::string(",") + prefix + k, row += ",0";
  }
  std::ofstream(run / "log.csv") << header << "\n" << row << "\n";
  return run;
}

TEST(ViewData, ARunShowsItsOwnSettingsAndCamera) {
  const fs::path run = OneStepRun("settings");
  const nlohmann::json d = RunData(run);
  EXPECT_EQ(d["ts_s"], 0.025);
  EXPECT_EQ(d["tcp_offset_m"], 0.07);
  EXPECT_EQ(d["title"], "run settings (traj10)");
  // configs/default.json's sensor/rgbd_sim camera, its other keys the plug-in's defaults.
  EXPECT_EQ(d["camera"]["position_m"], nlohmann::json({0.1, -1.4, 0.0}));
  EXPECT_TRUE(d["camera"].contains("fx_px"));
  // A value the schema refuses is named by file and pointer.
  std::ifstream in(run / "config.resolved.json");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string ts = "\"ts_s\": 0.025";
  ASSERT_NE(text.find(ts), std::string::npos);
  text.replace(text.find(ts), ts.size(), "\"ts_s\": -1");
  std::ofstream(run / "config.resolved.json") << text;
  EXPECT_THAT([&] { RunData(run); }, ThrowsMessage<InputError>(HasSubstr((run / "config.resolved.json").string() + ": /controller/ts_s = -1")));
  fs::remove_all(run.parent_path());
}

TEST(ViewPage, InlinesThreeJsAndTheDataAndKeepsScriptTagsInStringsAsData) {
  nlohmann::json d = {{"kind", "run"}, {"title", "a </script><b>title"}, {"t_s", {0.02}}};
  const std::string page = RenderPage(d);
  EXPECT_THAT(page, HasSubstr("REVISION=\"111\""));  // Debian's three.js r111, inlined
  EXPECT_THAT(page, HasSubstr("a <\\/script><b>title"));
  EXPECT_EQ(page.find("/*CLOTHMPC_DATA*/"), std::string::npos);
  EXPECT_EQ(page.find("/*CLOTHMPC_THREE*/"), std::string::npos);
  // Exactly the page's own three closing script tags: the data cannot close one.
  size_t closing = 0;
  for (size_t at = page.find("</script>"); at != std::string::npos; at = page.find("</script>", at + 1)) ++closing;
  EXPECT_EQ(closing, 3u);
  // Nothing is fetched: no external script, style sheet or image.
  for (const char* external : {"<script src", "<link", "<img", "@import"}) EXPECT_EQ(page.find(external), std::string::npos) << external;
}

TEST(ViewData, MeshLayerIsNodeMajorFloat32) {
  const double frame[6] = {1, 2, 10, 20, 100, 200};  // 2 nodes: x.., y.., z..
  const nlohmann::json l = MeshLayerJson(1, 2, {0.5}, {frame});
  EXPECT_EQ(l["frames"], 1);
  // float32 of 1, 10, 100, 2, 20, 200.
  EXPECT_EQ(l["positions_f32"], "AACAPwAAIEEAAMhCAAAAQAAAoEEAAEhD");
}

}  // namespace
}  // namespace clothmpc::view
