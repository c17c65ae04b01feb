// Effects (docs/models.md "Effects") end to end: `clothmpc run` and `clothmpc replay` with effect
// plug-ins on the linear and the FEM SOM. Zero-magnitude effects change nothing bit for bit;
// a delay of k Ts shifts the replayed upper corners by exactly k steps; drag damps a swing;
// a wrapped model lists its effects' parameters; `clothmpc learn model` recovers a delay from
// a recording made with it; bad effect entries are one line with the pointer, exit 2.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "cli_runner.h"
#include "test_models.h"
#include "clothmpc/common/error.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/replay.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using nlohmann::json;

constexpr double kTs = 0.02;

json LinearModel() { return clothmpc::testing::LinearComN4Ts20(); }
json FemModel() { return {{"plugin", "model/fem_som"}, {"n_rows", 5}}; }

// Every effect at zero magnitude (the wind's still-air drag switched off too). A linear model
// has no node masses, so the hem (point masses with inertia) is left out there.
json ZeroEffects(bool with_mass = true) {
  json e = json::parse(R"([{"plugin": "effect/drag"}, {"plugin": "effect/wind", "drag_coefficient": 0},
    {"plugin": "effect/actuation_delay"}, {"plugin": "effect/sensor_latency"},
    {"plugin": "effect/bending"}, {"plugin": "effect/shear"},
    {"plugin": "effect/sag_offset"}, {"plugin": "effect/gripper_compliance"}])");
  if (with_mass) e.push_back({{"plugin", "effect/hem_mass"}});
  return e;
}

// A synthetic recording of an n x n cloth (0.3 m, hanging at the origin): the upper corners
// swing along the normal (y) and sideways for `move_s`, then hold for `hold_s`. Only frame 0
// and the upper corners drive a replay; the other nodes follow rigidly (they are the "real"
// cloth the reward compares with).
recording::Recording Swing(int n, double move_s, double hold_s) {
  recording::Recording r;
  r.grid = {n, n};
  const int frames = static_cast<int>(std::lround((move_s + hold_s) / kTs)) + 1;
  const Eigen::VectorXd x0 = mesh::FlatMesh(r.grid, 0.3, 0.3, Eigen::Vector3d(0, -0.4, 0.2), 0.0);
  const int N = n * n;
  r.positions.resize(3 * N, frames);
  for (int t = 0; t < frames; ++t) {
    const double s = std::min(t * kTs, move_s);
    const double ramp = 0.5 * (1 - std::cos(M_PI * s / move_s));  // smooth start and stop
    const Eigen::Vector3d d(0.03 * std::sin(2 * M_PI * s / move_s) * ramp, 0.08 * ramp, 0.0);
    r.t_s.push_back(t * kTs);
    for (int k = 0; k < N; ++k) {
      for (int a = 0; a < 3; ++a) r.positions(a * N + k, t) = x0[a * N + k] + d[a];
    }
  }
  r.meta = {{"source", "effects_test"}};
  return r;
}

// A flat horizontal n x n cloth (0.3 m) whose upper edge (rows towards +y) is held still for
// `hold_s`: the initial state of a falling cloth.
recording::Recording Horizontal(int n, double hold_s) {
  recording::Recording r;
  r.grid = {n, n};
  const int frames = static_cast<int>(std::lround(hold_s / kTs)) + 1, N = n * n;
  r.positions.resize(3 * N, frames);
  for (int t = 0; t < frames; ++t) {
    r.t_s.push_back(t * kTs);
    for (int row = 0; row < n; ++row) {
      for (int c = 0; c < n; ++c) {
        const int k = row * n + c;
        r.positions(k, t) = -0.15 + 0.3 * c / (n - 1);
        r.positions(N + k, t) = -0.7 + 0.3 * row / (n - 1);
        r.positions(2 * N + k, t) = 0.2;
      }
    }
  }
  r.meta = {{"source", "effects_test"}};
  return r;
}

// The same recording with the upper corners k frames late (frame 0's before that).
recording::Recording ShiftCorners(const recording::Recording& r, int k) {
  recording::Recording s = r;
  const int N = r.grid.num_nodes();
  for (int t = 0; t < r.num_frames(); ++t) {
    for (int node : {r.grid.upper_left(), r.grid.upper_right()}) {
      for (int a = 0; a < 3; ++a) s.positions(a * N + node, t) = r.positions(a * N + node, std::max(0, t - k));
    }
  }
  return s;
}

fs::path WriteConfig(const fs::path& dir, const std::string& name, const json& value) {
  const fs::path p = dir / name;
  WriteFile(p, value.dump(2));
  return p;
}

// `clothmpc replay` of `som` on `rec`; returns the output folder.
fs::path ReplayCli(const fs::path& dir, const std::string& name, const json& som, const fs::path& rec) {
  const fs::path cfg = WriteConfig(dir, name + ".json", {{"som", som}});
  const fs::path out = dir / name;
  const CliResult r = RunCli("replay '" + cfg.string() + "' --recording '" + rec.string() + "' --out '" + out.string() + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return out;
}

json WithEffects(json model, const json& effects) {
  model["effects"] = effects;
  return model;
}

// log.csv without the measured solve times (compute_s): everything else must match bit for bit.
std::string LogWithoutTiming(const fs::path& file) {
  std::istringstream in(ReadFile(file));
  std::string line, out;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream hs(line);
  for (std::string f; std::getline(hs, f, ',');) names.push_back(f);
  out = line + "\n";
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    size_t i = 0;
    for (std::string f; std::getline(ls, f, ','); ++i) {
      if (names.at(i) != "compute_s") out += f + ",";
    }
    out += "\n";
  }
  return out;
}

std::vector<std::vector<double>> ReadCsvRows(const fs::path& file) {
  std::istringstream in(ReadFile(file));
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) row.push_back(std::stod(f));
    rows.push_back(row);
  }
  return rows;
}

class Effects : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = FreshDir("effects_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name())); }
  fs::path dir_;
};

TEST_F(Effects, ZeroMagnitudeEffectsLeaveClosedLoopsBitIdentical) {
  // The linear loop of configs/sim_lin.json (COM and SOM), and the FEM SOM n 5 with the wind
  // disturbance on (the host's own external force is summed with the effects').
  struct Loop {
    std::string name;
    json som;
  };
  for (const Loop& loop : {Loop{"linear", json()}, Loop{"fem", FemModel()}, Loop{"bsom", json()}}) {
    json base = {{"extends", std::string(CLOTHMPC_SOURCE_DIR) + "/configs/sim_lin.json"},
                 {"solver", {{"plugin", "solver/sqp"}}}};
    if (!loop.som.is_null()) {
      base["som"] = loop.som;
      base["controller"] = {{"q", 0.05}, {"r", 1.0}};
      base["disturbances"] = {{"wind", {{"velocity_m_per_s", {0, 2, 0}}, {"t_start_s", 3}, {"t_end_s", 8}}}};
    }
    if (loop.name == "bsom") {
      // The linear B-SOM (its own matrices, Algorithm 1) on late vision, as configs/default.json.
      json bsom = LinearModel();
      bsom.erase("local_frame");
      base["bsom"] = bsom;
      base["observer"] = {{"plugin", "observer/bsom"}};
      base["sensor"] = {{"plugin", "sensor/ideal"}, {"period_s", 0.1}, {"latency_s", 0.1}};
    }
    const fs::path plain = WriteConfig(dir_, loop.name + "_plain.json", base);
    json with = base;
    json som = loop.som.is_null() ? LinearModel() : loop.som;
    if (loop.som.is_null()) som.erase("local_frame");
    with["som"] = WithEffects(som, ZeroEffects(!loop.som.is_null()));
    // On the COM, force effects go into its linear matrices and the others are checked to be
    // at zero magnitude: zero changes nothing.
    with["com"] = {{"effects", ZeroEffects(false)}};
    if (loop.name == "bsom") with["bsom"]["effects"] = ZeroEffects(false);
    const fs::path wrapped = WriteConfig(dir_, loop.name + "_effects.json", with);
    const CliResult a = RunCli("run '" + plain.string() + "' --quiet --out '" + (dir_ / (loop.name + "_a")).string() + "'");
    const CliResult b = RunCli("run '" + wrapped.string() + "' --quiet --out '" + (dir_ / (loop.name + "_b")).string() + "'");
    ASSERT_EQ(a.exit_code, 0) << a.err;
    ASSERT_EQ(b.exit_code, 0) << b.err;
    const json ka = ReadJson(dir_ / (loop.name + "_a") / "kpis.json"), kb = ReadJson(dir_ / (loop.name + "_b") / "kpis.json");
    EXPECT_EQ(ka["kpi1_m"], kb["kpi1_m"]) << loop.name;
    EXPECT_EQ(ka["rmse"], kb["rmse"]) << loop.name;
    EXPECT_EQ(LogWithoutTiming(dir_ / (loop.name + "_a") / "log.csv"), LogWithoutTiming(dir_ / (loop.name + "_b") / "log.csv"))
        << loop.name;
    // The run's resolved config keeps the effects, with their defaults filled.
    const json resolved = ReadJson(dir_ / (loop.name + "_b") / "config.resolved.json");
    EXPECT_EQ(resolved["som"]["effects"][2]["delay_s"], 0.0);
    EXPECT_EQ(resolved["som"]["effects"][2]["max_delay_s"], 1.0);
  }
}

TEST_F(Effects, ZeroMagnitudeEffectsLeaveReplaysBitIdentical) {
  const fs::path rec4 = dir_ / "rec4", rec5 = dir_ / "rec5";
  recording::Write(rec4, Swing(4, 1.0, 0.6));
  recording::Write(rec5, Swing(5, 1.0, 0.6));
  for (const auto& [model, rec] : {std::pair<json, fs::path>{LinearModel(), rec4}, {FemModel(), rec5}}) {
    const std::string tag = model["plugin"].get<std::string>().substr(6);
    const fs::path a = ReplayCli(dir_, tag + "_plain", model, rec);
    const fs::path b = ReplayCli(dir_, tag + "_zero", WithEffects(model, ZeroEffects(tag != "linear_com")), rec);
    EXPECT_EQ(ReadFile(a / "replay.csv"), ReadFile(b / "replay.csv")) << tag;
    EXPECT_EQ(ReadFile(a / "node_error.csv"), ReadFile(b / "node_error.csv")) << tag;
    EXPECT_EQ(ReadJson(a / "replay.json")["reward_cm2"], ReadJson(b / "replay.json")["reward_cm2"]) << tag;
  }
}

// Every replay reports the no-model baseline beside its RMSE: the lower corners moving rigidly
// with the recorded upper corners from frame 0's offset. On the Swing recording the cloth does
// move rigidly with its grasp, so the baseline is exact and no model can beat it; the FEM's
// replay error is then all the model's, and replay.json says the model does not beat it.
TEST_F(Effects, ReplaysReportTheRigidBaselineAndSaySoWhenTheModelDoesNotBeatIt) {
  const fs::path rec = dir_ / "rec_baseline";
  recording::Write(rec, Swing(5, 1.0, 0.6));
  const fs::path out = ReplayCli(dir_, "baseline_fem", FemModel(), rec);
  const json j = ReadJson(out / "replay.json");
  ASSERT_TRUE(j.contains("baseline")) << j.dump();
  EXPECT_LT(j["baseline"]["lower_corner_rmse_m"].get<double>(), 1e-12);
  EXPECT_GT(j["lower_corner_rmse_m"].get<double>(), 1e-4);
  EXPECT_EQ(j["baseline"]["model_beats_baseline"], false);
  // A synthetic FEM recording (the cloth swings): the baseline is far from exact, and the skill
  // is 1 - model / baseline.
  ASSERT_EQ(RunCli("synth configs/diagnose/fem5.json --out '" + (dir_ / "swinging").string() +
                   "' --duration-s 3 --set '/sensor={\"plugin\": \"sensor/ideal\"}'").exit_code, 0);
  const CliResult r = RunCli("replay configs/diagnose/fem5.json --recording '" + (dir_ / "swinging").string() + "' --out '" +
                             (dir_ / "swinging_replay").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("no-model baseline"));
  const json k = ReadJson(dir_ / "swinging_replay" / "replay.json");
  const double model = k["lower_corner_rmse_m"], baseline = k["baseline"]["lower_corner_rmse_m"];
  EXPECT_GT(baseline, 5e-3);
  EXPECT_DOUBLE_EQ(k["baseline"]["skill"].get<double>(), 1 - model / baseline);
  EXPECT_EQ(k["baseline"]["model_beats_baseline"], model < baseline);
}

TEST_F(Effects, ADelayOfKStepsShiftsTheReplayedUpperCornersByExactlyKSteps) {
  // Replaying with delay k Ts must equal replaying the recording whose upper corners are k
  // frames late, bit for bit (lower corners, every node's error); twice the same.
  const int k = 3;
  for (const auto& [model, n] : {std::pair<json, int>{LinearModel(), 4}, {FemModel(), 5}}) {
    const std::string tag = model["plugin"].get<std::string>().substr(6);
    const recording::Recording rec = Swing(n, 1.0, 0.4);
    const fs::path original = dir_ / (tag + "_rec"), shifted = dir_ / (tag + "_shifted");
    recording::Write(original, rec);
    recording::Write(shifted, ShiftCorners(rec, k));
    const json delayed = WithEffects(model, {{{"plugin", "effect/actuation_delay"}, {"delay_s", k * kTs}}});
    const fs::path a = ReplayCli(dir_, tag + "_delayed", delayed, original);
    const fs::path again = ReplayCli(dir_, tag + "_delayed_again", delayed, original);
    const fs::path b = ReplayCli(dir_, tag + "_late_corners", model, shifted);
    // replay.csv holds the recording's lower corners (the same in both) and the model's.
    EXPECT_EQ(ReadFile(a / "replay.csv"), ReadFile(b / "replay.csv")) << tag;
    EXPECT_EQ(ReadFile(a / "replay.csv"), ReadFile(again / "replay.csv")) << tag << ": reset is clean";
    // Against the original recording the model's upper corners are k frames late: their 3D
    // error at frame t is |u(t) - u(t - k)| (node_error.csv, 6 digits).
    const auto errors = ReadCsvRows(a / "node_error.csv");
    const int N = n * n, ul = N - n;
    for (int t = 0; t < rec.num_frames(); ++t) {
      Eigen::Vector3d d;
      for (int ax = 0; ax < 3; ++ax) d[ax] = rec.positions(ax * N + ul, t) - rec.positions(ax * N + ul, std::max(0, t - k));
      EXPECT_NEAR(errors[t][1 + ul], d.norm(), 1e-6 * (1 + d.norm())) << tag << " frame " << t;
    }
  }
}

TEST_F(Effects, DragSlowsAFallingCloth) {
  // The cloth starts flat and horizontal, held by its upper edge's corners, and falls (the FEM
  // cloth swings down about the upper edge; the linear one sags from its horizontal rest shape
  // and oscillates about the sag). Air drag opposes the normal velocity: the lower corners
  // fall more slowly and oscillate less.
  // The force is held over each step (explicit), so c1 stays below the cloth's mass per area
  // over Ts (FEM: ρ/Ts = 10 N s/m³; the linear COM's 0.1 kg nodes: ~900).
  struct Case {
    json model;
    int n;
    double c1;
  };
  for (const Case& c : {Case{LinearModel(), 4, 200.0}, Case{FemModel(), 5, 4.0}}) {
    const std::string tag = c.model["plugin"].get<std::string>().substr(6);
    const fs::path rec = dir_ / (tag + "_rec");
    recording::Write(rec, Horizontal(c.n, 0.6));
    const fs::path a = ReplayCli(dir_, tag + "_still", c.model, rec);
    const fs::path b = ReplayCli(dir_, tag + "_drag", WithEffects(c.model, {{{"plugin", "effect/drag"},
        {"linear_n_s_per_m3", c.c1}, {"quadratic_n_s2_per_m4", 0.72}}}), rec);
    // replay.csv columns: t, real xL yL zL xR yR zR, model xL yL zL ...: model zL is column 9.
    const auto still = ReadCsvRows(a / "replay.csv"), drag = ReadCsvRows(b / "replay.csv");
    // The vertical travel of the lower corner over the 0.6 s: the FEM cloth falls less far,
    // the springy linear one also oscillates less about its sag.
    auto travel = [](const std::vector<std::vector<double>>& rows) {
      double sum = 0;
      for (size_t t = 1; t < rows.size(); ++t) sum += std::abs(rows[t][9] - rows[t - 1][9]);
      return sum;
    };
    EXPECT_GT(travel(still), 0.01) << tag << ": falls";
    EXPECT_LT(travel(drag), 0.9 * travel(still)) << tag;
    if (tag == "fem_som") {
      for (size_t t = 2; t <= 15; ++t) EXPECT_GT(drag[t][9], still[t][9]) << "t = " << still[t][0];
    }
  }
}

TEST_F(Effects, AWrappedModelListsItsEffectsParametersAfterItsOwn) {
  const fs::path cfg = WriteConfig(dir_, "c.json", {{"som", WithEffects(LinearModel(), json::parse(R"([
      {"plugin": "effect/drag", "linear_n_s_per_m3": 1.5}, {"plugin": "effect/actuation_delay"},
      {"plugin": "effect/drag"}])"))}});
  const runner::ValidatedConfig v = runner::LoadAndValidate(cfg, {}, false);
  auto model = runner::CreateModel(v, "/som", kTs);
  EXPECT_EQ(model->name(), "model/linear_com + effect/drag + effect/actuation_delay + effect/drag");
  EXPECT_THAT(model->ParamNames(),
              ::testing::ElementsAre("kx_n_per_m", "ky_n_per_m", "kz_n_per_m", "bx_n_s_per_m", "by_n_s_per_m",
                                     "bz_n_s_per_m", "delta_l0z_m", "drag.linear_n_s_per_m3",
                                     "drag.quadratic_n_s2_per_m4", "actuation_delay.delay_s",
                                     "drag_2.linear_n_s_per_m3", "drag_2.quadratic_n_s2_per_m4"));
  Eigen::VectorXd p = model->Params();
  ASSERT_EQ(p.size(), 12);
  EXPECT_EQ(p[7], 1.5);
  p[9] = 0.04;
  model->SetParams(p);
  EXPECT_EQ(model->Params()[9], 0.04);
  // A value an effect refuses leaves every parameter as it was.
  Eigen::VectorXd bad = p;
  bad[0] = -1.0;
  bad[9] = -0.5;
  EXPECT_THROW(model->SetParams(bad), ::clothmpc::RuntimeError);
  EXPECT_EQ(model->Params(), p);
}

// A replay asked to stop where the model accelerates beyond a bound (the stability probe of
// clothmpc diagnose) stops at the first such frame and covers exactly the frames it replayed, the
// same frames as the whole replay; without a bound, or one no frame reaches, it is the whole replay.
TEST_F(Effects, AReplayStopsWhereTheModelAcceleratesBeyondTheBound) {
  const recording::Recording rec = Swing(5, 1.0, 0.6);
  const fs::path cfg = WriteConfig(dir_, "fem.json", {{"som", FemModel()}});
  const runner::ValidatedConfig v = runner::LoadAndValidate(cfg, {}, false);
  auto model = runner::CreateModel(v, "/som", kTs);
  const runner::ReplayResult whole = runner::Replay(*model, rec);
  EXPECT_FALSE(whole.stopped);
  ASSERT_EQ(whole.model.cols(), rec.num_frames());
  // The largest mesh RMS acceleration of the whole replay, from its frames.
  const int n = whole.grid.num_nodes();
  double peak = 0;
  int peak_frame = -1;
  for (int t = 2; t < rec.num_frames(); ++t) {
    const double a = (whole.model.col(t) - 2 * whole.model.col(t - 1) + whole.model.col(t - 2)).norm() / std::sqrt(n) / (kTs * kTs);
    if (a > peak) peak = a, peak_frame = t;
  }
  ASSERT_GT(peak, 0.0);
  runner::ReplayOptions o;
  o.stop_above_acceleration_m_per_s2 = 0.999 * peak;
  const runner::ReplayResult stopped = runner::Replay(*model, rec, o);
  EXPECT_TRUE(stopped.stopped);
  EXPECT_LE(stopped.model.cols(), peak_frame + 1);
  EXPECT_EQ(stopped.t_s.size(), static_cast<size_t>(stopped.model.cols()));
  EXPECT_EQ(stopped.real.cols(), stopped.model.cols());
  EXPECT_EQ(stopped.lower_corner_error_m.size(), static_cast<size_t>(stopped.model.cols()));
  EXPECT_EQ(stopped.model, whole.model.leftCols(stopped.model.cols()));
  o.stop_above_acceleration_m_per_s2 = 2 * peak;
  const runner::ReplayResult unreached = runner::Replay(*model, rec, o);
  EXPECT_FALSE(unreached.stopped);
  EXPECT_EQ(unreached.model, whole.model);
  EXPECT_EQ(unreached.reward, whole.reward);
}

TEST_F(Effects, LearnModelRecoversAnActuationDelay) {
  // The data: the linear model replayed with a 50 ms delay (2.5 steps), recorded with the
  // commanded (not the delayed) upper corners, as a camera would see a cloth that lags its
  // gripper's command. The fit frees only actuation_delay.delay_s.
  const double delay = 0.05;
  const recording::Recording command = Swing(4, 2.0, 0.5);
  const fs::path cmd_dir = dir_ / "command";
  recording::Write(cmd_dir, command);
  const fs::path gen = WriteConfig(dir_, "gen.json", {{"som", WithEffects(LinearModel(), {{{"plugin", "effect/actuation_delay"}, {"delay_s", delay}}})}});
  const runner::ValidatedConfig v = runner::LoadAndValidate(gen, {}, false);
  auto model = runner::CreateModel(v, "/som", kTs);
  const runner::ReplayResult made = runner::Replay(*model, command);
  recording::Recording data = command;
  data.positions = made.model;
  const int N = 16;
  for (int node : {command.grid.upper_left(), command.grid.upper_right()}) {
    for (int a = 0; a < 3; ++a) data.positions.row(a * N + node) = command.positions.row(a * N + node);
  }
  recording::Write(dir_ / "data", data);
  json m = LinearModel();
  m["effects"] = {{{"plugin", "effect/actuation_delay"}}};
  const json theta = {-41.7998405537012, -39.1879707090799, -91.4967890838762, -1.72864429464933,
                      -1.33085664353071, -2.2554123678956, 0.0709542759848484};
  json mean = json::array(), scale = json::array();
  for (double t : theta) mean.push_back(t), scale.push_back(1.0);
  mean.push_back(1.0);     // delay 10 ms to start
  scale.push_back(0.01);   // θ_norm 1 = 10 ms
  const json learn = {{"model", m}, {"n", 4}, {"ts_s", kTs}, {"recordings", {(dir_ / "data").string()}},
                      {"learner", "bobyqa"}, {"nlopt", {{"max_evaluations", 80}, {"xtol_rel", 1e-8}}},
                      {"parameters", {{"free", {"actuation_delay.delay_s"}}, {"scale", scale}, {"mean", mean},
                                      {"variance", json::array({1, 1, 1, 1, 1, 1, 1, 4})},
                                      {"lower", json::array({-100, -100, -100, -10, -10, -10, 0, 0})},
                                      {"upper", json::array({0, 0, 0, 0, 0, 0, 1, 10})}}}};
  const fs::path cfg = WriteConfig(dir_, "learn.json", learn);
  const CliResult r = RunCli("learn model '" + cfg.string() + "' --quiet --out '" + (dir_ / "fit").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json res = ReadJson(dir_ / "fit" / "result.json");
  EXPECT_EQ(res["free"], json::array({"actuation_delay.delay_s"}));
  // Within 1 ms (1/20 of a step). Not exact: the reward also weighs the top row ((1/n)²),
  // whose corners are the commands in the data but late in the model, which pulls the optimum
  // slightly below the true delay (measured: 49.5 ms).
  EXPECT_NEAR(res["theta"]["actuation_delay.delay_s"].get<double>(), delay, 1e-3) << res.dump(2);
  // The fit is an order of magnitude better than BOBYQA's first evaluation.
  const std::string ev = ReadFile(dir_ / "fit" / "evaluations.csv");
  const std::string first = ev.substr(ev.find('\n') + 1);
  std::vector<double> e1;
  std::stringstream fs1(first.substr(0, first.find('\n')));
  for (std::string f; std::getline(fs1, f, ',');) e1.push_back(std::stod(f));
  EXPECT_GT(res["reward_cm2"].get<double>(), 0.1 * e1.at(2));
}

TEST_F(Effects, BadEffectEntriesAreOneLineWithTheirPointerAndExit2) {
  struct Case {
    std::string effects, expected;
  };
  const std::vector<Case> cases = {
      {R"([{"plugin": "effect/drag"}, {"plugin": "effect/actuation_delay", "delay_s": -0.1}])",
       "/som/effects/1/delay_s = -0.1; expected a number in [0, 60] [s]"},
      {R"([{"plugin": "effect/drag", "linear": 1}])",
       "/som/effects/0/linear = 1; unknown key (did you mean \"linear_n_s_per_m3\"?); allowed keys: "
       "linear_n_s_per_m3, quadratic_n_s2_per_m4"},
      {R"([{"plugin": "effect/dragg"}])", "/som/effects/0/plugin = \"effect/dragg\" is not a known plug-in; known effects: "},
      {R"([{"plugin": "model/fem_som"}])", "/som/effects/0/plugin = \"model/fem_som\" is not a known plug-in; known effects: "},
      {R"({"plugin": "effect/drag"})", "/som/effects = {\"plugin\":\"effect/drag\"}; expected an array"},
      {R"([{"plugin": "effect/actuation_delay", "delay_s": 2}])",
       "/som/effects/0/plugin = \"effect/actuation_delay\"; effect/actuation_delay failed to create: "
       "effect/actuation_delay: delay_s = 2; expected a number in [0, max_delay_s = 1] [s]"},
      {R"([{"plugin": "effect/sag_offset", "delta_g_m_per_s2": 0.5}])",
       "/som/effects/0/plugin = \"effect/sag_offset\"; effect/sag_offset failed to create: effect/sag_offset: "
       "delta_g_m_per_s2 = 0.5 needs the cloth's mass"}};
  for (const Case& c : cases) {
    const fs::path out = dir_ / "out";
    const CliResult r = RunCli("run configs/sim_lin.json --out '" + out.string() + "' --set '/som/effects=" + c.effects + "'");
    EXPECT_EQ(r.exit_code, 2) << c.effects;
    EXPECT_THAT(r.err, HasSubstr("--set: " + c.expected)) << c.effects;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.effects;
  }
  // An actuation or sensing effect cannot enter the COM's linear matrices (unless at zero).
  const CliResult com = RunCli("run configs/sim_lin.json --out '" + (dir_ / "out").string() +
                               "' --set '/com/effects=[{\"plugin\": \"effect/drag\"}, "
                               "{\"plugin\": \"effect/sensor_latency\", \"latency_s\": 0.1}]'");
  EXPECT_EQ(com.exit_code, 2);
  EXPECT_EQ(com.err, "--set: /com/effects/1/plugin = \"effect/sensor_latency\"; model/linear_com + effect/drag + "
                     "effect/sensor_latency: get_linear: effect/sensor_latency changes the model's grasp or output, "
                     "which its linear matrices x+ = A x + B u + Ts f cannot hold; use it on a nonlinear model, or at "
                     "zero magnitude (the controller predicts with the COM's linear matrices; put it on /som or /bsom)\n");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  // A hem is point masses with their inertia: a linear model has no node masses to take them.
  const CliResult hem = RunCli("run configs/sim_lin.json --out '" + (dir_ / "out").string() +
                               "' --set '/com/effects=[{\"plugin\": \"effect/hem_mass\", \"extra_mass_kg\": 0.01}]'");
  EXPECT_EQ(hem.exit_code, 2);
  EXPECT_EQ(hem.err, "--set: /com/effects/0/plugin = \"effect/hem_mass\"; effect/hem_mass adds point masses with their "
                     "inertia, which model/linear_com cannot take (it has no set_node_mass); expected a model with node "
                     "masses, e.g. model/fem_som or model/bullet_som\n");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  // The same on a linear B-SOM, found when the observer takes the matrices at its reset.
  json bsom_entry = WithEffects(LinearModel(), {{{"plugin", "effect/actuation_delay"}, {"delay_s", 0.02}}});
  bsom_entry.erase("local_frame");
  const CliResult bsom = RunCli("run configs/sim_lin.json --out '" + (dir_ / "out").string() +
                                "' --set '/observer={\"plugin\": \"observer/bsom\"}' --set '/bsom=" +
                                bsom_entry.dump() + "'");
  EXPECT_EQ(bsom.exit_code, 1) << bsom.err;
  EXPECT_THAT(bsom.err, HasSubstr("effect/actuation_delay changes the model's grasp or output"));
}

}  // namespace
}  // namespace clothmpc::testing
