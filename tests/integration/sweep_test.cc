// clothmpc sweep end to end: crossing and zipping give the right points (dry run), the run
// hash is stable and follows the config and its data files, a bad matrix gives its pinned
// one-line error and writes nothing, failing runs (a plug-in that fails to create, a run past
// the time limit) are recorded and the others finish, and a sweep killed with SIGKILL resumes
// without rerunning or touching what had finished. Every run is short (60-row trajectory).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kSource = CLOTHMPC_SOURCE_DIR;
const std::string kBase = kSource + "/configs/sim_lin.json";
const std::string kShort = kSource + "/configs/sweeps/short_traj.json";

// A matrix on sim_lin with the short trajectory and the SQP solver, plus `extra` keys.
json Matrix(const json& axes, const json& extra = json::object()) {
  json m = {{"format", "clothmpc-sweep/1"},
            {"base", kBase},
            {"set", {{"/reference/trajectory", kShort}, {"/solver", {{"plugin", "solver/sqp"}}}}},
            {"axes", axes}};
  for (auto it = extra.begin(); it != extra.end(); ++it) m[it.key()] = it.value();
  return m;
}

fs::path WriteMatrix(const fs::path& dir, const json& m, const std::string& name = "m.json") {
  const fs::path p = dir / name;
  WriteFile(p, m.dump(2));
  return p;
}

json DryRun(const fs::path& matrix, const fs::path& out) {
  const CliResult r = RunCli("sweep '" + matrix.string() + "' --out '" + out.string() + "' --dry-run");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return json::parse(r.out);
}

std::vector<std::vector<std::string>> ReadCsv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(ReadFile(p));
  for (std::string line; std::getline(in, line);) {
    // RFC 4180 fields: a quoted field may hold commas and doubled quotes.
    std::vector<std::string> row(1);
    bool quoted = false;
    for (size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        row.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        row.emplace_back();
      } else {
        row.back() += c;
      }
    }
    rows.push_back(row);
  }
  return rows;
}

size_t Column(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  EXPECT_NE(it, header.end()) << name;
  return static_cast<size_t>(it - header.begin());
}

TEST(Sweep, CrossingZippingAndRepetitionsGiveThePointsInOrder) {
  const fs::path dir = FreshDir("sweep_points");
  const json axes = {{{"pointer", "/controller/horizon_steps"}, {"values", {5, 10, 15}}},
                     {{"pointer", "/controller/q"}, {"values", {1.0, 2.0}}},
                     {{"pointer", "/controller/r"}, {"values", {0.1, 0.3}}}};
  // Crossed: 3 x 2 x 2, the first axis outermost.
  const json crossed = DryRun(WriteMatrix(dir, Matrix(axes)), dir / "out");
  ASSERT_EQ(crossed["total"], 12);
  for (int i = 0; i < 12; ++i) {
    const json& p = crossed["runs"][i]["point"];
    EXPECT_EQ(p["/controller/horizon_steps"], (std::vector<int>{5, 10, 15}[i / 4])) << i;
    EXPECT_EQ(p["/controller/q"], (std::vector<double>{1.0, 2.0}[(i / 2) % 2])) << i;
    EXPECT_EQ(p["/controller/r"], (std::vector<double>{0.1, 0.3}[i % 2])) << i;
  }
  // q and r zipped (one group), crossed with Hp; 2 repetitions with seeds 7, 8.
  const json zipped = DryRun(
      WriteMatrix(dir, Matrix(axes, {{"zip", json::array({json::array({"/controller/q", "/controller/r"})})}, {"repetitions", 2}, {"seed0", 7}}), "z.json"),
      dir / "out");
  ASSERT_EQ(zipped["total"], 12);
  std::set<std::string> hashes;
  for (int i = 0; i < 12; ++i) {
    const json& run = zipped["runs"][i];
    const json& p = run["point"];
    EXPECT_EQ(p["/controller/horizon_steps"], (std::vector<int>{5, 10, 15}[i / 4])) << i;
    const int k = (i / 2) % 2;
    EXPECT_EQ(p["/controller/q"], (std::vector<double>{1.0, 2.0}[k])) << i;
    EXPECT_EQ(p["/controller/r"], (std::vector<double>{0.1, 0.3}[k])) << i;
    EXPECT_EQ(run["seed"], 7 + i % 2) << i;
    EXPECT_EQ(run["status"], "todo");
    hashes.insert(run["hash"].get<std::string>());
  }
  EXPECT_EQ(hashes.size(), 12u);
  EXPECT_FALSE(fs::exists(dir / "out"));  // a dry run writes nothing
}

TEST(Sweep, HashIsStableAndFollowsConfigValuesAndDataFiles) {
  const fs::path dir = FreshDir("sweep_hash");
  fs::copy_file(kShort, dir / "traj.json");
  const json axes = {{{"pointer", "/controller/horizon_steps"}, {"values", {5, 10}}}};
  // A relative trajectory path resolves against the matrix file's folder.
  json m = Matrix(axes);
  m["set"]["/reference/trajectory"] = "traj.json";
  const fs::path file = WriteMatrix(dir, m);
  const json a = DryRun(file, dir / "out"), b = DryRun(file, dir / "out");
  ASSERT_EQ(a["total"], 2);
  for (int i = 0; i < 2; ++i) {
    const std::string h = a["runs"][i]["hash"];
    EXPECT_EQ(h.size(), 16u);
    EXPECT_EQ(h.find_first_not_of("0123456789abcdef"), std::string::npos) << h;
    EXPECT_EQ(h, b["runs"][i]["hash"]);
    EXPECT_EQ(a["runs"][i]["folder"], (dir / "out" / "runs" / h).string());
  }
  EXPECT_NE(a["runs"][0]["hash"], a["runs"][1]["hash"]);
  // One config value changed: every hash changes.
  json m2 = m;
  m2["set"]["/controller/max_step_m"] = 0.04;
  const json c = DryRun(WriteMatrix(dir, m2, "m2.json"), dir / "out2");
  for (int i = 0; i < 2; ++i) EXPECT_NE(a["runs"][i]["hash"], c["runs"][i]["hash"]);
  // The same path, other content: the hash follows the trajectory file.
  std::string text = ReadFile(dir / "traj.json");
  text.replace(text.find("\"delta_m\": 0.02"), 15, "\"delta_m\": 0.03");
  WriteFile(dir / "traj.json", text);
  const json d = DryRun(file, dir / "out");
  for (int i = 0; i < 2; ++i) EXPECT_NE(a["runs"][i]["hash"], d["runs"][i]["hash"]);
}

TEST(Sweep, BadMatrixGivesThePinnedLineAndWritesNothing) {
  const fs::path dir = FreshDir("sweep_bad");
  const json hp = {{{"pointer", "/controller/horizon_steps"}, {"values", {5, 10}}}};
  struct Case {
    json matrix;
    std::string error;  // the whole first line, or its start when it ends with "..."
  };
  const std::string f = (dir / "m.json").string();
  const std::vector<Case> cases = {
      {Matrix(hp, {{"repetition", 2}}),
       f + ": /repetition = 2; unknown key; allowed: format, name, description, base, set, axes, zip, repetitions, seed0, plot"},
      {Matrix({{{"pointer", "/controler/ts_s"}, {"values", {0.01}}}}),
       f + ": /axes/0/pointer = \"/controler/ts_s\"; not in the base config sim_lin.json (/ has: clock, com, ..."},
      {Matrix({{{"pointer", "controller/ts_s"}, {"values", {0.01}}}}),
       f + ": /axes/0/pointer = \"controller/ts_s\"; expected a JSON pointer such as \"/controller/ts_s\""},
      {Matrix({{{"pointer", "/controller/ts_s"}, {"values", json::array()}}}),
       f + ": /axes/0/values = []; expected a non-empty list of values"},
      {Matrix({{{"pointer", "/controller/ts_s"}, {"values", {0.02, 0.01}}}, {{"pointer", "/controller/q"}, {"values", {1.0}}}},
              {{"zip", json::array({json::array({"/controller/ts_s", "/controller/q"})})}}),
       f + ": /zip/0/1 = \"/controller/q\"; zipped axes need the same number of values: /controller/ts_s has 2, this one 1"},
      {Matrix(hp, {{"format", "clothmpc-sweep/2"}}), f + ": /format = \"clothmpc-sweep/2\"; expected \"clothmpc-sweep/1\""},
      // Run 5 of 6 (ts_s index 2 x Hp index 0) is rejected by the experiment schema.
      {Matrix({{{"pointer", "/controller/ts_s"}, {"values", {0.02, 0.01, -0.01}}},
               {{"pointer", "/controller/horizon_steps"}, {"values", {5, 10}}}}),
       f + ": /axes/0/values/2 (run 5 of 6): /controller/ts_s = -0.01; expected a number in [0.001, 1] [s]"},
      // A plug-in's own schema, at run 2 of 2.
      {Matrix({{{"pointer", "/solver"}, {"values", {{{"plugin", "solver/sqp"}}, {{"plugin", "solver/sqp"}, {"max_iterz", 3}}}}}}),
       f + ": /axes/0/values/1 (run 2 of 2): /solver/max_iterz = 3; ..."},
  };
  for (Case c : cases) {
    if (c.matrix["axes"][0]["pointer"] == "/solver") c.matrix["set"].erase("/solver");
    WriteMatrix(dir, c.matrix);
    const CliResult r = RunCli("sweep '" + f + "' --out '" + (dir / "out").string() + "'");
    EXPECT_EQ(r.exit_code, 2) << c.error << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    const std::string line = r.err.substr(0, r.err.find('\n'));
    if (c.error.size() > 3 && c.error.compare(c.error.size() - 3, 3, "...") == 0) {
      EXPECT_THAT(line, StartsWith(c.error.substr(0, c.error.size() - 3)));
    } else {
      EXPECT_EQ(line, c.error);
    }
    EXPECT_FALSE(fs::exists(dir / "out")) << c.error;
  }
}

TEST(Sweep, FailingRunsAreRecordedAndTheOthersFinish) {
  const fs::path dir = FreshDir("sweep_fail");
  json m = Matrix({{{"pointer", "/solver"},
                    {"values", {{{"plugin", "solver/sqp"}},
                                {{"plugin", "solver/throws_on_create"}},
                                {{"plugin", "solver/sleepy"}, {"sleep_s", 0.5}}}}}});
  m["set"]["/plugin_path"] = {CLOTHMPC_BAD_PLUGIN_DIR, CLOTHMPC_TEST_PLUGIN_DIR};
  m["set"].erase("/solver");
  const fs::path file = WriteMatrix(dir, m);
  const fs::path out = dir / "out";
  const CliResult r = RunCli("sweep '" + file.string() + "' --out '" + out.string() + "' -j 2 --time-limit-s 3");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("2 of 3 runs failed"));
  const json plan = ReadJson(out / "matrix.resolved.json");
  ASSERT_EQ(plan["runs"].size(), 3u);
  const fs::path ok = out / "runs" / plan["runs"][0]["hash"].get<std::string>();
  const fs::path create = out / "runs" / plan["runs"][1]["hash"].get<std::string>();
  const fs::path slow = out / "runs" / plan["runs"][2]["hash"].get<std::string>();
  EXPECT_TRUE(fs::exists(ok / "kpis.json"));
  EXPECT_FALSE(fs::exists(ok / "failed.json"));
  EXPECT_EQ(ReadJson(ok / "point.json")["axes"]["/solver"]["plugin"], "solver/sqp");
  const json f1 = ReadJson(create / "failed.json");
  EXPECT_EQ(f1["exit_status"], 2);
  EXPECT_EQ(f1["timed_out"], false);
  EXPECT_THAT(f1["stderr_tail"].get<std::string>(), HasSubstr("licence server unreachable"));
  EXPECT_THAT(ReadFile(create / "stderr.txt"), HasSubstr("licence server unreachable"));
  const json f2 = ReadJson(slow / "failed.json");
  EXPECT_EQ(f2["timed_out"], true);
  EXPECT_EQ(f2["signal"], SIGKILL);
  EXPECT_TRUE(f2["exit_status"].is_null());
  EXPECT_FALSE(fs::exists(slow / "kpis.json"));
  const auto rows = ReadCsv(out / "results.csv");
  ASSERT_EQ(rows.size(), 4u);
  const size_t status = Column(rows[0], "status");
  const size_t kpi1 = Column(rows[0], "kpi1_m");
  Column(rows[0], "/solver");
  Column(rows[0], "seed");
  EXPECT_EQ(rows[1][status], "ok");
  EXPECT_GT(std::stod(rows[1][kpi1]), 0);
  EXPECT_EQ(rows[2][status], "failed");
  EXPECT_EQ(rows[3][status], "failed");
}

TEST(Sweep, DisturbancesActOnceInASweepRunAsInAPlainRun) {
  // Validation copies /disturbances/push into /robot/pushes; run.config.json must not keep
  // the copy, or `clothmpc run` adds it again and every push acts twice.
  const fs::path dir = FreshDir("sweep_disturbance");
  const json m = {{"format", "clothmpc-sweep/1"},
                  {"base", kSource + "/configs/paper/disturbance_human_push.json"},
                  {"set", {{"/reference/trajectory", kShort}}},
                  {"axes", {{{"pointer", "/seed"}, {"values", {0}}}}}};
  const CliResult r = RunCli("sweep '" + WriteMatrix(dir, m).string() + "' -j 1 --out '" + (dir / "out").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  fs::path run;
  for (const auto& e : fs::directory_iterator(dir / "out" / "runs")) run = e.path();
  const json cfg = ReadJson(run / "run.config.json");
  // No file of the config's extends chain lists /robot/pushes itself: they come only from
  // /disturbances/push.
  EXPECT_EQ(cfg["robot"].value("pushes", json::array()).size(), 0u);
  EXPECT_EQ(cfg["disturbances"]["push"].size(),
            ReadJson(kSource + "/configs/paper/disturbance_human_push.json")["disturbances"]["push"].size());
  // The same KPI as `clothmpc run` of the same config.
  const CliResult plain = RunCli("run '" + kSource + "/configs/paper/disturbance_human_push.json' --set '/reference/trajectory=\"" +
                                 kShort + "\"' --set /seed=0 --quiet --out '" + (dir / "plain").string() + "'");
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_EQ(ReadJson(run / "kpis.json")["kpi1_m"], ReadJson(dir / "plain" / "kpis.json")["kpi1_m"]);
}

TEST(Sweep, KilledSweepResumesWithoutLosingOrRerunningFinishedRuns) {
  const fs::path dir = FreshDir("sweep_resume");
  // ~10 ms per solve (deterministic clock), 59 steps: each run takes about a second.
  json m = Matrix({{{"pointer", "/controller/horizon_steps"}, {"values", {5, 6, 7, 8}}}});
  m["set"]["/solver"] = {{"plugin", "solver/sleepy"}, {"sleep_s", 0.01}};
  m["set"]["/plugin_path"] = {CLOTHMPC_TEST_PLUGIN_DIR};
  const fs::path file = WriteMatrix(dir, m);
  const fs::path out = dir / "out";

  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (::chdir(CLOTHMPC_SOURCE_DIR) != 0) ::_exit(126);
    const int null_fd = ::open("/dev/null", O_RDWR);
    ::dup2(null_fd, 1);
    ::dup2(null_fd, 2);
    ::execl(CLOTHMPC_BIN, CLOTHMPC_BIN, "sweep", file.c_str(), "--out", out.c_str(), "-j", "1", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Kill it with SIGKILL as soon as the first run has finished.
  auto finished = [&]() { return FinishedRuns(out); };
  const auto t0 = std::chrono::steady_clock::now();
  while (finished().empty() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the run it was running dies with it
  const auto before = finished();
  ASSERT_GE(before.size(), 1u);

  // Resume: the same command (the folder holds the same matrix).
  const CliResult r = RunCli("sweep '" + file.string() + "' --out '" + out.string() + "' -j 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  if (before.size() < 4) {
    EXPECT_THAT(r.err, HasSubstr(std::to_string(before.size()) + " of 4 runs already finished"));
  }
  const auto after = finished();
  EXPECT_EQ(after.size(), 4u);
  for (const auto& [hash, mtime] : before) {
    ASSERT_TRUE(after.count(hash)) << hash;
    EXPECT_EQ(after.at(hash), mtime) << hash << " was rerun";
  }
  const auto rows = ReadCsv(out / "results.csv");
  ASSERT_EQ(rows.size(), 5u);
  const size_t status_col = Column(rows[0], "status");
  std::set<std::string> hashes;
  for (size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i][status_col], "ok");
    hashes.insert(rows[i][0]);
  }
  EXPECT_EQ(hashes.size(), 4u);
  for (const auto& [hash, mtime] : after) EXPECT_TRUE(hashes.count(hash)) << hash;

  // --resume on a finished sweep reruns nothing and rebuilds the same results.csv.
  const std::string csv = ReadFile(out / "results.csv");
  const CliResult again = RunCli("sweep '" + file.string() + "' --out '" + out.string() + "' --resume");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_THAT(again.err, HasSubstr("4 of 4 runs already finished"));
  EXPECT_EQ(ReadFile(out / "results.csv"), csv);
  EXPECT_EQ(finished(), after);
}

}  // namespace
}  // namespace clothmpc::testing
