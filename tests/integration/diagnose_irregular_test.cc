// Recordings as the world gives them (docs/discrepancy.md "Recordings with camera frame times"): frame
// times jittered and with gaps, a command track at its own rate. The model steps at its own Ts
// and is compared at each frame's own time (the model interpolated, never the data); the noise
// is estimated on the irregular frames; a canonical recording is trimmed, resampled and resized
// only when asked, and its frames with a narrow grasped edge dropped; bad timing is one line,
// exit 2, nothing written.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using nlohmann::json;

std::vector<double> FrameTimes(const fs::path& csv) {
  std::ifstream in(csv);
  std::vector<double> t;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) t.push_back(std::stod(line.substr(0, line.find(','))));
  return t;
}

constexpr const char* kCamera = " --frame-interval-s 0.08:0.125 --drop-fraction 0.05";

TEST(IrregularFrames, SynthWritesCameraFrameTimesAndACommandAtTheStep) {
  const fs::path dir = FreshDir("irregular_synth");
  const CliResult s = RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "rec").string() + "' --seed 4" + kCamera);
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const std::vector<double> t = FrameTimes(dir / "rec" / "mesh.csv");
  ASSERT_GT(t.size(), 40u);
  int gaps = 0;
  for (size_t k = 1; k < t.size(); ++k) {
    const double d = t[k] - t[k - 1];
    EXPECT_GE(d, 0.08 - 1e-9) << k;
    EXPECT_LE(d, 2 * 0.125 + 1e-9) << k;  // one lost frame at most between two (5 %)
    gaps += d > 0.125 + 1e-9 ? 1 : 0;
  }
  EXPECT_GE(gaps, 1);  // some frames were lost
  EXPECT_EQ(FrameTimes(dir / "rec" / "grasp.csv").size(), 301u);  // the command at Ts 20 ms
  fs::remove_all(dir);
}

TEST(IrregularFrames, TheSameModelReplaysCameraFramesExactly) {
  // The FEM of fem5.json seen without noise at camera times: replayed by the same config, the
  // model steps at 20 ms and is interpolated at each frame the way the data were; it agrees to
  // the model's own reproducibility.
  const fs::path dir = FreshDir("irregular_replay");
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "rec").string() +
                   "' --set '/sensor={\"plugin\": \"sensor/ideal\"}'" + kCamera).exit_code, 0);
  const CliResult r = RunCli("replay configs/diagnose/fem5.json --recording '" + (dir / "rec").string() + "' --drive mesh --out '" +
                             (dir / "m").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = ReadJson(dir / "m" / "replay.json");
  EXPECT_EQ(j["frames_uniform_at_model_step"], false);
  // Steps of 20 ms up to the last frame, whatever the frames.
  const std::vector<double> t = FrameTimes(dir / "rec" / "mesh.csv");
  EXPECT_EQ(j["model_steps"].get<int>(), static_cast<int>(std::ceil(t.back() / 0.02 - 1e-9)));
  EXPECT_LT(j["mesh_rmse_m"].get<double>(), 5e-3);  // the mesh drive interpolates the corners between frames
  const CliResult c = RunCli("replay configs/diagnose/fem5.json --recording '" + (dir / "rec").string() + "' --out '" +
                             (dir / "c").string() + "'");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_LT(ReadJson(dir / "c" / "replay.json")["mesh_rmse_m"].get<double>(), 1e-6);  // the command drives it as it did
  fs::remove_all(dir);
}

TEST(IrregularFrames, DiagnoseReadsTheNoiseOnCameraFrames) {
  const fs::path dir = FreshDir("irregular_noise");
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "rec").string() + "' --node-noise-m 0.003" + kCamera).exit_code, 0);
  const CliResult d = RunCli("diagnose configs/diagnose/fem5.json --recording '" + (dir / "rec").string() + "' --out '" +
                             (dir / "d").string() + "' --max-effects 0 --no-plot --quiet");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const json j = ReadJson(dir / "d" / "diagnosis.json");
  // 3 mm of white noise on top of the simulated Kinect's (about 0.4 mm white).
  EXPECT_NEAR(j["noise_sigma_m"].get<double>(), 0.003, 0.0006);
  EXPECT_EQ(j["frames_uniform_at_model_step"], false);
  EXPECT_EQ(j["model_ts_s"], 0.02);
  const CliResult given = RunCli("diagnose configs/diagnose/fem5.json --recording '" + (dir / "rec").string() + "' --out '" +
                                 (dir / "g").string() + "' --max-effects 0 --no-plot --quiet --noise-m 0.0025");
  ASSERT_EQ(given.exit_code, 0) << given.err;
  EXPECT_EQ(ReadJson(dir / "g" / "diagnosis.json")["noise_sigma_m"], 0.0025);
  EXPECT_EQ(ReadJson(dir / "g" / "diagnosis.json")["noise_sigma_given"], true);
  fs::remove_all(dir);
}

TEST(IrregularFrames, ImportTrimsResamplesAndResizesACanonicalRecordingWhenAsked) {
  const fs::path dir = FreshDir("irregular_import");
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "rec").string() + "'" + kCamera).exit_code, 0);
  const CliResult i = RunCli("import '" + (dir / "rec").string() + "' --out '" + (dir / "u").string() +
                             "' --trim-s 1:5 --ts 0.02 --resize 4");
  ASSERT_EQ(i.exit_code, 0) << i.err;
  const json meta = ReadJson(dir / "u" / "meta.json");
  EXPECT_EQ(meta["n_rows"], 4);
  ASSERT_EQ(meta["processing"].size(), 3u);
  EXPECT_EQ(meta["processing"][0]["step"], "trim");
  EXPECT_EQ(meta["processing"][1]["step"], "resample");
  EXPECT_EQ(meta["processing"][2]["step"], "resize");
  const std::vector<double> t = FrameTimes(dir / "u" / "mesh.csv");
  ASSERT_GT(t.size(), 150u);
  EXPECT_GE(t.front(), 1.0);
  EXPECT_LE(t.back(), 5.0);
  for (size_t k = 1; k < t.size(); ++k) EXPECT_NEAR(t[k] - t[k - 1], 0.02, 1e-9);
  const std::vector<double> g = FrameTimes(dir / "u" / "grasp.csv");
  EXPECT_GE(g.front(), 1.0 - 1e-9);
  EXPECT_LE(g.back(), 5.0 + 1e-9);
  // Nothing asked, nothing changed: the frames are the camera's.
  ASSERT_EQ(RunCli("import '" + (dir / "rec").string() + "' --out '" + (dir / "same").string() + "'").exit_code, 0);
  EXPECT_EQ(FrameTimes(dir / "same" / "mesh.csv"), FrameTimes(dir / "rec" / "mesh.csv"));
  fs::remove_all(dir);
}

// A CSV file's lines, and the file written back from them.
std::vector<std::string> Lines(const fs::path& csv) {
  std::ifstream in(csv);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

void WriteLines(const fs::path& csv, const std::vector<std::string>& lines) {
  std::ostringstream out;
  for (const std::string& l : lines) out << l << "\n";
  WriteFile(csv, out.str());
}

// Rewrites mesh.csv with the grasped edge of frames [first, last) shortened to `edge_m` along x
// (the top row's right corner moved towards its left one), as a camera sees a cloth turned
// edge-on. A 5 x 5 mesh: the top row's corners are nodes 20 and 24.
void NarrowTheEdge(const fs::path& csv, size_t first, size_t last, double edge_m) {
  std::vector<std::string> lines = Lines(csv);
  for (size_t k = first; k < last; ++k) {
    std::vector<std::string> cells;
    std::stringstream row(lines.at(k + 1));
    for (std::string c; std::getline(row, c, ',');) cells.push_back(c);
    cells.at(1 + 24) = std::to_string(std::stod(cells.at(1 + 20)) + edge_m);
    cells.at(1 + 25 + 24) = cells.at(1 + 25 + 20);
    cells.at(1 + 50 + 24) = cells.at(1 + 50 + 20);
    std::string joined;
    for (size_t c = 0; c < cells.size(); ++c) joined += (c ? "," : "") + cells[c];
    lines[k + 1] = joined;
  }
  WriteLines(csv, lines);
}

TEST(IrregularFrames, ImportDropsTheFramesWhoseGraspedEdgeIsNarrowAndKeepsTheGaps) {
  const fs::path dir = FreshDir("irregular_edge");
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "rec").string() + "'" + kCamera).exit_code, 0);
  NarrowTheEdge(dir / "rec" / "mesh.csv", 20, 30, 0.05);
  const std::vector<double> t = FrameTimes(dir / "rec" / "mesh.csv");
  const CliResult i = RunCli("import '" + (dir / "rec").string() + "' --out '" + (dir / "kept").string() + "' --min-edge-m 0.2");
  ASSERT_EQ(i.exit_code, 0) << i.err;
  const json meta = ReadJson(dir / "kept" / "meta.json");
  ASSERT_EQ(meta["processing"].back()["step"], "drop_narrow_edge");
  EXPECT_EQ(meta["processing"].back()["frames_dropped"], 10);
  std::vector<double> expected(t.begin(), t.begin() + 20);
  expected.insert(expected.end(), t.begin() + 30, t.end());
  EXPECT_EQ(FrameTimes(dir / "kept" / "mesh.csv"), expected);  // the camera's times, with the gap
  EXPECT_TRUE(fs::exists(dir / "kept" / "grasp.csv"));
  // Every command reads the gap: the model steps through it, compared at the frames left.
  const CliResult r = RunCli("replay configs/diagnose/fem5.json --recording '" + (dir / "kept").string() + "' --out '" +
                             (dir / "r").string() + "' --no-horizon");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadJson(dir / "r" / "replay.json")["frames"], static_cast<int>(expected.size()));
  // An edge every frame is narrower than, a length that is none: one line, exit 2, nothing written.
  for (const std::string& bad : {std::string(" --min-edge-m 5"), std::string(" --min-edge-m -1")}) {
    const CliResult b = RunCli("import '" + (dir / "rec").string() + "' --out '" + (dir / "never").string() + "'" + bad);
    EXPECT_EQ(b.exit_code, 2) << bad;
    EXPECT_THAT(b.err, HasSubstr("--min-edge-m")) << bad;
    EXPECT_EQ(std::count(b.err.begin(), b.err.end(), '\n'), 1) << b.err;
    EXPECT_FALSE(fs::exists(dir / "never"));
  }
  fs::remove_all(dir);
}

// Rewrites mesh.csv with frame `k`'s time set to `t`.
void SetFrameTime(const fs::path& csv, size_t k, double t) {
  std::vector<std::string> lines = Lines(csv);
  std::string& line = lines.at(k + 1);
  line = std::to_string(t) + line.substr(line.find(','));
  WriteLines(csv, lines);
}

TEST(IrregularFrames, BadTimingIsOneLineExit2AndWritesNothing) {
  const fs::path dir = FreshDir("irregular_bad");
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir / "rec").string() + "'" + kCamera).exit_code, 0);
  // Frames that go backwards.
  fs::copy(dir / "rec", dir / "back", fs::copy_options::recursive);
  const std::vector<double> t = FrameTimes(dir / "back" / "mesh.csv");
  SetFrameTime(dir / "back" / "mesh.csv", 10, t[8]);
  for (const std::string& cmd : {"diagnose configs/diagnose/fem5.json --no-plot --recording '" + (dir / "back").string() + "' --out '" + (dir / "out").string() + "'",
                                "replay configs/diagnose/fem5.json --recording '" + (dir / "back").string() + "' --out '" + (dir / "out").string() + "'"}) {
    const CliResult r = RunCli(cmd);
    EXPECT_EQ(r.exit_code, 2) << cmd;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr("mesh.csv"));
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
  // A command that stops before the last frame: trimmed to its first 3 s.
  fs::copy(dir / "rec", dir / "short_cmd", fs::copy_options::recursive);
  {
    std::ifstream in(dir / "short_cmd" / "grasp.csv");
    std::ostringstream kept;
    std::string line;
    std::getline(in, line);
    kept << line << "\n";
    while (std::getline(in, line)) {
      if (std::stod(line.substr(0, line.find(','))) <= 3.0) kept << line << "\n";
    }
    in.close();
    WriteFile(dir / "short_cmd" / "grasp.csv", kept.str());
  }
  const CliResult s = RunCli("diagnose configs/diagnose/fem5.json --no-plot --recording '" + (dir / "short_cmd").string() + "' --out '" +
                             (dir / "out").string() + "'");
  EXPECT_EQ(s.exit_code, 2);
  EXPECT_EQ(std::count(s.err.begin(), s.err.end(), '\n'), 1) << s.err;
  EXPECT_THAT(s.err, HasSubstr("short_cmd/grasp.csv: covers 0 s to 3 s"));
  EXPECT_THAT(s.err, HasSubstr("expected a track that covers every frame"));
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace clothmpc::testing
