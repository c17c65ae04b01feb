// tools/validation_table end to end: two synthetic sessions (clothmpc synth of the linear COM)
// and two models (the one that made the recordings, and one whose rest mesh is lifted 30 cm);
// the baseline and skill columns, the pooled rows against the per-recording rows, resuming
// without re-running a replay, bad input; and one pack recording with the Gaussian recipe.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

CliResult RunTable(const std::string& args, const std::string& env = "") {
  static int counter = 0;
  const fs::path io = FreshDir("validation_table_io" + std::to_string(counter++));
  // CLOTHMPC_BIN first: a later assignment in `env` (a test of the missing binary) wins.
  const std::string cmd = "cd '" CLOTHMPC_SOURCE_DIR "' && env CLOTHMPC_BIN='" CLOTHMPC_BIN "' " + env +
                          " tools/validation_table " + args + " > '" + (io / "out").string() + "' 2> '" +
                          (io / "err").string() + "'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadFile(io / "out");
  r.err = ReadFile(io / "err");
  fs::remove_all(io);
  return r;
}

using Row = std::map<std::string, std::string>;

std::vector<std::string> Split(const std::string& line, char sep) {
  std::vector<std::string> f;
  std::stringstream s(line);
  for (std::string x; std::getline(s, x, sep);) f.push_back(x);
  return f;
}

std::vector<Row> ReadCsv(const fs::path& p, std::string* header) {
  std::istringstream in(ReadFile(p));
  std::getline(in, *header);
  const std::vector<std::string> names = Split(*header, ',');
  std::vector<Row> rows;
  for (std::string line; std::getline(in, line);) {
    const std::vector<std::string> f = Split(line, ',');
    Row r;
    for (size_t i = 0; i < names.size() && i < f.size(); ++i) r[names[i]] = f[i];
    rows.push_back(r);
  }
  return rows;
}

double D(const Row& r, const char* key) { return std::stod(r.at(key)); }

// The markdown cells of the table line that starts with `| first |`.
std::vector<std::string> Cells(const std::string& md, const std::string& first) {
  std::istringstream in(md);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| " + first + " |", 0) != 0) continue;
    std::vector<std::string> cells;
    for (const std::string& c : Split(line.substr(1), '|')) cells.push_back(c.size() >= 2 ? c.substr(1, c.size() - 2) : c);
    return cells;
  }
  return {};
}

std::string Model(double delta_l0z_m) {
  std::ostringstream s;
  s.precision(17);
  s << R"({"som": {"plugin": "model/linear_com", "n_rows": 4,
    "stiffness_n_per_m": [-41.7998405537012, -39.1879707090799, -91.4967890838762],
    "damping_n_s_per_m": [-1.72864429464933, -1.33085664353071, -2.2554123678956], "delta_l0z_m": )"
    << delta_l0z_m << "}}";
  return s.str();
}

TEST(ValidationTable, BaselineAndSkillPerRecordingAndPooledPerSession) {
  const fs::path d = FreshDir("validation_table");
  // configs/sim_lin.json's SOM is this linear COM: "match" reproduces the recordings.
  ASSERT_EQ(RunCli("synth configs/sim_lin.json --out '" + (d / "synA" / "r1").string() + "' --duration-s 3").exit_code, 0);
  ASSERT_EQ(RunCli("synth configs/sim_lin.json --out '" + (d / "synA" / "r2").string() + "' --duration-s 4").exit_code, 0);
  ASSERT_EQ(RunCli("synth configs/sim_lin.json --out '" + (d / "synB" / "r3").string() + "' --duration-s 2 --node-noise-m 0.002").exit_code, 0);
  WriteFile(d / "match.json", Model(0.0709542759848484));
  WriteFile(d / "lifted.json", Model(0.3));
  const std::string args = "--session '" + (d / "synA").string() + "' --session '" + (d / "synB").string() + "' --ts 0.02 --out '" +
                           (d / "out").string() + "' '" + (d / "match.json").string() + "' '" + (d / "lifted.json").string() + "'";
  const CliResult r = RunTable(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;

  std::string header;
  const std::vector<Row> rows = ReadCsv(d / "out" / "validation.csv", &header);
  EXPECT_EQ(header, "session,model,recording,lower_corner_rmse_m,mesh_rmse_m,reward_cm2,baseline_rmse_m,skill,beats_baseline,recordings,"
                    "horizon_s,horizon_model_m,horizon_rigid_m,horizon_constant_velocity_m,horizon_skill,horizon_beats_rigid,"
                    "turning_baseline_rmse_m,skill_vs_turning,horizon_turning_rigid_m,horizon_skill_vs_turning");
  ASSERT_EQ(rows.size(), 2u * 2 + 2 * 1 + 2 * 2);  // per recording and model, plus a pooled row per session and model
  std::map<std::string, std::vector<const Row*>> per;  // session/model -> its recordings' rows
  std::map<std::string, const Row*> pooled;
  for (const Row& row : rows) {
    const std::string key = row.at("session") + "/" + row.at("model");
    if (row.at("recording") == "pooled") {
      pooled[key] = &row;
      continue;
    }
    per[key].push_back(&row);
    EXPECT_GT(D(row, "baseline_rmse_m"), 0.001) << "the cloth swings: the rigid baseline is not exact";
    EXPECT_NEAR(D(row, "skill"), 1 - D(row, "lower_corner_rmse_m") / D(row, "baseline_rmse_m"), 1e-4 * std::abs(D(row, "skill")) + 1e-6);
    EXPECT_EQ(row.at("beats_baseline"), D(row, "skill") > 0 ? "1" : "0");
    EXPECT_EQ(row.at("recordings"), "1");
    EXPECT_NEAR(D(row, "skill_vs_turning"), 1 - D(row, "lower_corner_rmse_m") / D(row, "turning_baseline_rmse_m"),
                1e-4 * std::abs(D(row, "skill_vs_turning")) + 1e-6);
  }
  for (const std::string key : {"synA/match", "synA/lifted", "synB/match", "synB/lifted"}) {
    ASSERT_TRUE(pooled.count(key)) << key;
    const std::vector<const Row*>& recs = per[key];
    double e2 = 0, b2 = 0, skill = 0, h2 = 0, hr2 = 0;
    int beats = 0;
    for (const Row* row : recs) {
      h2 += D(*row, "horizon_model_m") * D(*row, "horizon_model_m");
      hr2 += D(*row, "horizon_rigid_m") * D(*row, "horizon_rigid_m");
      e2 += D(*row, "lower_corner_rmse_m") * D(*row, "lower_corner_rmse_m");
      b2 += D(*row, "baseline_rmse_m") * D(*row, "baseline_rmse_m");
      skill += D(*row, "skill");
      beats += row->at("beats_baseline") == "1";
    }
    const double n = static_cast<double>(recs.size());
    EXPECT_NEAR(D(*pooled[key], "lower_corner_rmse_m"), std::sqrt(e2 / n), 1e-5 * std::sqrt(e2 / n) + 1e-9) << key;
    EXPECT_NEAR(D(*pooled[key], "baseline_rmse_m"), std::sqrt(b2 / n), 1e-5 * std::sqrt(b2 / n)) << key;
    EXPECT_NEAR(D(*pooled[key], "skill"), skill / n, 1e-5 * std::abs(skill / n) + 1e-6) << key;
    EXPECT_EQ(pooled[key]->at("beats_baseline"), std::to_string(beats)) << key;
    EXPECT_EQ(pooled[key]->at("recordings"), std::to_string(recs.size())) << key;
    // The horizon: pooled RMS of the recordings' errors at it, the skill of those.
    EXPECT_NEAR(D(*pooled[key], "horizon_model_m"), std::sqrt(h2 / n), 1e-5 * std::sqrt(h2 / n) + 1e-9) << key;
    EXPECT_NEAR(D(*pooled[key], "horizon_skill"), 1 - std::sqrt(h2 / hr2), 1e-4) << key;
  }
  // The model that made the recordings beats the baseline everywhere; the lifted one nowhere.
  EXPECT_EQ(pooled["synA/match"]->at("beats_baseline"), "2");
  EXPECT_GT(D(*pooled["synA/match"], "skill"), 0.99);
  EXPECT_EQ(pooled["synA/lifted"]->at("beats_baseline"), "0");
  EXPECT_LT(D(*pooled["synB/lifted"], "skill"), 0);

  const std::string md = ReadFile(d / "out" / "validation.md");
  EXPECT_EQ(r.out, md);
  EXPECT_EQ(Cells(md, "recording"), (std::vector<std::string>{"recording", "baseline", "match", "match skill", "lifted", "lifted skill"}));
  const std::vector<std::string> r1 = Cells(md, "r1");
  ASSERT_EQ(r1.size(), 6u) << md;
  EXPECT_EQ(r1[3], "+1.00");                           // skill, no mark
  EXPECT_THAT(r1[5], ::testing::EndsWith(" ✗"));        // does not beat the baseline
  const std::vector<std::string> poolA = Cells(md, "**pooled** (2 recordings)");
  ASSERT_EQ(poolA.size(), 6u) << md;
  EXPECT_EQ(poolA[3], "+1.00 (beats 2/2)");
  EXPECT_THAT(poolA[5], HasSubstr("✗ (beats 0/2)"));
  // Against the baseline turning with the grasp: the model that made the recordings still beats it.
  const std::vector<std::string> turnA = Cells(md, "**pooled, against the rigid baseline turning with the grasp**");
  ASSERT_EQ(turnA.size(), 6u) << md;
  EXPECT_EQ(turnA[3], "+1.00 (beats 2/2)");
  EXPECT_THAT(md, HasSubstr("| rigid turning with the grasp | skill against it |"));
  EXPECT_THAT(md, HasSubstr("## synA ("));
  EXPECT_THAT(md, HasSubstr("## synB ("));
  EXPECT_THAT(md, HasSubstr("| **pooled** (1 recording) |"));

  // Resumable: a second run replays nothing and writes the same tables.
  const fs::path replay = d / "out" / "synA" / "replays" / "match" / "r1" / "replay.json";
  const auto written = fs::last_write_time(replay);
  const std::string csv = ReadFile(d / "out" / "validation.csv");
  const CliResult again = RunTable(args);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(again.err, "");
  EXPECT_EQ(fs::last_write_time(replay), written);
  EXPECT_EQ(ReadFile(d / "out" / "validation.csv"), csv);
  // Only a missing replay is run.
  fs::remove_all(d / "out" / "synB" / "replays" / "lifted");
  const CliResult one = RunTable(args);
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_EQ(one.err, "replay lifted on synB/r3\n");
  EXPECT_EQ(ReadFile(d / "out" / "validation.csv"), csv);
}

TEST(ValidationTable, BadInputIsOneLineExit2AndWritesNothing) {
  const fs::path d = FreshDir("validation_table_bad");
  fs::create_directories(d / "empty");
  WriteFile(d / "empty" / "notes.csv", "a,b\n1,2\n");
  WriteFile(d / "m.json", Model(0.07));
  const std::string out = " --out '" + (d / "out").string() + "' '" + (d / "m.json").string() + "'";
  struct Case {
    std::string args, env, err;
  };
  const std::vector<Case> cases = {
      {"--session '" + (d / "nope").string() + "'" + out, "", "--session " + (d / "nope").string() + ": no such folder"},
      {"--session '" + (d / "empty").string() + "'" + out, "",
       "--session " + (d / "empty").string() + ": no recordings (neither pack mesh CSVs, whose first line is "
                                               "rec_ns,stamp_ns,seq,n,x0,.., nor recording folders with meta.json)"},
      {"--session '" + (d / "empty").string() + "'" + out, "CLOTHMPC_BIN=" + (d / "no_clothmpc").string(),
       "the clothmpc binary is not built (looked at " + (d / "no_clothmpc").string() +
           "); build it with cmake --build build --target clothmpc, or set CLOTHMPC_BIN"},
      {"'" + (d / "out").string() + "' 0.015", "", (d / "out").string() + ": not a model config (.json file); the output folder is --out DIR and the step --ts S"},
      {"--smoothing none" + out, "", "--smoothing none: expected three_tap or gaussian"},
  };
  for (const Case& c : cases) {
    const CliResult r = RunTable(c.args, c.env);
    EXPECT_EQ(r.exit_code, 2) << c.args;
    EXPECT_EQ(r.err, "validation_table: " + c.err + "\n") << c.args;
    EXPECT_FALSE(fs::exists(d / "out")) << c.args;
  }
}

TEST(ValidationTable, APackRecordingWithTheGaussianRecipe) {
  const fs::path pack = DataPack() / "cloth_id" / "valid_2021_05_27";
  ASSERT_TRUE(fs::exists(pack)) << "the authors' data pack is missing (looked at " << DataPack() << ")";
  const fs::path d = FreshDir("validation_table_pack");
  // A session of one recording (and its calibration), linked, not copied.
  fs::create_directories(d / "one");
  fs::create_symlink(pack / "n10_traj8_1_mesh.csv", d / "one" / "n10_traj8_1_mesh.csv");
  fs::create_symlink(pack / "n10_calibration_campose.csv", d / "one" / "n10_calibration_campose.csv");
  const CliResult r = RunTable("--session '" + (d / "one").string() + "' --smoothing gaussian --out '" + (d / "out").string() +
                               "' configs/validation/linear_com_n4.json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string header;
  const std::vector<Row> rows = ReadCsv(d / "out" / "validation.csv", &header);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("recording"), "n10_traj8_1");
  // The paper's figure: 1.5 cm; the authors' LUT row with the Gaussian recipe here 1.61 cm.
  EXPECT_NEAR(D(rows[0], "lower_corner_rmse_m"), 0.0161, 0.0005);
  EXPECT_GT(D(rows[0], "baseline_rmse_m"), 0.005);
  // The no-model baselines on the same frames: rigid 1.56 cm, turning with the grasp 1.28 cm.
  EXPECT_NEAR(D(rows[0], "baseline_rmse_m"), 0.0156, 0.0005);
  EXPECT_NEAR(D(rows[0], "turning_baseline_rmse_m"), 0.0128, 0.0005);
  EXPECT_EQ(rows[1].at("recording"), "pooled");
  EXPECT_EQ(rows[1].at("lower_corner_rmse_m"), rows[0].at("lower_corner_rmse_m"));
  const nlohmann::json meta = ReadJson(d / "out" / "one" / "recordings" / "n10_traj8_1" / "meta.json");
  EXPECT_THAT(meta["processing"].dump(), HasSubstr("gaussian sigma 2 samples"));
}

}  // namespace
}  // namespace clothmpc::testing
