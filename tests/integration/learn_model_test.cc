// `clothmpc learn model` end to end on the authors' data (a tiny run: a few epochs on one
// recording), and its bad-input lines (exit 2, nothing written).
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

// One recording, 10 samples, 3 epochs: ~1 s.
const std::string kTiny =
    "configs/learn/linear_com_n4_ts15.json --quiet --set /epochs=3 --set /samples=10 "
    "--set '/recordings=[\"data:cloth_id/train_2021_06_23/n4_traj8_1_mesh.csv\"]'";

#define REQUIRE_DATA_PACK()                                                                     \
  ASSERT_TRUE(fs::exists(DataPack() / "cloth_id" / "train_2021_06_23" / "n4_traj8_1_mesh.csv")) \
      << "the authors' data pack is missing (looked at " << DataPack() << "); this test did not run"

std::vector<double> CsvRow(const std::string& line) {
  std::vector<double> v;
  std::stringstream s(line);
  for (std::string f; std::getline(s, f, ',');) v.push_back(std::stod(f));
  return v;
}

TEST(LearnModel, TinyRepsRunWritesTheLutRowAndResumes) {
  REQUIRE_DATA_PACK();
  const fs::path out = FreshDir("learn_tiny");
  const CliResult r = RunCli("learn model " + kTiny + " --out '" + out.string() + "' -j 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The LUT row: n, Ts and the 7 physical parameters, the signs the model requires.
  const std::vector<double> row = CsvRow(ReadFile(out / "lut_row.csv"));
  ASSERT_EQ(row.size(), 9u);
  EXPECT_EQ(row[0], 4);
  EXPECT_EQ(row[1], 0.015);
  for (int i = 2; i < 8; ++i) EXPECT_LE(row[i], 0) << "k and b multiply the Laplacian: <= 0";
  EXPECT_GE(row[8], 0);
  const nlohmann::json res = ReadJson(out / "result.json");
  // 3 epochs x (10 samples + the mean's rollout); an all-saturated draw repeats 10 more.
  EXPECT_GE(res["rollouts"].get<int>(), 33);
  EXPECT_EQ((res["rollouts"].get<int>() - 33) % 10, 0);
  EXPECT_EQ(res["details"]["epochs"], 3);
  // The reported reward is the replay of the learned θ: recompute it with `clothmpc replay`.
  const fs::path rec = out / "rec";
  ASSERT_EQ(RunCli("import '" + (DataPack() / "cloth_id/train_2021_06_23/n4_traj8_1_mesh.csv").string() +
                   "' --out '" + rec.string() + "' --ts 0.015").exit_code, 0);
  const nlohmann::json& th = res["theta"];
  std::ostringstream entry;
  entry.precision(17);
  entry << "{\"plugin\": \"model/linear_com\", \"n_rows\": 4, \"local_frame\": false, \"stiffness_n_per_m\": ["
        << th["kx_n_per_m"].get<double>() << ", " << th["ky_n_per_m"].get<double>() << ", " << th["kz_n_per_m"].get<double>()
        << "], \"damping_n_s_per_m\": [" << th["bx_n_s_per_m"].get<double>() << ", " << th["by_n_s_per_m"].get<double>()
        << ", " << th["bz_n_s_per_m"].get<double>() << "], \"delta_l0z_m\": " << th["delta_l0z_m"].get<double>() << "}";
  WriteFile(out / "replay.json", "{\"som\": " + entry.str() + "}");
  const CliResult rp = RunCli("replay '" + (out / "replay.json").string() + "' --recording '" + rec.string() +
                              "' --out '" + (out / "replay").string() + "'");
  ASSERT_EQ(rp.exit_code, 0) << rp.err;
  // Same θ, same recording and processing: the same reward up to the 17-digit round trip.
  EXPECT_NEAR(ReadJson(out / "replay" / "replay.json")["reward_cm2"].get<double>(), res["reward_cm2"].get<double>(),
              1e-9 * std::abs(res["reward_cm2"].get<double>()));
  // Resume: 2 more epochs continue from epoch 3; epochs 1-3 are not touched.
  const std::string epoch3 = ReadFile(out / "epochs" / "epoch_0003_distribution.csv");
  const CliResult again = RunCli("learn model " + kTiny + " --set /epochs=5 --out '" + out.string() + "'");
  ASSERT_NE(again.exit_code, 0) << "a different /epochs is a different config: refused";
  EXPECT_NE(again.err.find("config.resolved.json: this folder holds a run of another config (first difference at /epochs)"),
            std::string::npos) << again.err;
  // The same config continues a killed run: remove the last epoch's marker and run it again.
  fs::remove(out / "epochs" / "epoch_0003_distribution.csv");
  const CliResult resumed = RunCli("learn model " + kTiny + " --out '" + out.string() + "' -j 1");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(ReadFile(out / "epochs" / "epoch_0003_distribution.csv"), epoch3) << "the resumed epoch differs";
  EXPECT_EQ(ReadJson(out / "result.json")["details"]["resumed_from_epoch"], 2);
  EXPECT_EQ(ReadJson(out / "result.json")["reward_cm2"], res["reward_cm2"]);
}

TEST(LearnModel, NloptLearnerRunsOnTheSameReward) {
  REQUIRE_DATA_PACK();
  const fs::path out = FreshDir("learn_bobyqa");
  const CliResult r = RunCli("learn model " + kTiny + " --set /learner=bobyqa --set /nlopt/max_evaluations=40 --out '" +
                             out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json res = ReadJson(out / "result.json");
  EXPECT_EQ(res["rollouts"], 40);
  // BOBYQA's first evaluation is μ0; its best can only be better.
  const std::string ev = ReadFile(out / "evaluations.csv");
  const std::string first = ev.substr(ev.find('\n') + 1);
  const std::vector<double> e1 = CsvRow(first.substr(0, first.find('\n')));
  EXPECT_GE(res["reward_cm2"].get<double>(), e1[2]);
}

// -j 2 replays the recordings of each evaluation in parallel (BOBYQA asks for one θ at a time):
// every evaluation, and so the result, is the same as one recording after the other.
TEST(LearnModel, ASequentialLearnerReplaysItsRecordingsInParallelWithTheSameResult) {
  REQUIRE_DATA_PACK();
  const std::string two = kTiny + " --set /learner=bobyqa --set /nlopt/max_evaluations=12 --set '/recordings=["
                                  "\"data:cloth_id/train_2021_06_23/n4_traj8_1_mesh.csv\", \"data:cloth_id/train_2021_06_23/n4_traj9_1_mesh.csv\"]'";
  const fs::path seq = FreshDir("learn_bobyqa_j1"), par = FreshDir("learn_bobyqa_j2");
  const CliResult r1 = RunCli("learn model " + two + " --out '" + seq.string() + "'");
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  const CliResult r2 = RunCli("learn model " + two + " -j 2 --out '" + par.string() + "'");
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const nlohmann::json a = ReadJson(seq / "result.json"), b = ReadJson(par / "result.json");
  EXPECT_EQ(a["parallel"], "recordings");
  EXPECT_EQ(b["threads"], 2);
  ASSERT_EQ(b["recordings"].size(), 2u);
  EXPECT_EQ(b["theta"], a["theta"]);
  EXPECT_EQ(b["reward_cm2"], a["reward_cm2"]);
  EXPECT_EQ(b["recordings"], a["recordings"]);
  auto without_time = [](const std::string& csv) {  // evaluation,elapsed_s,reward,...: drop elapsed_s
    std::string out;
    std::istringstream in(csv);
    for (std::string line; std::getline(in, line);) {
      const size_t c1 = line.find(','), c2 = line.find(',', c1 + 1);
      out += line.substr(0, c1) + line.substr(c2) + "\n";
    }
    return out;
  };
  EXPECT_EQ(without_time(ReadFile(par / "evaluations.csv")), without_time(ReadFile(seq / "evaluations.csv")));
}

TEST(LearnModel, APackMeshRecordingIsKnownByItsHeaderNotItsName) {
  REQUIRE_DATA_PACK();
  const fs::path d = FreshDir("learn_by_content");
  const fs::path pack = DataPack() / "cloth_id" / "train_2021_06_23";
  fs::create_symlink(pack / "n4_traj8_1_mesh.csv", d / "take_A.csv");
  fs::create_symlink(pack / "n4_calibration_campose.csv", d / "n4_calibration_campose.csv");
  const std::string tiny = "configs/learn/linear_com_n4_ts15.json --quiet --set /epochs=1 --set /samples=4 ";
  const CliResult r = RunCli("learn model " + tiny + "--set '/recordings=[\"" + (d / "take_A.csv").string() + "\"]' --out '" +
                             (d / "out").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadJson(d / "out" / "result.json")["recordings"][0]["recording"], "take_A");
  // A CSV that is not a mesh recording says what it is.
  const CliResult bad = RunCli("learn model " + tiny + "--set '/recordings=[\"" + (d / "n4_calibration_campose.csv").string() +
                               "\"]' --out '" + (d / "bad").string() + "'");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("n4_calibration_campose.csv: columns rec_ns,px,py,pz,...; expected a recording folder (meta.json) or a pack "
                         "mesh CSV (first line rec_ns,stamp_ns,seq,n,x0,..,y0,..,z0,..)"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(d / "bad"));
}

TEST(LearnModel, BadInputIsOneLineExit2AndWritesNothing) {
  const fs::path out = FreshDir("learn_bad");
  fs::remove_all(out);
  struct Case {
    std::string set, expect;
  };
  const std::vector<Case> cases = {
      {"/epoch=3", "/epoch = 3; unknown key"},
      {"/learner=cmaes", "/learner = \"cmaes\""},
      {"/parameters/mean=[1,2]", "/parameters/mean = [1,2]; expected 7 numbers, one per parameter of model/linear_com (kx_n_per_m"},
      {"/parameters/variance/0=-1", "/parameters/variance/0 = -1"},
      {"/ts_s=0", "/ts_s = 0"},
      {"/model/n_rows=5", "/model/n_rows = 5; expected the learning run's n = 4"},
      {"/recordings/0=nothing_here", "/recordings/0 = \"nothing_here\""},
      // Two --set in one case (the quotes close and reopen): NLopt's initial step must fit the box.
      {"/learner=bobyqa' --set '/parameters/variance/6=1000",
       "/parameters/variance/6 = 1000; expected an initial step sqrt(variance) (here 31.622777) of at most half the box of delta_l0z_m (30.000000)"},
      {"/objective=horizon' --set '/horizon/start=soon", "/horizon/start = \"soon\""},
      {"/objective=closed_loop", "/objective = \"closed_loop\""},
  };
  for (const Case& c : cases) {
    const CliResult r = RunCli("learn model configs/learn/linear_com_n4_ts15.json --set '" + c.set + "' --out '" + out.string() + "'");
    EXPECT_EQ(r.exit_code, 2) << c.set << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.set << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.set << ": one line, got " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.set << ": something was written";
  }
  EXPECT_EQ(RunCli("learn model").exit_code, 2);
  EXPECT_EQ(RunCli("learn model a.json -j 0").exit_code, 2);
  EXPECT_EQ(RunCli("learn --help").exit_code, 0);
}

TEST(LearnModel, PerRecordingRunsAreCombinedByTheAuthorsWeightedMean) {
  REQUIRE_DATA_PACK();
  const fs::path out = FreshDir("learn_per_recording");
  const std::string recs = "--set '/recordings=[\"data:cloth_id/train_2021_06_23/n4_traj8_1_mesh.csv\", "
                           "\"data:cloth_id/train_2021_06_23/n4_traj9_1_mesh.csv\"]'";
  const CliResult r = RunCli("learn model configs/learn/linear_com_n4_ts15.json --quiet --set /epochs=2 --set /samples=10 " +
                             recs + " --per-recording --out '" + out.string() + "' -j 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json res = ReadJson(out / "result.json");
  ASSERT_EQ(res["per_recording_runs"].size(), 2u);
  // The combination is a convex one: every parameter lies between the two runs' values.
  const nlohmann::json a = ReadJson(out / "per_recording" / "n4_traj8_1" / "result.json")["theta"];
  const nlohmann::json b = ReadJson(out / "per_recording" / "n4_traj9_1" / "result.json")["theta"];
  for (auto it = res["theta"].begin(); it != res["theta"].end(); ++it) {
    const double lo = std::min(a[it.key()].get<double>(), b[it.key()].get<double>());
    const double hi = std::max(a[it.key()].get<double>(), b[it.key()].get<double>());
    EXPECT_GE(it.value().get<double>(), lo - 1e-12 * std::abs(lo)) << it.key();
    EXPECT_LE(it.value().get<double>(), hi + 1e-12 * std::abs(hi)) << it.key();
  }
  EXPECT_EQ(res["recordings"].size(), 2u);
  EXPECT_TRUE(std::isfinite(res["reward_cm2"].get<double>()));
}

TEST(LearnModel, FreeParametersAreLearnedTheOthersStayAndHeldOutRecordingsAreScored) {
  REQUIRE_DATA_PACK();
  const fs::path out = FreshDir("learn_free");
  const CliResult r = RunCli("learn model " + kTiny +
                             " --set '/parameters/free=[\"kx_n_per_m\", \"kz_n_per_m\"]'"
                             " --set '/validation_recordings=[\"data:cloth_id/valid_2021_05_27/n10_traj8_1_mesh.csv\"]'"
                             " --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json res = ReadJson(out / "result.json");
  EXPECT_EQ(res["free"], nlohmann::json::array({"kx_n_per_m", "kz_n_per_m"}));
  EXPECT_EQ(res["theta_norm"].size(), 2u);
  // The fixed ones are the initial mean ⊙ scale of configs/learn/linear_com_n4_ts15.json.
  EXPECT_DOUBLE_EQ(res["theta"]["ky_n_per_m"].get<double>(), -1.5 * 100);
  EXPECT_DOUBLE_EQ(res["theta"]["delta_l0z_m"].get<double>(), 4 * 0.01);
  ASSERT_EQ(res["validation"].size(), 1u);
  EXPECT_GT(res["validation"][0]["lower_corner_rmse_m_learned"].get<double>(), 0);
  EXPECT_GT(res["validation"][0]["lower_corner_rmse_m_initial"].get<double>(), 0);
  const CliResult bad = RunCli("learn model " + kTiny + " --set '/parameters/free=[\"kq\"]' --out '" + (out / "bad").string() + "'");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("/parameters/free/0 = \"kq\"; expected a parameter of model/linear_com named once"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(out / "bad"));
}

TEST(LearnModel, AllReportListsTheRowsNotLearnedYetAndLearnsNothing) {
  REQUIRE_DATA_PACK();
  const fs::path out = FreshDir("learn_all_report");
  const CliResult r = RunCli("learn model --all --report --quiet --out '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string md = ReadFile(out / "report.md");
  EXPECT_NE(md.find("8 of 8 pending"), std::string::npos) << md;
  EXPECT_NE(md.find("| 4 | 15 | **clothmpc** | pending |"), std::string::npos) << md;
  // The authors' rows are still evaluated on the validation session.
  EXPECT_NE(md.find("| 4 | 15 | authors | -123.2 |"), std::string::npos) << md;
  EXPECT_EQ(ReadFile(out / "ThetaMdl_LUT.csv"), "");
  EXPECT_FALSE(fs::exists(out / "n4_ts15")) << "--report learns nothing";

  // The no-model baseline beside every row: per recording, its skill, and pooled.
  EXPECT_NE(md.find("| RMSE traj 8–9 | RMSE all | baseline all | skill all |"), std::string::npos) << md;
  EXPECT_NE(md.find("## Against the no-model baseline, per validation recording"), std::string::npos) << md;
  EXPECT_NE(md.find("| 4 | 15 | baseline RMSE cm | "), std::string::npos) << md;
  EXPECT_NE(md.find("| 4 | 15 | authors skill | "), std::string::npos) << md;
  std::istringstream csv(ReadFile(out / "report.csv"));
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> names;
  for (std::stringstream h(line); std::getline(h, line, ',');) names.push_back(line);
  std::vector<std::string> recordings;
  for (const std::string& c : names) {
    if (c.rfind("skill_n10_", 0) == 0) recordings.push_back(c.substr(6));
  }
  ASSERT_EQ(recordings.size(), 11u) << "every mesh recording of valid_2021_05_27";
  int rows = 0;
  std::map<std::string, double> n4_ts15;
  while (std::getline(csv, line)) {
    std::map<std::string, std::string> row;
    std::stringstream f(line);
    for (size_t i = 0; i < names.size() && std::getline(f, line, ','); ++i) row[names[i]] = line;
    ASSERT_EQ(row["who"], "authors") << "ours are pending";
    ++rows;
    double sum_skill = 0, sum_baseline = 0;
    int beats = 0;
    for (const std::string& r : recordings) {
      const double e = std::stod(row["rmse_" + r + "_m"]), b = std::stod(row["baseline_rmse_" + r + "_m"]), k = std::stod(row["skill_" + r]);
      EXPECT_GT(b, 0.005) << r;
      EXPECT_NEAR(k, 1 - e / b, 1e-5 + 1e-5 * std::abs(k)) << r;
      sum_skill += k, sum_baseline += b, beats += k > 0;
      if (row["n"] == "4" && row["ts_s"] == "0.015") n4_ts15["rmse_" + r] = e, n4_ts15["baseline_" + r] = b;
    }
    EXPECT_NEAR(std::stod(row["skill_mean_all"]), sum_skill / 11, 1e-5 + 1e-5 * std::abs(sum_skill / 11));
    EXPECT_NEAR(std::stod(row["baseline_rmse_mean_all_m"]), sum_baseline / 11, 1e-6);
    EXPECT_EQ(row["beats_baseline"], std::to_string(beats));
    EXPECT_EQ(row["recordings"], "11");
  }
  EXPECT_EQ(rows, 8);
  // The same numbers as `clothmpc replay` of the authors' row on the same import.
  ASSERT_EQ(RunCli("import '" + (DataPack() / "cloth_id/valid_2021_05_27/n10_traj8_1_mesh.csv").string() + "' --out '" +
                   (out / "check" / "rec").string() + "' --ts 0.015").exit_code, 0);
  const CliResult replay = RunCli("replay configs/validation/linear_com_n4.json --set /controller/ts_s=0.015 --recording '" +
                                  (out / "check" / "rec").string() + "' --out '" + (out / "check" / "replay").string() + "'");
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  const nlohmann::json j = ReadJson(out / "check" / "replay" / "replay.json");
  EXPECT_NEAR(j["lower_corner_rmse_m"].get<double>(), n4_ts15["rmse_n10_traj8_1"], 1e-5 * n4_ts15["rmse_n10_traj8_1"]);
  EXPECT_NEAR(j["baseline"]["lower_corner_rmse_m"].get<double>(), n4_ts15["baseline_n10_traj8_1"], 1e-5 * n4_ts15["baseline_n10_traj8_1"]);
}

TEST(LearnModel, ResumeAcceptsAFolderFromBeforeANewOptionalKey) {
  REQUIRE_DATA_PACK();
  const fs::path out = FreshDir("learn_resume_compat");
  ASSERT_EQ(RunCli("learn model " + kTiny + " --set /epochs=1 --out '" + out.string() + "'").exit_code, 0);
  // A folder written before /validation_recordings and /parameters/free existed.
  nlohmann::json old = ReadJson(out / "config.resolved.json");
  old.erase("validation_recordings");
  old["parameters"].erase("free");
  WriteFile(out / "config.resolved.json", old.dump(2));
  const CliResult again = RunCli("learn model " + kTiny + " --set /epochs=1 --out '" + out.string() + "'");
  EXPECT_EQ(again.exit_code, 0) << again.err;
  // A real difference is still refused.
  old["seed"] = 99;
  WriteFile(out / "config.resolved.json", old.dump(2));
  const CliResult other = RunCli("learn model " + kTiny + " --set /epochs=1 --out '" + out.string() + "'");
  EXPECT_EQ(other.exit_code, 2);
  EXPECT_NE(other.err.find("first difference at /seed"), std::string::npos) << other.err;
}

}  // namespace
}  // namespace clothmpc::testing
