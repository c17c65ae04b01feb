// clothmpc plot end to end: a tiny sweep (3 short sim_lin runs) is drawn as the Hp figure and
// the numbers in its JSON are results.csv's; runs that failed or never ran are counted and left
// as gaps; each bad input gives exit 2, its one pinned line and writes nothing; every shipped
// ablation matrix (configs/paper/*_matrix.json) validates and names a figure the script knows.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kSource = CLOTHMPC_SOURCE_DIR;

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

// Splits a results.csv (no quoted fields: the tiny sweep's axis is a number) into rows.
std::vector<std::vector<std::string>> ReadCsv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(ReadFile(p));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row(1);
    for (char c : line) {
      if (c == ',') {
        row.emplace_back();
      } else {
        row.back() += c;
      }
    }
    rows.push_back(row);
  }
  return rows;
}

void WriteCsv(const fs::path& p, const std::vector<std::vector<std::string>>& rows) {
  std::string text;
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) text += (i ? "," : "") + row[i];
    text += "\n";
  }
  WriteFile(p, text);
}

size_t Col(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  EXPECT_NE(it, header.end()) << name;
  return static_cast<size_t>(it - header.begin());
}

std::set<std::string> Listing(const fs::path& dir) {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec)) names.insert(e.path().string());
  return names;
}

// The tiny sweep, run once for all tests: Hp {5, 10, 15} on sim_lin with the 60-row
// trajectory and the SQP solver (well under a second per run), drawn as Fig. hpanalysis.
class Plot : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(FreshDir("plot"));
    const json m = {{"format", "clothmpc-sweep/1"},
                    {"name", "tiny_hp"},
                    {"base", kSource + "/configs/sim_lin.json"},
                    {"set", {{"/reference/trajectory", kSource + "/configs/sweeps/short_traj.json"},
                             {"/solver", {{"plugin", "solver/sqp"}}}}},
                    {"axes", {{{"pointer", "/controller/horizon_steps"}, {"values", {5, 10, 15}}}}},
                    {"plot", {{"figure", "hp_analysis"}}}};
    WriteFile(*dir_ / "m.json", m.dump(2));
    const CliResult r = RunCli("sweep " + Q(*dir_ / "m.json") + " -j1 --out " + Q(*dir_ / "sweep"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  // A copy of the finished sweep folder that a test may break.
  static fs::path CopyOfSweep(const std::string& name) {
    const fs::path to = *dir_ / name;
    fs::remove_all(to);
    fs::copy(*dir_ / "sweep", to, fs::copy_options::recursive);
    for (const char* f : {"hp_analysis.png", "hp_analysis.pdf", "hp_analysis.json"}) fs::remove(to / f);
    return to;
  }
  static fs::path* dir_;
};

fs::path* Plot::dir_ = nullptr;

TEST_F(Plot, DrawsTheMatrixFigureWithTheNumbersOfResultsCsv) {
  const fs::path sweep = CopyOfSweep("draw");
  const CliResult r = RunCli("plot " + Q(sweep));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("3 of 3 runs finished"));
  for (const char* f : {"hp_analysis.png", "hp_analysis.pdf", "hp_analysis.json"}) {
    ASSERT_TRUE(fs::is_regular_file(sweep / f)) << f;
    EXPECT_GT(fs::file_size(sweep / f), 1000u) << f;
  }
  EXPECT_EQ(ReadFile(sweep / "hp_analysis.png").substr(1, 3), "PNG");
  EXPECT_EQ(ReadFile(sweep / "hp_analysis.pdf").substr(0, 5), "%PDF-");
  // No temporary file is left behind by the atomic writes.
  for (const auto& e : fs::directory_iterator(sweep)) EXPECT_NE(e.path().extension(), ".tmp") << e.path();

  const json fig = ReadJson(sweep / "hp_analysis.json");
  EXPECT_EQ(fig["format"], "clothmpc-plot/1");
  EXPECT_EQ(fig["figure"], "hp_analysis");
  EXPECT_EQ(fig["runs"], json({{"total", 3}, {"finished", 3}, {"failed", 0}, {"pending", 0}}));
  EXPECT_EQ(fig["ts_s"], 0.02);  // from the runs' config (sim_lin.json)
  // The JSON's numbers are results.csv's, exactly (both are shortest round-trip decimals).
  const auto rows = ReadCsv(sweep / "results.csv");
  const size_t hp = Col(rows[0], "/controller/horizon_steps"), k1 = Col(rows[0], "kpi1_m"), k2 = Col(rows[0], "kpi2_s");
  ASSERT_EQ(rows.size(), 4u);
  ASSERT_EQ(fig["points"].size(), 3u);
  double min_kpi1 = 1e300;
  int hp_min = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    const json& p = fig["points"][i - 1];
    EXPECT_EQ(p["hp"].get<int>(), std::stoi(rows[i][hp]));
    EXPECT_EQ(p["kpi1_m"].get<double>(), std::strtod(rows[i][k1].c_str(), nullptr)) << i;
    EXPECT_EQ(p["kpi2_s"].get<double>(), std::strtod(rows[i][k2].c_str(), nullptr)) << i;
    if (p["kpi1_m"].get<double>() < min_kpi1) min_kpi1 = p["kpi1_m"].get<double>(), hp_min = p["hp"].get<int>();
  }
  EXPECT_EQ(fig["kpi1_min_m"].get<double>(), min_kpi1);
  EXPECT_EQ(fig["hp_at_min"].get<int>(), hp_min);
  EXPECT_DOUBLE_EQ(fig["error_threshold_m"].get<double>(), 1.1 * min_kpi1);
  // The error line: the shortest horizon from which every longer one is within 10 % of the minimum.
  int line = 0;
  for (int i = 2; i >= 0; --i) {
    if (fig["points"][i]["kpi1_m"].get<double>() > 1.1 * min_kpi1) break;
    line = fig["points"][i]["hp"].get<int>();
  }
  EXPECT_EQ(fig["hp_error_line"].get<int>(), line);

  // --out and --figure: another folder, the sweep folder untouched.
  const std::set<std::string> before = Listing(sweep);
  const CliResult o = RunCli("plot " + Q(sweep) + " --figure hp_analysis --out " + Q(sweep.parent_path() / "draw_out"));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_TRUE(fs::is_regular_file(sweep.parent_path() / "draw_out" / "hp_analysis.png"));
  EXPECT_EQ(ReadJson(sweep.parent_path() / "draw_out" / "hp_analysis.json")["points"], fig["points"]);
  EXPECT_EQ(Listing(sweep), before);
}

TEST_F(Plot, SweepWithPlotIsOneCommandPerFigure) {
  // `clothmpc sweep M --plot`: the runs (all finished already here) and then the figure.
  const fs::path out = CopyOfSweep("with_plot");
  const CliResult r = RunCli("sweep " + Q(*dir_ / "m.json") + " -j1 --plot --out " + Q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"hp_analysis.png", "hp_analysis.pdf", "hp_analysis.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
}

TEST_F(Plot, RunsThatDidNotFinishAreCountedAndLeftAsGaps) {
  const fs::path sweep = CopyOfSweep("gaps");
  auto rows = ReadCsv(sweep / "results.csv");
  const size_t status = Col(rows[0], "status");
  // Run 2 (Hp 10) failed: no KPIs; run 3 (Hp 15) never ran: no row at all.
  rows[2][status] = "failed";
  for (size_t c = status + 1; c < rows[2].size(); ++c) rows[2][c] = "";
  const std::string pending_hash = rows[3][0], failed_hash = rows[2][0];
  rows.pop_back();
  WriteCsv(sweep / "results.csv", rows);
  const CliResult r = RunCli("plot " + Q(sweep));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("1 of 3 runs finished (1 failed, 1 pending: drawn as gaps)"));
  const json fig = ReadJson(sweep / "hp_analysis.json");
  EXPECT_EQ(fig["runs"], json({{"total", 3}, {"finished", 1}, {"failed", 1}, {"pending", 1}}));
  ASSERT_EQ(fig["not_finished"].size(), 2u);
  EXPECT_EQ(fig["not_finished"][0]["hash"], failed_hash);
  EXPECT_EQ(fig["not_finished"][0]["status"], "failed");
  EXPECT_EQ(fig["not_finished"][1]["hash"], pending_hash);
  EXPECT_EQ(fig["not_finished"][1]["status"], "pending");
  ASSERT_EQ(fig["points"].size(), 3u);  // every planned Hp is on the axis
  EXPECT_TRUE(fig["points"][0]["kpi1_m"].is_number());
  EXPECT_TRUE(fig["points"][1]["kpi1_m"].is_null());
  EXPECT_TRUE(fig["points"][2]["kpi1_m"].is_null());
  EXPECT_EQ(fig["hp_at_min"], 5);
}

// The error split of Sec. V-F: computed from log.csv while the runs have no report.json, then
// taken from `clothmpc report`'s report.json; the two definitions must give the same numbers.
TEST_F(Plot, ErrorSplitFromTheLogAgreesWithClothmpcReport) {
  const fs::path sweep = CopyOfSweep("split");
  ASSERT_EQ(RunCli("plot " + Q(sweep) + " --figure error_analysis --out " + Q(sweep / "from_log")).exit_code, 0);
  for (const auto& e : fs::directory_iterator(sweep / "runs")) {
    const CliResult r = RunCli("report " + Q(e.path()) + " --no-plot");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const CliResult r = RunCli("plot " + Q(sweep) + " --figure error_analysis --out " + Q(sweep / "from_report"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json a = ReadJson(sweep / "from_log" / "error_analysis.json");
  const json b = ReadJson(sweep / "from_report" / "error_analysis.json");
  ASSERT_EQ(a["runs_split"].size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const json &x = a["runs_split"][i], &y = b["runs_split"][i];
    EXPECT_EQ(x["source"], "log.csv");
    EXPECT_EQ(y["source"], "report.json");
    EXPECT_FALSE(y.contains("report_mismatch")) << y.dump();
    for (const char* key : {"a_mpc", "b_robot", "c_cloth_vision", "d_total", "e_tracking"}) {
      for (const char* stat : {"rmse_m", "max_m"}) {
        // report.json's |e| statistics, and the same from the log here: equal to rounding.
        EXPECT_NEAR(x["stats"][key][stat].get<double>(), y["stats"][key][stat].get<double>(), 1e-12) << key << " " << stat;
      }
    }
    // (a) + (b) + (c) = (d) at the worst instant (one row).
    const json& w = x["worst_total"];
    EXPECT_NEAR(w["a_mpc"].get<double>() + w["b_robot"].get<double>() + w["c_cloth_vision"].get<double>(),
                w["d_total"].get<double>(), 1e-12);
  }
}

TEST_F(Plot, BadInputsExit2WithTheirLineAndWriteNothing) {
  const fs::path base = *dir_ / "bad";
  fs::create_directories(base / "empty");
  const fs::path figure_in_matrix = CopyOfSweep("bad_figure");
  {
    json res = ReadJson(figure_in_matrix / "matrix.resolved.json");
    res["matrix"]["plot"]["figure"] = "hp_analysys";
    WriteFile(figure_in_matrix / "matrix.resolved.json", res.dump(2));
  }
  const fs::path unknown_option = CopyOfSweep("bad_option");
  {
    json res = ReadJson(unknown_option / "matrix.resolved.json");
    res["matrix"]["plot"]["eror_margin"] = 0.2;
    WriteFile(unknown_option / "matrix.resolved.json", res.dump(2));
  }
  const fs::path no_figure = CopyOfSweep("bad_no_figure");
  {
    json res = ReadJson(no_figure / "matrix.resolved.json");
    res["matrix"].erase("plot");
    WriteFile(no_figure / "matrix.resolved.json", res.dump(2));
  }
  const fs::path no_kpi2 = CopyOfSweep("bad_columns");
  {
    auto rows = ReadCsv(no_kpi2 / "results.csv");
    const size_t c = Col(rows[0], "kpi2_s");
    for (auto& row : rows) row.erase(row.begin() + static_cast<long>(c));
    WriteCsv(no_kpi2 / "results.csv", rows);
  }
  const fs::path none_finished = CopyOfSweep("bad_none");
  {
    auto rows = ReadCsv(none_finished / "results.csv");
    const size_t status = Col(rows[0], "status");
    for (auto& row : rows) row.resize(status + 1);  // no KPI columns: no run has finished
    for (size_t i = 1; i < rows.size(); ++i) rows[i][status] = "pending";
    WriteCsv(none_finished / "results.csv", rows);
  }
  const fs::path no_results = CopyOfSweep("bad_no_results");
  fs::remove(no_results / "results.csv");

  const std::string known =
      "known figures: control_analysis, disturbances, error_analysis, filters, hp_analysis, model_sizes, "
      "rq_sweep, solvers, som_sizes";
  struct Case {
    std::string args;
    std::string line;  // the whole line, or its start when it ends with "..."
  };
  const std::vector<Case> cases = {
      {Q(base / "nowhere"), (base / "nowhere").string() + ": not a sweep folder (no such directory)"},
      {Q(base / "empty"), (base / "empty").string() + ": not a sweep folder (no matrix.resolved.json; clothmpc sweep writes it)"},
      {Q(no_results), no_results.string() + ": no results.csv (clothmpc sweep writes it next to matrix.resolved.json)"},
      {Q(no_kpi2) + " --figure hp_analysys", "--figure = \"hp_analysys\"; unknown figure; " + known},
      {Q(figure_in_matrix),
       (figure_in_matrix / "matrix.resolved.json").string() + ": /matrix/plot/figure = \"hp_analysys\"; unknown figure; " + known},
      {Q(no_figure), (no_figure / "matrix.resolved.json").string() +
                         ": /matrix/plot/figure is missing; give --figure NAME or add \"plot\": {\"figure\": ...} to the "
                         "matrix; " + known},
      {Q(unknown_option), (unknown_option / "matrix.resolved.json").string() +
                              ": /matrix/plot/eror_margin = 0.2; unknown option of figure hp_analysis; allowed: ..."},
      {Q(no_kpi2), (no_kpi2 / "results.csv").string() + ":1: no column \"kpi2_s\" (figure hp_analysis, /plot/kpi_time); KPI columns: ..."},
      {Q(no_kpi2) + " --figure solvers",
       (no_kpi2 / "results.csv").string() +
           ":1: no column \"/solver\" (figure solvers takes it from /plot/groups); the axes are: /controller/horizon_steps"},
      {Q(none_finished), none_finished.string() + ": no finished runs (0 failed, 3 pending of 3); nothing to plot"},
      {Q(no_kpi2) + " --bogus",
       "clothmpc plot: unknown option --bogus; it takes --out DIR, --figure NAME, --list, --help (see clothmpc plot --help)"},
  };
  for (const Case& c : cases) {
    const std::set<std::string> before = Listing(*dir_);
    const CliResult r = RunCli("plot " + c.args + " --out " + Q(base / "out"));
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    const std::string line = r.err.substr(0, r.err.find('\n'));
    if (c.line.size() > 3 && c.line.compare(c.line.size() - 3, 3, "...") == 0) {
      EXPECT_THAT(line, StartsWith(c.line.substr(0, c.line.size() - 3))) << c.args;
    } else {
      EXPECT_EQ(line, c.line) << c.args;
    }
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(Listing(*dir_), before) << c.args;  // nothing written, --out not created
  }
}

// Every shipped ablation matrix passes the sweep's validation (each run config through the
// experiment and plug-in schemas) and names a figure of tools/plot/sweep_plot.py; together
// they use every figure the script knows. Five of them take the authors' LUT from the data pack.
// A learn controller --all folder (its report.csv; the numbers here are made up, one group of
// the four variants, so that two of the paper's three claims hold and one does not) gives
// Fig. 3_qaDu_RMSE with the claims checked in its JSON; a report without the columns is refused.
TEST(PlotControllers, LearnControllerReportGivesTheStructuresFigureWithTheClaims) {
  const fs::path dir = FreshDir("plot_controllers");
  const std::string header = "config,structure,reward,q_mode,penalty,kpi1_mm,authors_kpi1_mm\n";
  WriteFile(dir / "report.csv", header +
                                    "W1_RwdE_Qk_u,W1,RwdE,constant,u,1.21,1.19\n"
                                    "W1_RwdE_Qk_Du,W1,RwdE,constant,du,1.18,1.18\n"
                                    "W1_RwdE_Qa_u,W1,RwdE,adaptive,u,1.20,1.34\n"
                                    "W1_RwdE_Qa_Du,W1,RwdE,adaptive,du,1.30,1.28\n");
  const CliResult r = RunCli("plot " + Q(dir));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"controller_structures.png", "controller_structures.pdf", "controller_structures.json"}) {
    ASSERT_TRUE(fs::is_regular_file(dir / f)) << f;
  }
  const json fig = ReadJson(dir / "controller_structures.json");
  ASSERT_EQ(fig["groups"].size(), 1u);
  EXPECT_EQ(fig["groups"][0]["bars"][1]["kpi1_mm"].get<double>(), 1.18);
  // Ours: Qk+du best yes; Qa+u (1.20) is below Qk+u (1.21), so "Qa worse than both Qk" fails,
  // and Qa+du (1.30) is the worst, not Qa+u. The authors' column: all three hold.
  EXPECT_EQ(fig["groups"][0]["claims"], json({{"qk_du_best", true}, {"qa_worse_than_qk", false}, {"qa_u_worst", false}}));
  EXPECT_EQ(fig["groups"][0]["authors_claims"],
            json({{"qk_du_best", true}, {"qa_worse_than_qk", true}, {"qa_u_worst", true}}));
  EXPECT_EQ(fig["claims_held"]["qk_du_best"], 1);

  const fs::path bad = FreshDir("plot_controllers_bad");
  WriteFile(bad / "report.csv", "config,kpi1_mm\nW1_RwdE_Qk_u,1.2\n");
  const CliResult b = RunCli("plot " + Q(bad));
  EXPECT_EQ(b.exit_code, 2) << b.out << b.err;
  EXPECT_THAT(b.err, HasSubstr("report.csv:1: no column 'structure'"));
  EXPECT_FALSE(fs::exists(bad / "controller_structures.png"));
  EXPECT_FALSE(fs::exists(bad / "controller_structures.json"));
}

TEST(PlotMatrices, ShippedMatricesValidateAndNameAKnownFigure) {
  const CliResult list = RunCli("plot --list");
  ASSERT_EQ(list.exit_code, 0) << list.err;
  std::set<std::string> known;
  std::istringstream lines(list.out);
  for (std::string l; std::getline(lines, l);) known.insert(l);
  EXPECT_EQ(known.size(), 9u) << list.out;
  std::set<std::string> used;
  const fs::path out = FreshDir("plot_matrices");
  int matrices = 0;
  for (const auto& e : fs::directory_iterator(kSource + "/configs/paper")) {
    const std::string name = e.path().filename().string();
    if (name.size() < 12 || name.compare(name.size() - 12, 12, "_matrix.json") != 0) continue;
    ++matrices;
    const CliResult r = RunCli("sweep " + Q(e.path()) + " --dry-run --out " + Q(out / name));
    EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
    const json m = ReadJson(e.path());
    ASSERT_TRUE(m.contains("plot") && m["plot"].contains("figure")) << name << " has no /plot/figure";
    const std::string figure = m["plot"]["figure"];
    EXPECT_TRUE(known.count(figure)) << name << ": figure \"" << figure << "\" is not one of sweep_plot.py's";
    used.insert(figure);
  }
  EXPECT_EQ(matrices, 10);  // the nine ablations; the control analysis also with Ipopt
  EXPECT_EQ(used, known);
  EXPECT_FALSE(fs::exists(out / "hp_analysis_matrix.json"));  // a dry run writes nothing
  fs::remove_all(out);
}

// disturbances_matrix.json carries copies of the two disturbance configs' /disturbances (a
// matrix cannot take axis values from another config file): they must not drift apart.
TEST(PlotMatrices, DisturbanceMatrixHoldsTheShippedDisturbances) {
  const json m = ReadJson(kSource + "/configs/paper/disturbances_matrix.json");
  const json block = ReadJson(kSource + "/configs/paper/disturbance_camera_block.json")["disturbances"];
  const json push = ReadJson(kSource + "/configs/paper/disturbance_human_push.json")["disturbances"];
  ASSERT_EQ(m["axes"][0]["pointer"], "/disturbances/camera_block");
  ASSERT_EQ(m["axes"][1]["pointer"], "/disturbances/push");
  EXPECT_EQ(m["axes"][0]["values"], json::array({json::array(), block["camera_block"], block["camera_block"]}));
  EXPECT_EQ(m["axes"][1]["values"], json::array({json::array(), json::array(), push["push"]}));
  EXPECT_FALSE(push.contains("camera_block"));  // human_push inherits the blocks from camera_block
}

}  // namespace
}  // namespace clothmpc::testing
