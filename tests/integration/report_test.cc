// `clothmpc report` end to end. Compiled twice (tests/integration/CMakeLists.txt):
// - integration_report_test: a run folder built here with known signals (a cosine reference,
//   a desired TCP with a known lag, an actual TCP with a known error and orientation error,
//   vision with known noise, a 10 Hz hold and a camera-blocking window); every figure of
//   report.json against its closed form; the pinned errors; the plot files.
// - integration_report_pipeline_test (CLOTHMPC_REPORT_PIPELINE): `clothmpc run
//   configs/paper/sim_lin_traj6.json` (data pack) then `clothmpc report`, (e) against KPI1's
//   per-axis RMSE in kpis.json.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using Vec3 = Eigen::Vector3d;

const char* kCol[6] = {"xL", "xR", "yL", "yR", "zL", "zR"};
const char* kCorner[2] = {"left", "right"};
const char* kAxis[3] = {"x", "y", "z"};

[[maybe_unused]] std::string Num(double v) {  // not every variant of this file writes numbers
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

Vec3 Xyz(const json& j) { return {j["x"].get<double>(), j["y"].get<double>(), j["z"].get<double>()}; }

#ifndef CLOTHMPC_REPORT_PIPELINE

// ---------------------------------------------------------------------------------------------
// The synthetic run. Row i (0..N-1) is at t_i = (i+1) Ts; x_i = i Ts = t_i - t_0.
//   shared motion   S(x) = (A, B, 0) cos(ω (x + τ/2))      (so S(t_0) = S(t_0 - τ))
//   reference       ref_c = S(x_i) + R_c                    (a horizontal corner line along x)
//   true corners    y_c   = ref_c + k_c E_i,  E_i = (εx, -εy (-1)^i, εz sin(ω x_i))
//   desired TCP     p_des = S(x_i - τ) + D,   R_des = R_ref Rx(α0 (-1)^i)
//   actual TCP      p_act = p_des - Δ_i,      Δ_i = (δx, δy (-1)^i, δz cos(ω x_i)),
//                   R_act = R_des Ry(β), its quaternion negated on odd rows (same rotation)
//   vision          sample k >= 1 captured at row 5k-1, held from row 5k+4 on (10 Hz, 100 ms):
//                   vis_c = y_c(capture) + n_k + b_k, n_k known noise, b_k = 5 cm while the
//                   camera is blocked (capture in [3, 4] s); NaN before the first sample
//   estimate        est_c = y_c + k_c (1, 0, -1) mm
// 500 rows at 20 ms are 5 periods of ω = π rad/s, so sums of cos², sin² are exactly N/2.
constexpr int kN = 500;
constexpr double kTs = 0.02;
constexpr double kW = 3.14159265358979323846;  // ω [rad/s]
constexpr double kTau = 3 * kTs;
constexpr double kA = 0.1, kB = 0.05;
constexpr double kEx = 0.001, kEy = 0.002, kEz = 0.003;
constexpr double kDx = 0.004, kDy = 0.005, kDz = 0.006;
constexpr double kAlpha0 = 0.01, kBeta = 0.05, kDh = 0.09;
constexpr double kSigma = 0.002;
constexpr double kBlockStart = 3.0, kBlockEnd = 4.0, kPushStart = 6.0, kPushDuration = 0.5;
const double kK[2] = {1.0, 2.0};
const Vec3 kR[2] = {{-0.2, 0.0, 0.3}, {0.2, 0.0, 0.3}};
const Vec3 kD(0.0, 0.0, 0.8);

double T(int i) { return (i + 1) * kTs; }
double Alt(int i) { return i % 2 == 0 ? 1.0 : -1.0; }
Vec3 S(double x) { return Vec3(kA, kB, 0) * std::cos(kW * (x + kTau / 2)); }
Vec3 E(int i) { return {kEx, -kEy * Alt(i), kEz * std::sin(kW * i * kTs)}; }
Vec3 Delta(int i) { return {kDx, kDy * Alt(i), kDz * std::cos(kW * i * kTs)}; }
// The vision sample a row holds: -1 before the first delivery.
int SampleOf(int i) { return (i + 1) / 5 - 1 >= 1 ? (i + 1) / 5 - 1 : -1; }
int CaptureRow(int k) { return 5 * k - 1; }
bool Blocked(int k) { return T(CaptureRow(k)) >= kBlockStart && T(CaptureRow(k)) <= kBlockEnd; }
Vec3 Noise(int k) { return kSigma * ((k * 37) % 11 - 5) / 5.0 * Vec3(1, -1, 0.5); }
Vec3 Block(int k) { return Blocked(k) ? Vec3(0.05, 0.05, 0.05) : Vec3::Zero(); }
int Outcome(int i) {
  const int k = (i + 1) / 5 - 1;
  if ((i + 1) % 5 != 0 || k < 1) return -1;  // no delivery in this row
  if (k == 20) return 2;                     // one LATE
  if (k == 30) return 4;                     // one INVALID
  return Blocked(k) ? 3 : 1;                 // FAR while blocked, else ACCEPTED
}
Eigen::Matrix3d RRef() {
  Eigen::Matrix3d R;
  R.col(0) = Vec3(0, 1, 0);   // Y_L
  R.col(1) = Vec3(1, 0, 0);   // X_L
  R.col(2) = Vec3(0, 0, -1);  // -Z_L: straight down
  return R;
}
Eigen::Matrix3d RDes(int i) { return RRef() * Eigen::AngleAxisd(kAlpha0 * Alt(i), Vec3::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d RAct(int i) { return RDes(i) * Eigen::AngleAxisd(kBeta, Vec3::UnitY()).toRotationMatrix(); }

Vec3 Ref(int i, int c) { return S(i * kTs) + kR[c]; }
Vec3 Y(int i, int c) { return Ref(i, c) + kK[c] * E(i); }
Vec3 PDes(int i) { return S(i * kTs - kTau) + kD; }
Vec3 PAct(int i) { return PDes(i) - Delta(i); }
Vec3 Vis(int i, int c) {
  const int k = SampleOf(i);
  if (k < 0) return Vec3::Constant(NAN);
  return Y(CaptureRow(k), c) + Noise(k) + Block(k);
}

std::string Header() {
  std::ostringstream h;
  h << "t_s,step";
  for (const char* p : {"ref_", "y_", "cmd_", "u_local_"}) {
    for (const char* c : kCol) h << "," << p << c << "_m";
  }
  for (const char* p : {"tcp_des_", "tcp_act_"}) {
    for (const char* c : {"x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"}) h << "," << p << c;
  }
  h << ",compute_s,sequence_id,sequence_index,solver_status,iterations,link_error_m,fallback";
  for (const char* p : {"vis_", "est_"}) {
    for (const char* c : kCol) h << "," << p << c << "_m";
  }
  h << ",vis_capture_s,vis_outcome,robot_clipped_total";
  return h.str();
}

void Corners(std::ostringstream& o, const std::function<Vec3(int)>& f) {
  const Vec3 l = f(0), r = f(1);
  for (double v : {l.x(), r.x(), l.y(), r.y(), l.z(), r.z()}) o << "," << Num(v);
}

void Pose(std::ostringstream& o, const Vec3& p, const Eigen::Matrix3d& R, double sign) {
  const Eigen::Quaterniond q(R);
  for (double v : {p.x(), p.y(), p.z(), sign * q.x(), sign * q.y(), sign * q.z(), sign * q.w()}) o << "," << Num(v);
}

// Writes the synthetic run folder (the three files `clothmpc run` writes).
fs::path MakeRun(const std::string& name) {
  const fs::path dir = FreshDir(name);
  std::ostringstream log;
  log << Header() << "\n";
  for (int i = 0; i < kN; ++i) {
    log << Num(T(i)) << "," << i;
    Corners(log, [&](int c) { return Ref(i, c); });
    Corners(log, [&](int c) { return Y(i, c); });
    Corners(log, [&](int c) -> Vec3 { return PDes(i) + (c == 0 ? -0.15 : 0.15) * Vec3::UnitX(); });  // cmd: unused
    Corners(log, [&](int) -> Vec3 { return Vec3::Zero(); });                                          // u_local: unused
    Pose(log, PDes(i), RDes(i), 1.0);
    Pose(log, PAct(i), RAct(i), Alt(i));
    log << ",0.001,0,0,0,5,0,0";
    Corners(log, [&](int c) -> Vec3 { return Vis(i, c); });
    Corners(log, [&](int c) -> Vec3 { return Y(i, c) + kK[c] * Vec3(0.001, 0, -0.001); });
    const int k = SampleOf(i);
    log << "," << (k < 0 ? "nan" : Num(T(CaptureRow(k)))) << "," << Outcome(i) << "," << i / 100 << "\n";
  }
  WriteFile(dir / "log.csv", log.str());
  const json block = {{"t_start_s", kBlockStart}, {"t_end_s", kBlockEnd}, {"size_m", {0.4, 0.1, 1.0}},
                      {"center_start_m", {1, 0, 0}}, {"center_end_m", {1, 1, 0}}};
  const json push = {{"kind", "tcp"}, {"t_start_s", kPushStart}, {"duration_s", kPushDuration}, {"displacement_m", {0.0, 0.0, -0.01}}};
  // config.resolved.json as `clothmpc run` writes it: the default scheme with the fixture's T_s,
  // Δh and disturbances, resolved by `clothmpc validate` (the host copies the camera block into
  // /sensor/occluders and the push into /robot/pushes).
  const CliResult resolved = RunCli("validate configs/default.json --set /controller/ts_s=" + Num(kTs) +
                                    " --set /controller/tcp_offset_m=" + Num(kDh) + " --set '/disturbances/camera_block=[" +
                                    block.dump() + "]' --set '/disturbances/push=[" + push.dump() + "]'");
  if (resolved.exit_code != 0) throw std::runtime_error("clothmpc validate: " + resolved.err);
  WriteFile(dir / "config.resolved.json", resolved.out);
  WriteFile(dir / "kpis.json", json({{"kpi1_m", 0.00123}, {"rmse", {{"xL_m", 0.001}}}, {"feedback_far", 10}}).dump(2));
  return dir;
}

// The reductions of report.json, computed from per-row closed forms.
struct Expected {
  int used = 0, nan_rows = 0;
  Vec3 rmse = Vec3::Zero(), max_abs = Vec3::Zero(), mean = Vec3::Zero();
  double rmse_norm = 0, max_norm = 0;
  std::vector<double> t_max;  // every time whose norm ties the max (to 1e-12)
};

Expected Reduce(const std::function<Vec3(int)>& e, const std::function<bool(int)>& in) {
  Expected x;
  Vec3 sq = Vec3::Zero();
  for (int i = 0; i < kN; ++i) {
    if (!in(i)) continue;
    const Vec3 v = e(i);
    if (!v.allFinite()) {
      ++x.nan_rows;
      continue;
    }
    ++x.used;
    x.mean += v;
    sq += v.cwiseAbs2();
    x.max_abs = x.max_abs.cwiseMax(v.cwiseAbs());
    x.max_norm = std::max(x.max_norm, v.norm());
  }
  for (int i = 0; i < kN; ++i) {
    if (in(i) && e(i).allFinite() && e(i).norm() >= x.max_norm - 1e-12) x.t_max.push_back(T(i));
  }
  x.mean /= x.used;
  x.rmse = (sq / x.used).cwiseSqrt();
  x.rmse_norm = std::sqrt(sq.sum() / x.used);
  return x;
}

// Values go through "%.17g" and back; the report sums in a different order: 1e-12 m is far
// above that round-off (~1e-17 m per term, 500 terms) and far below any figure checked.
constexpr double kTol = 1e-12;

void ExpectStats(const json& s, const Expected& x, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_TRUE(s.is_object()) << s;
  EXPECT_EQ(s["rows_used"].get<int>(), x.used);
  EXPECT_EQ(s["rows_excluded_nan"].get<int>(), x.nan_rows);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(s["rmse_m"][kAxis[a]].get<double>(), x.rmse[a], kTol) << kAxis[a];
    EXPECT_NEAR(s["max_abs_m"][kAxis[a]].get<double>(), x.max_abs[a], kTol) << kAxis[a];
    EXPECT_NEAR(s["mean_m"][kAxis[a]].get<double>(), x.mean[a], kTol) << kAxis[a];
  }
  EXPECT_NEAR(s["rmse_norm_m"].get<double>(), x.rmse_norm, kTol);
  EXPECT_NEAR(s["max_norm_m"].get<double>(), x.max_norm, kTol);
  EXPECT_THAT(x.t_max, ::testing::Contains(s["t_max_norm_s"].get<double>()));
}

bool InCamera(int i) {
  const int k = SampleOf(i);
  const bool t_in = T(i) >= kBlockStart && T(i) <= kBlockEnd;
  return t_in || (k >= 0 && T(CaptureRow(k)) >= kBlockStart && T(CaptureRow(k)) <= kBlockEnd);
}
bool InPush(int i) {
  const int k = SampleOf(i);
  auto in = [](double t) { return t >= kPushStart && t <= kPushStart + kPushDuration; };
  return in(T(i)) || (k >= 0 && in(T(CaptureRow(k))));
}

TEST(Report, EveryFigureMatchesItsClosedForm) {
  const fs::path dir = MakeRun("report_closed_form");
  const CliResult r = RunCli("report '" + dir.string() + "' --no-plot");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("left lower corner [mm]"));
  EXPECT_THAT(r.out, HasSubstr("right lower corner [mm]"));
  const json rep = ReadJson(dir / "report.json");
  EXPECT_EQ(rep["format"], "clothmpc-report/1");
  EXPECT_EQ(rep["rows"], kN);
  EXPECT_EQ(rep["tcp_offset_m"], kDh);

  // Offset = y - actual TCP at the first row = R_c - D + k_c E_0 + Δ_0 (S(t_0) = S(t_0 - τ)).
  Vec3 offset[2];
  for (int c = 0; c < 2; ++c) {
    offset[c] = kR[c] - kD + kK[c] * E(0) + Delta(0);
    EXPECT_LT((Xyz(rep["offset_m"][kCorner[c]]) - offset[c]).norm(), kTol);
  }

  // The windows: camera block once (it is in /disturbances and /sensor/occluders), the push,
  // no wind (zero velocity).
  ASSERT_EQ(rep["windows"].size(), 2u) << rep["windows"];
  EXPECT_EQ(rep["windows"][0], json({{"kind", "camera_block"}, {"t_start_s", 3.0}, {"t_end_s", 4.0}}));
  EXPECT_EQ(rep["windows"][1], json({{"kind", "push"}, {"t_start_s", 6.0}, {"t_end_s", 6.5}}));
  int n_cam = 0, n_any = 0;
  for (int i = 0; i < kN; ++i) {
    n_cam += !InCamera(i);
    n_any += !InCamera(i) && !InPush(i);
  }
  EXPECT_EQ(rep["subsets"]["outside_camera_block"]["rows"], n_cam);
  EXPECT_EQ(rep["subsets"]["outside_disturbances"]["rows"], n_any);

  const std::vector<std::pair<std::string, std::function<bool(int)>>> subsets = {
      {"all", [](int) { return true; }},
      {"outside_camera_block", [](int i) { return !InCamera(i); }},
      {"outside_disturbances", [](int i) { return !InCamera(i) && !InPush(i); }}};
  // The per-row closed forms of every difference (see the derivation at the top).
  auto L = [](int i) -> Vec3 { return S(i * kTs) - S(i * kTs - kTau); };
  // The report puts each vision sample back at its capture time: row i has a vision value
  // only if it is the capture row of a sample the log delivers (k >= 1, delivered by row kN-1).
  auto vis_part = [](int i, int c, const std::function<Vec3(int, int)>& f) -> Vec3 {
    (void)c;
    const int k = (i + 1) / 5;
    const bool captured = (i + 1) % 5 == 0 && k >= 1 && CaptureRow(k + 1) <= kN - 1;
    return captured ? f(k, i) : Vec3::Constant(NAN);
  };
  const std::map<std::string, std::function<Vec3(int, int)>> rows = {
      {"a_mpc", [&](int i, int c) -> Vec3 { return L(i) - kK[c] * E(0) - Delta(0); }},
      {"b_robot", [&](int i, int) -> Vec3 { return Delta(i); }},
      {"c_cloth_vision",
       [&](int i, int c) {
         return vis_part(i, c, [&](int k, int ic) -> Vec3 {
           return S(i * kTs - kTau) - S(ic * kTs) - Delta(i) + Delta(0) + kK[c] * (E(0) - E(ic)) - Noise(k) - Block(k);
         });
       }},
      {"d_total",
       [&](int i, int c) {
         return vis_part(i, c, [&](int k, int ic) -> Vec3 {
           return S(i * kTs) - S(ic * kTs) - kK[c] * E(ic) - Noise(k) - Block(k);
         });
       }},
      {"e_tracking", [&](int i, int c) -> Vec3 { return -kK[c] * E(i); }},
      {"f_vision",
       [&](int i, int c) {
         return vis_part(i, c, [&](int k, int ic) -> Vec3 {
           return S(ic * kTs) + kK[c] * E(ic) + Noise(k) + Block(k) - S(i * kTs) - kK[c] * E(i);
         });
       }},
      {"g_estimate", [](int, int c) -> Vec3 { return kK[c] * Vec3(0.001, 0, -0.001); }},
  };
  for (const auto& kv : rows) {
    const std::string& key = kv.first;
    const std::function<Vec3(int, int)>& f = kv.second;
    for (int c = 0; c < 2; ++c) {
      for (const auto& [sub, in] : subsets) {
        ExpectStats(rep["differences"][key][kCorner[c]][sub],
                    Reduce([&f, c](int i) -> Vec3 { return f(i, c); }, in), key + " " + kCorner[c] + " " + sub);
      }
    }
  }
  // Orientation errors over the rigid piece: Δh (z_des - z_ref) = Δh (-sin α_i, 0, 1 - cos α_i),
  // Δh (z_des - z_act) = Δh (-(1 - cos β) sin α_i, -sin β, -(1 - cos β) cos α_i).
  const std::map<std::string, std::pair<std::function<Vec3(int)>, double>> orientation = {
      {"a_orientation",
       {[](int i) -> Vec3 { return kDh * Vec3(-std::sin(kAlpha0 * Alt(i)), 0, 1 - std::cos(kAlpha0)); }, kAlpha0}},
      {"b_orientation",
       {[](int i) -> Vec3 {
          return kDh * Vec3(-(1 - std::cos(kBeta)) * std::sin(kAlpha0 * Alt(i)), -std::sin(kBeta),
                            -(1 - std::cos(kBeta)) * std::cos(kAlpha0));
        },
        kBeta}}};
  for (const auto& [key, f_angle] : orientation) {
    for (const auto& [sub, in] : subsets) {
      const json& s = rep["differences"][key]["tcp"][sub];
      ExpectStats(s, Reduce(f_angle.first, in), key + " " + sub);
      // The angle from the rotation matrices: 1e-9 rad covers the quaternion round trip.
      EXPECT_NEAR(s["angle"]["max_rad"].get<double>(), f_angle.second, 1e-9) << key;
      EXPECT_NEAR(s["angle"]["rmse_rad"].get<double>(), f_angle.second, 1e-9) << key;
    }
  }

  // The closed forms proper, on every row (5 whole periods): cos², sin² average to 1/2.
  const json& d = rep["differences"];
  for (int c = 0; c < 2; ++c) {
    const json& e = d["e_tracking"][kCorner[c]]["all"];
    EXPECT_NEAR(e["rmse_m"]["x"].get<double>(), kK[c] * kEx, kTol);
    EXPECT_NEAR(e["rmse_m"]["y"].get<double>(), kK[c] * kEy, kTol);
    EXPECT_NEAR(e["rmse_m"]["z"].get<double>(), kK[c] * kEz / std::sqrt(2.0), kTol);
    EXPECT_NEAR(e["max_abs_m"]["z"].get<double>(), kK[c] * kEz, kTol);
    EXPECT_NEAR(e["mean_m"]["x"].get<double>(), -kK[c] * kEx, kTol);
    EXPECT_NEAR(e["mean_m"]["y"].get<double>(), 0.0, kTol);
    const json& a = d["a_mpc"][kCorner[c]]["all"];
    const double lag = 2 * kA * std::sin(kW * kTau / 2), bias = kK[c] * kEx + kDx;
    EXPECT_NEAR(a["rmse_m"]["x"].get<double>(), std::sqrt(lag * lag / 2 + bias * bias), kTol);
    EXPECT_NEAR(a["max_abs_m"]["x"].get<double>(), lag + bias, kTol);
    EXPECT_NEAR(a["mean_m"]["x"].get<double>(), -bias, kTol);
    const double lag_y = 2 * kB * std::sin(kW * kTau / 2), bias_y = kK[c] * kEy - kDy;
    EXPECT_NEAR(a["rmse_m"]["y"].get<double>(), std::sqrt(lag_y * lag_y / 2 + bias_y * bias_y), kTol);
    EXPECT_NEAR(a["rmse_m"]["z"].get<double>(), kDz, kTol);
    EXPECT_NEAR(a["mean_m"]["z"].get<double>(), -kDz, kTol);
  }
  const json& b = d["b_robot"]["left"]["all"];
  EXPECT_LT((Xyz(b["rmse_m"]) - Vec3(kDx, kDy, kDz / std::sqrt(2.0))).norm(), kTol);
  EXPECT_LT((Xyz(b["max_abs_m"]) - Vec3(kDx, kDy, kDz)).norm(), kTol);
  EXPECT_LT((Xyz(b["mean_m"]) - Vec3(kDx, 0, 0)).norm(), kTol);
  const json& oa = d["a_orientation"]["tcp"]["all"];
  EXPECT_LT((Xyz(oa["rmse_m"]) - kDh * Vec3(std::sin(kAlpha0), 0, 1 - std::cos(kAlpha0))).norm(), kTol);
  const json& ob = d["b_orientation"]["tcp"]["all"];
  EXPECT_LT((Xyz(ob["rmse_m"]) - kDh * Vec3((1 - std::cos(kBeta)) * std::sin(kAlpha0), std::sin(kBeta),
                                            (1 - std::cos(kBeta)) * std::cos(kAlpha0))).norm(), kTol);
  // Vision exists only on the capture rows of the delivered samples (k = 1 .. kN/5 - 1): the
  // other rows are left out and counted.
  EXPECT_EQ(d["d_total"]["left"]["all"]["rows_used"], kN / 5 - 1);
  EXPECT_EQ(d["d_total"]["left"]["all"]["rows_excluded_nan"], kN - (kN / 5 - 1));

  // KPI1 from (e) over the logged rows: ½ (||e_L|| + ||e_R||), e = per-axis RMSE.
  const double eL = Vec3(kEx, kEy, kEz / std::sqrt(2.0)).norm();
  EXPECT_NEAR(rep["kpi1_from_log_m"].get<double>(), 0.5 * (eL + 2 * eL), kTol);
  EXPECT_EQ(rep["kpis"]["kpi1_m"], 0.00123);  // kpis.json, copied

  int counts[5] = {0, 0, 0, 0, 0}, none = 0;
  for (int i = 0; i < kN; ++i) Outcome(i) < 0 ? ++none : ++counts[Outcome(i)];
  EXPECT_EQ(rep["vision_outcome_rows"], json({{"none", none}, {"passed", counts[0]}, {"accepted", counts[1]},
                                              {"late", counts[2]}, {"far", counts[3]}, {"invalid", counts[4]}}));
  EXPECT_EQ(rep["vision_rejected_rows"], counts[2] + counts[3] + counts[4]);
  EXPECT_EQ(rep["robot_clipped_total"], (kN - 1) / 100);

  const std::string md = ReadFile(dir / "report.md");
  EXPECT_THAT(md, HasSubstr("| (d) total |"));
  EXPECT_THAT(md, HasSubstr("## Outside the disturbance windows"));
  EXPECT_FALSE(fs::exists(dir / "report.png"));  // --no-plot
  EXPECT_FALSE(fs::exists(dir / "report.pdf"));
}

TEST(Report, JsonPrintsTheReportAndCornerSelectsTheTables) {
  const fs::path dir = MakeRun("report_json");
  const CliResult r = RunCli("report '" + dir.string() + "' --no-plot --json --corner right");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out), ReadJson(dir / "report.json"));
  const std::string md = ReadFile(dir / "report.md");
  EXPECT_THAT(md, HasSubstr("## right lower corner"));
  EXPECT_THAT(md, ::testing::Not(HasSubstr("## left lower corner")));
}

// A real run's log (clothmpc sim-vs-real writes one): no true corners y_* and no capture times.
// The offset comes from the first row with a vision sample, the held vision is compared as
// logged, and what needs y is not available.
TEST(Report, ALogWithoutTrueCornersTakesTheOffsetFromTheFirstVisionSample) {
  const fs::path dir = MakeRun("report_no_y");
  std::istringstream in(ReadFile(dir / "log.csv"));
  std::string line;
  std::getline(in, line);
  std::vector<bool> keep;
  std::string header;
  {
    std::istringstream hs(line);
    for (std::string f; std::getline(hs, f, ',');) {
      keep.push_back(f.rfind("y_", 0) != 0 && f != "vis_capture_s");
      if (keep.back()) header += (header.empty() ? "" : ",") + f;
    }
  }
  std::ostringstream out;
  out << header << "\n";
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string f, kept;
    for (size_t c = 0; std::getline(ls, f, ','); ++c) {
      if (keep[c]) kept += (kept.empty() ? "" : ",") + f;
    }
    out << kept << "\n";
  }
  WriteFile(dir / "log.csv", out.str());
  const CliResult r = RunCli("report '" + dir.string() + "' --no-plot");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json rep = ReadJson(dir / "report.json");
  // The first sample is held from row 9 on (sample 1, captured at row 4).
  const int first = 9;
  ASSERT_EQ(SampleOf(first), 1);
  ASSERT_EQ(SampleOf(first - 1), -1);
  EXPECT_NEAR(rep["offset_t_s"].get<double>(), T(first), 1e-12);
  Vec3 offset[2];
  for (int c = 0; c < 2; ++c) {
    offset[c] = Vis(first, c) - PAct(first);
    EXPECT_LT((Xyz(rep["offset_m"][kCorner[c]]) - offset[c]).norm(), kTol) << kCorner[c];
  }
  EXPECT_EQ(rep["columns"]["true_corners"], false);
  const json& d = rep["differences"];
  for (const char* key : {"e_tracking", "f_vision", "g_estimate"}) EXPECT_TRUE(d[key].contains("unavailable")) << key;
  EXPECT_TRUE(rep["kpi1_from_log_m"].is_null());
  const std::function<bool(int)> all = [](int) { return true; };
  for (int c = 0; c < 2; ++c) {
    // Held as logged: ref - vis on every row with a sample; (a) with the vision's offset.
    ExpectStats(d["d_total"][kCorner[c]]["all"], Reduce([c](int i) -> Vec3 { return Ref(i, c) - Vis(i, c); }, all),
                std::string("d_total ") + kCorner[c]);
    ExpectStats(d["a_mpc"][kCorner[c]]["all"], Reduce([&, c](int i) -> Vec3 { return Ref(i, c) - PDes(i) - offset[c]; }, all),
                std::string("a_mpc ") + kCorner[c]);
    ExpectStats(d["c_cloth_vision"][kCorner[c]]["all"],
                Reduce([&, c](int i) -> Vec3 { return PAct(i) + offset[c] - Vis(i, c); }, all), std::string("c ") + kCorner[c]);
  }
  EXPECT_THAT(ReadFile(dir / "report.md"), HasSubstr("offset = vis - actual TCP position at the first row with both"));
}

// The pinned one-line errors: exit 2, nothing written.
TEST(Report, MalformedLogGivesTheOneLineErrorAndWritesNothing) {
  const fs::path dir = MakeRun("report_malformed");
  std::istringstream in(ReadFile(dir / "log.csv"));
  std::ostringstream out;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    if (++line_no == 5) {  // the third field (ref_xL_m) of the fourth data row
      std::vector<std::string> fields;
      std::istringstream ls(line);
      for (std::string f; std::getline(ls, f, ',');) fields.push_back(f);
      fields[2] = "abc";
      line.clear();
      for (size_t c = 0; c < fields.size(); ++c) line += (c ? "," : "") + fields[c];
    }
    out << line << "\n";
  }
  WriteFile(dir / "log.csv", out.str());
  const CliResult r = RunCli("report '" + dir.string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, (dir / "log.csv").string() + ":5: column 3 = \"abc\"; expected a number\n");
  EXPECT_TRUE(r.out.empty()) << r.out;
  for (const char* f : {"report.json", "report.md", "report.png", "report.pdf"}) EXPECT_FALSE(fs::exists(dir / f)) << f;

  // A missing column, named with the header line.
  const fs::path dir2 = MakeRun("report_missing_column");
  std::istringstream in2(ReadFile(dir2 / "log.csv"));
  std::ostringstream out2;
  const std::string header = Header();
  size_t drop = 0;
  {
    std::istringstream hs(header);
    std::string f;
    for (size_t c = 0; std::getline(hs, f, ','); ++c) {
      if (f == "tcp_act_qw") drop = c;
    }
  }
  for (std::string line; std::getline(in2, line);) {
    std::istringstream ls(line);
    std::string f, kept;
    for (size_t c = 0; std::getline(ls, f, ','); ++c) {
      if (c != drop) kept += (kept.empty() ? "" : ",") + f;
    }
    out2 << kept << "\n";
  }
  WriteFile(dir2 / "log.csv", out2.str());
  const CliResult r2 = RunCli("report '" + dir2.string() + "'");
  EXPECT_EQ(r2.exit_code, 2);
  EXPECT_EQ(r2.err, (dir2 / "log.csv").string() +
                        ":1: no column \"tcp_act_qw\"; clothmpc report needs t_s, ref_*, tcp_des_*, tcp_act_*, and y_* or vis_*\n");
  EXPECT_FALSE(fs::exists(dir2 / "report.json"));

  // No run folder; an unfinished run (no kpis.json).
  const CliResult r3 = RunCli("report /nonexistent/run");
  EXPECT_EQ(r3.exit_code, 2);
  EXPECT_EQ(r3.err, "/nonexistent/run: not a run folder (no such directory)\n");
  fs::remove(dir2 / "kpis.json");
  const CliResult r4 = RunCli("report '" + dir2.string() + "'");
  EXPECT_EQ(r4.exit_code, 2);
  EXPECT_EQ(r4.err, (dir2 / "kpis.json").string() +
                        ": no such file; the run did not finish (kpis.json is written last)\n");
}

bool StartsWith(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

// Debian's python3 with matplotlib is part of the set-up (tools/setup): the plot is drawn.
TEST(Report, PlotWritesPngAndPdf) {
  const fs::path dir = MakeRun("report_plot");
  const CliResult r = RunCli("report '" + dir.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_THAT(r.out, HasSubstr("report.png, report.pdf}"));
  const std::string png = ReadFile(dir / "report.png"), pdf = ReadFile(dir / "report.pdf");
  EXPECT_GT(png.size(), 10000u);
  EXPECT_GT(pdf.size(), 5000u);
  EXPECT_TRUE(StartsWith(png, "\x89PNG\r\n\x1a\n")) << "not a PNG";
  EXPECT_TRUE(StartsWith(pdf, "%PDF-")) << "not a PDF";
  // Atomic writes leave no temporary files behind.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_NE(e.path().extension(), ".tmp") << e.path();
}

// Without python or matplotlib: a one-line warning and exit 0 by default; exit 1 with --plot.
TEST(Report, MissingPythonOrMatplotlibWarnsUnlessThePlotWasAskedFor) {
  const fs::path dir = MakeRun("report_no_python");
  const CliResult r = RunCli("report '" + dir.string() + "'", "CLOTHMPC_PYTHON=/nonexistent/python3");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "clothmpc report: warning: plot skipped: no Python interpreter /nonexistent/python3 "
                   "(No such file or directory); set $CLOTHMPC_PYTHON or install python3-matplotlib\n");
  EXPECT_TRUE(fs::exists(dir / "report.json"));
  EXPECT_TRUE(fs::exists(dir / "report.md"));
  EXPECT_FALSE(fs::exists(dir / "report.png"));
  const CliResult forced = RunCli("report '" + dir.string() + "' --plot", "CLOTHMPC_PYTHON=/nonexistent/python3");
  EXPECT_EQ(forced.exit_code, 1);
  EXPECT_THAT(forced.err, ::testing::StartsWith("clothmpc report: plot skipped: no Python interpreter"));

  // A python whose matplotlib cannot be imported (a shadowing module on PYTHONPATH).
  const fs::path shadow = FreshDir("report_shadow_matplotlib");
  WriteFile(shadow / "matplotlib.py", "raise ImportError('shadowed for the test', name='matplotlib')\n");
  const CliResult no_mpl = RunCli("report '" + dir.string() + "' --plot", "PYTHONPATH='" + shadow.string() + "'");
  EXPECT_EQ(no_mpl.exit_code, 1);
  EXPECT_THAT(no_mpl.err, HasSubstr("cannot import matplotlib"));
  EXPECT_THAT(no_mpl.err, HasSubstr("clothmpc report: plot skipped: "));
  EXPECT_THAT(no_mpl.err, HasSubstr("lacks numpy or matplotlib"));
  EXPECT_FALSE(fs::exists(dir / "report.png"));
}

#else  // CLOTHMPC_REPORT_PIPELINE

// The real pipeline: (e) is KPI1's error. KPI1 in kpis.json counts the t = 0 sample, which
// log.csv does not hold; for sim_lin_traj6 its error is zero (docs/results.md: "the initial sample
// (t = 0, zero error)"), so rmse_kpi^2 (N + 1) = rmse_log^2 N. Both are checked: (e) against a
// recomputation from log.csv, and (e) rescaled against kpis.json.
TEST(ReportPipeline, TrackingErrorIsKpi1sError) {
  const fs::path dir = FreshDir("report_pipeline");
  const CliResult run = RunCli("run configs/paper/sim_lin_traj6.json --quiet --out '" + dir.string() + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err << "\n(data pack: " << DataPack() << ")";
  const CliResult r = RunCli("report '" + dir.string() + "' --no-plot");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json rep = ReadJson(dir / "report.json");
  const json kpis = ReadJson(dir / "kpis.json");
  ASSERT_TRUE(rep["columns"]["vision"].get<bool>()) << "log.csv has no vis_ columns";

  // Recompute RMSE(ref - y) per coordinate from log.csv.
  std::istringstream in(ReadFile(dir / "log.csv"));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream hs(line);
    for (std::string f; std::getline(hs, f, ',');) names.push_back(f);
  }
  std::map<std::string, double> sq;
  int n = 0;
  while (std::getline(in, line)) {
    std::map<std::string, double> row;
    std::stringstream ls(line);
    size_t i = 0;
    for (std::string f; std::getline(ls, f, ','); ++i) row[names.at(i)] = std::stod(f);
    for (const char* c : kCol) sq[c] += std::pow(row[std::string("ref_") + c + "_m"] - row[std::string("y_") + c + "_m"], 2);
    ++n;
  }
  ASSERT_EQ(rep["rows"].get<int>(), n);
  for (int c = 0; c < 2; ++c) {
    for (int a = 0; a < 3; ++a) {
      const std::string col = std::string(kAxis[a]) + (c == 0 ? "L" : "R");
      const double e = rep["differences"]["e_tracking"][kCorner[c]]["all"]["rmse_m"][kAxis[a]].get<double>();
      EXPECT_NEAR(e, std::sqrt(sq[col] / n), 1e-12) << col;
      EXPECT_NEAR(std::sqrt(e * e * n / (n + 1)), kpis["rmse"][col + "_m"].get<double>(), 1e-9) << col;
    }
  }
  // And KPI1 itself, from the rescaled per-axis RMSEs.
  double kpi1 = 0;
  for (int c = 0; c < 2; ++c) {
    const Vec3 e = Xyz(rep["differences"]["e_tracking"][kCorner[c]]["all"]["rmse_m"]);
    kpi1 += 0.5 * e.norm() * std::sqrt(static_cast<double>(n) / (n + 1));
  }
  EXPECT_NEAR(kpi1, kpis["kpi1_m"].get<double>(), 1e-9);
}

#endif  // CLOTHMPC_REPORT_PIPELINE

}  // namespace
}  // namespace clothmpc::testing
