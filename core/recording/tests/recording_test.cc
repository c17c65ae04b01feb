#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/recording/metrics.h"
#include "clothmpc/recording/pack_import.h"
#include "clothmpc/recording/recording.h"

namespace clothmpc::recording {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path DataPack() {
  if (const char* env = std::getenv("CLOTHMPC_DATA")) return env;
  return fs::path(CLOTHMPC_SOURCE_DIR) / ".." / "shared" / "data";
}

fs::path Temp(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("clothmpc_rec_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

Recording Small() {
  Recording r;
  r.grid = {2, 3};
  r.positions = Eigen::MatrixXd::Random(18, 4);
  r.t_s = {0.0, 0.1, 0.2, 0.35};
  Track g;
  g.t_s = {0.0, 0.05};
  g.values = Eigen::MatrixXd::Random(2, 6);
  r.grasp = g;
  r.meta["source"] = "test";
  return r;
}

TEST(Recording, WriteReadRoundTripIsExact) {
  const fs::path d = Temp("roundtrip");
  const Recording r = Small();
  Write(d, r);
  const Recording back = Read(d);
  EXPECT_EQ(back.grid, r.grid);
  EXPECT_EQ(back.t_s, r.t_s);
  EXPECT_EQ(back.positions, r.positions);  // shortest round-trip text: bit-exact
  ASSERT_TRUE(back.grasp.has_value());
  EXPECT_EQ(back.grasp->values, r.grasp->values);
  EXPECT_FALSE(back.tcp.has_value());
  EXPECT_EQ(back.meta["source"], "test");
  // Velocity of frame 2 by backward difference.
  EXPECT_NEAR(back.State(2)[18 + 4], (r.positions(4, 2) - r.positions(4, 1)) / 0.1, 1e-9);
}

TEST(Recording, BadFilesGiveFileLineErrors) {
  const fs::path d = Temp("bad");
  Write(d, Small());
  std::string mesh;
  {
    std::ifstream in(d / "mesh.csv");
    std::getline(in, mesh);  // header
  }
  // Non-monotonic time on line 3.
  std::ofstream(d / "mesh.csv") << mesh << "\n0" << std::string(18 * 2, ',').substr(0, 0);
  {
    std::ofstream out(d / "mesh.csv");
    out << mesh << "\n";
    for (double t : {0.0, 0.2, 0.1}) {
      out << t;
      for (int c = 0; c < 18; ++c) out << ",0";
      out << "\n";
    }
  }
  try {
    Read(d);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (d / "mesh.csv").string() +
                                         ":4: t_s = 0.1 is not after the previous sample (0.2); time must increase strictly");
  }
  // A wrong node count: meta says 2x3, the file has 2x2 columns.
  {
    std::ofstream out(d / "mesh.csv");
    out << "t_s,x0,x1,x2,x3,y0,y1,y2,y3,z0,z1,z2,z3\n0,0,0,0,0,0,0,0,0,0,0,0,0\n";
  }
  try {
    Read(d);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (d / "mesh.csv").string() +
                                         ":1: 13 columns, expected 19 (t_s + 6 nodes x 3 for the 2x3 mesh of meta.json)");
  }
  // A truncated row.
  {
    std::ofstream out(d / "mesh.csv");
    out << mesh << "\n0";
    for (int c = 0; c < 18; ++c) out << ",0";
    out << "\n0.1,0,0\n";
  }
  try {
    Read(d);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (d / "mesh.csv").string() + ":3: 3 columns, expected 19");
  }
  EXPECT_THROW(Read(Temp("nothing")), InputError);
}

TEST(PackImport, BadPackFilesGiveFileLineErrors) {
  const fs::path d = Temp("packbad");
  fs::create_directories(d);
  std::string header = "rec_ns,stamp_ns,seq,n";
  for (const char* a : {"x", "y", "z"})
    for (int k = 0; k < 16; ++k) header += std::string(",") + a + std::to_string(k);
  auto row = [](long long stamp, int n, int values) {
    std::string s = "1," + std::to_string(stamp) + ",1," + std::to_string(n);
    for (int c = 0; c < values; ++c) s += ",0.1";
    return s + "\n";
  };
  auto expect = [&](const std::string& body, const std::string& message) {
    std::ofstream(d / "m.csv") << header << "\n" << body;
    try {
      ReadPackMesh(d / "m.csv");
      FAIL() << message;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), (d / "m.csv").string() + message);
    }
  };
  expect(row(10, 4, 48) + row(5, 4, 48), ":3: stamp_ns = 5 is not after the previous sample; time must increase strictly");
  expect(row(10, 4, 48) + row(20, 4, 40), ":3: 44 columns, expected 52 (4 + 16 nodes x 3)");
  expect(row(10, 5, 48), ":2: n = 5, but the header has 16 nodes (n = 4)");
  std::ofstream(d / "h.csv") << "rec_ns,stamp_ns,x0\n";
  EXPECT_THROW(ReadPackMesh(d / "h.csv"), InputError);
}

std::string MeshHeader(int N, const char* last_axis = "z") {
  std::string h = "rec_ns,stamp_ns,seq,n";
  for (const char* a : {"x", "y", last_axis})
    for (int k = 0; k < N; ++k) h += std::string(",") + a + std::to_string(k);
  return h;
}

TEST(PackImport, MeshRecordingsAreKnownByTheirHeaderNotTheirName) {
  EXPECT_TRUE(IsPackMeshHeader(MeshHeader(16)));
  EXPECT_TRUE(IsPackMeshHeader(MeshHeader(100) + "\r"));
  // Not a square, but a mesh header: ReadPackMesh then says what is wrong (file:1).
  EXPECT_TRUE(IsPackMeshHeader(MeshHeader(15)));
  EXPECT_FALSE(IsPackMeshHeader(MeshHeader(16, "w")));
  // The pack's SOM state starts like a mesh (then vx.., vy.., vz..): not a mesh recording.
  std::string som = MeshHeader(16);
  for (const char* a : {"vx", "vy", "vz"})
    for (int k = 0; k < 16; ++k) som += std::string(",") + a + std::to_string(k);
  EXPECT_FALSE(IsPackMeshHeader(som));
  EXPECT_FALSE(IsPackMeshHeader("rec_ns,px,py,pz,qx,qy,qz,qw"));
  EXPECT_FALSE(IsPackMeshHeader(""));

  const fs::path d = Temp("session_scan");
  fs::create_directories(d / "sub");
  std::ofstream(d / "take_A.csv") << MeshHeader(16) << "\n";
  std::ofstream(d / "b_mesh.csv") << MeshHeader(9) << "\n";
  std::ofstream(d / "b_somstate.csv") << som << "\n";
  std::ofstream(d / "b_tcp.csv") << "rec_ns,stamp_ns,seq,px,py,pz,qx,qy,qz,qw\n";
  std::ofstream(d / "empty.csv");
  const PackSession s = ScanPackSession(d);
  ASSERT_EQ(s.meshes.size(), 2u);
  EXPECT_EQ(s.meshes[0], d / "b_mesh.csv");
  EXPECT_EQ(s.meshes[1], d / "take_A.csv");
  EXPECT_EQ(PackRecordingName(s.meshes[0]), "b");
  EXPECT_EQ(PackRecordingName(s.meshes[1]), "take_A");
  EXPECT_EQ(PackRecordingName(d / "n10_traj8_1_mesh.csv"), "n10_traj8_1");
  EXPECT_EQ(SkippedText(s), "skipped 4 files that are not pack mesh recordings: b_somstate.csv (columns rec_ns,stamp_ns,seq,n,...), "
                            "b_tcp.csv (columns rec_ns,stamp_ns,seq,px,...), empty.csv (empty), sub (is a directory)");
  std::string why;
  EXPECT_FALSE(IsPackMeshFile(d / "nope.csv", &why));
  EXPECT_EQ(why, "does not exist");
}

TEST(PackImport, CameraPoseLookupNamesTheMissingCalibration) {
  const fs::path d = Temp("campose_lookup");
  fs::create_directories(d);
  std::ofstream(d / "n4_calibration_campose.csv") << "rec_ns,px,py,pz,qx,qy,qz,qw\n1,0,0,0,0,0,0,1\n";
  EXPECT_EQ(CameraPoseFileFor(d / "take_A.csv", 4), d / "n4_calibration_campose.csv");
  try {
    CameraPoseFileFor(d / "take_B.csv", 7);
    FAIL() << "no n7 calibration";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (d / "take_B.csv").string() + ": no camera pose for this 7x7 mesh recording: " +
                                         (d / "n7_calibration_campose.csv").string() +
                                         " does not exist (the pack keeps one calibration per mesh size, "
                                         "n<n>_calibration_campose.csv, beside its recordings)");
  }
}

TEST(PackImport, OutlierStepRecordsReplacedTotalAndFraction) {
  // 3 x 3 nodes, 12 frames, still but for two spikes: frames 1..10 of 9 nodes are examined.
  Recording raw;
  raw.grid = {3, 3};
  raw.positions = Eigen::MatrixXd::Zero(27, 12);
  for (int t = 0; t < 12; ++t) raw.t_s.push_back(0.1 * t);
  raw.positions(2 * 9 + 4, 3) = 0.1;  // node 4, z, frame 3: 10 cm
  raw.positions(7, 8) = -0.05;        // node 7, x, frame 8: 5 cm
  PackProcessing steps;
  steps.reorder = steps.nan_fill = steps.transform = steps.trim = false;
  steps.smoothing = "none";
  steps.outliers = true;
  const Recording r = Process(raw, Eigen::Isometry3d::Identity(), steps);
  const nlohmann::json& step = r.meta["processing"].back();
  EXPECT_EQ(step["step"], "outliers");
  EXPECT_EQ(step["replaced"], 2);
  EXPECT_EQ(step["total"], 90);
  EXPECT_DOUBLE_EQ(step["fraction"].get<double>(), 2.0 / 90);
  EXPECT_EQ(r.positions.cwiseAbs().maxCoeff(), 0.0) << "both spikes replaced by their neighbours' mean";
  EXPECT_EQ(OutlierReport(r.meta["processing"]).value(),
            "outliers: replaced 2 of 90 node samples (2.2 %) that moved >= 4 cm from the previous frame");
  // Every node moving 5 cm per frame: all of it "outliers", which the report calls motion.
  for (int t = 0; t < 12; ++t) raw.positions.col(t).setConstant(0.05 * t);
  const Recording fast = Process(raw, Eigen::Isometry3d::Identity(), steps);
  EXPECT_EQ(fast.meta["processing"].back()["replaced"], 90);
  EXPECT_THAT(OutlierReport(fast.meta["processing"]).value(),
              HasSubstr("(100.0 %) that moved >= 4 cm from the previous frame; more than 5 % is more than outliers"));
  steps.outliers = false;
  EXPECT_FALSE(OutlierReport(Process(raw, Eigen::Isometry3d::Identity(), steps).meta["processing"]).has_value());
}

TEST(PackImport, ReorderRuleOnTheUsualEmissionOrder) {
  // The vision node emits column by column from the top-left of the image: raw index
  // c*n + (row from top). Camera x grows to the right, camera y grows downwards.
  const int n = 3, N = 9;
  Eigen::VectorXd raw(3 * N);
  for (int c = 0; c < n; ++c) {
    for (int rt = 0; rt < n; ++rt) {
      raw[c * n + rt] = 0.1 * c;          // x: column
      raw[N + c * n + rt] = 0.1 * rt;     // y: down the image
      raw[2 * N + c * n + rt] = 1.0;      // depth
    }
  }
  EXPECT_FALSE(ReorderFrame(raw, n));
  // Canonical: node k = r*n + c, r from the bottom (largest camera y).
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      EXPECT_DOUBLE_EQ(raw[r * n + c], 0.1 * c);
      EXPECT_DOUBLE_EQ(raw[N + r * n + c], 0.1 * (n - 1 - r));
    }
  }
}

TEST(PackImport, CameraToWorldReproducesTheAuthorsOnlineStates) {
  // Data README: reorder + NaN fill + transform reproduce 100 % of the rows of the online
  // world-frame state n4_traj8_1_somstate.csv within 1e-5 m.
  const fs::path dir = DataPack() / "cloth_id" / "train_2021_06_23";
  ASSERT_TRUE(fs::exists(dir)) << "the authors' data pack is missing (looked at " << DataPack() << ")";
  const Recording raw = ReadPackMesh(dir / "n4_traj8_1_mesh.csv");
  PackProcessing steps;
  steps.smoothing = "none";
  steps.trim = false;
  const Recording world = Process(raw, ReadCameraPose(CameraPoseFileFor(dir / "x", 4)), steps);
  CsvOptions o;
  o.has_header = true;
  o.allow_nan = true;
  const NumericTable som = ReadNumericCsv(dir / "n4_traj8_1_somstate.csv", o);
  int matched = 0, with_nan = 0;
  for (const std::vector<double>& row : som.rows) {
    const Eigen::Map<const Eigen::VectorXd> p(row.data() + 4, 48);
    // update_som publishes only NaN-free states, but the dump has a few rows whose NaN the
    // online node kept (unfilled corners); they cannot be compared.
    if (p.array().isNaN().any()) {
      ++with_nan;
      continue;
    }
    double best = 1e9;
    for (int t = 0; t < world.num_frames(); ++t) best = std::min(best, (world.positions.col(t) - p).cwiseAbs().maxCoeff());
    matched += best < 1e-5;
  }
  EXPECT_EQ(matched + with_nan, static_cast<int>(som.rows.size()));
  EXPECT_LT(with_nan, static_cast<int>(som.rows.size()) / 20);
  RecordProperty("rows_with_nan", with_nan);
}

TEST(PackImport, ProcessingResamplesTrimsAndPads) {
  const fs::path dir = DataPack() / "cloth_id" / "valid_2021_05_27";
  ASSERT_TRUE(fs::exists(dir)) << "the authors' data pack is missing (looked at " << DataPack() << ")";
  const Recording raw = ReadPackMesh(dir / "n10_traj8_1_mesh.csv");
  PackProcessing steps;
  steps.resample_ts_s = 0.015;
  steps.resize_n = 13;
  const Recording r = Process(raw, ReadCameraPose(CameraPoseFileFor(dir / "x", 10)), steps);
  EXPECT_EQ(r.grid.n_rows, 13);
  EXPECT_NEAR(r.UniformStep(), 0.015, 1e-12);
  // 50 static samples at both ends.
  EXPECT_EQ((r.positions.col(0) - r.positions.col(49)).norm(), 0.0);
  EXPECT_EQ((r.positions.col(r.num_frames() - 1) - r.positions.col(r.num_frames() - 50)).norm(), 0.0);
  EXPECT_GT((r.positions.col(50) - r.positions.col(51)).norm(), 0.0);
  // World frame: the cloth hangs in front of the robot (y about -0.4) with z up.
  EXPECT_NEAR(r.positions.row(169).mean(), -0.4, 0.2);
}

// The measured TCP beside a pack mesh, on the mesh's times after the processing: a 2 x 2 mesh
// whose nodes move between 1 s and 2 s of its 3 s, a TCP whose x is 0.01 t (t since the mesh's
// first stamp), resampled to 20 ms and trimmed: every TCP sample keeps x = 0.01 (t - shift) with
// the trim's shift, and the padding gets the held first and last poses.
TEST(PackImport, TheMeasuredTcpFollowsTheMeshsTimesThroughTheTrim) {
  const fs::path d = Temp("pack_tcp");
  fs::create_directories(d);
  const long long t0 = 1624000000000000000LL;
  {
    std::ofstream m(d / "n2_traj8_1_mesh.csv");
    m << "rec_ns,stamp_ns,seq,n";
    for (const char* a : {"x", "y", "z"}) {
      for (int k = 0; k < 4; ++k) m << "," << a << k;
    }
    m << "\n";
    for (int f = 0; f <= 30; ++f) {
      const double t = 0.1 * f, dx = 0.2 * std::clamp(t - 1.0, 0.0, 1.0);
      m << t0 + f * 100000000LL << "," << t0 + f * 100000000LL << "," << f << ",2";
      const double x[4] = {-0.15 + dx, -0.15 + dx, 0.15 + dx, 0.15 + dx}, y[4] = {-0.15, 0.15, -0.15, 0.15};
      for (double v : x) m << "," << v;
      for (double v : y) m << "," << v;
      for (int k = 0; k < 4; ++k) m << ",1.2";
      m << "\n";
    }
  }
  const auto write_tcp = [&](double from_s, double to_s) {
    std::ofstream tcp(d / "n2_traj8_1_tcp.csv");
    tcp << "rec_ns,stamp_ns,seq,px,py,pz,qx,qy,qz,qw\n";
    int k = 0;
    for (double t = from_s; t <= to_s + 1e-9; t += 0.05, ++k) {
      const long long st = t0 + std::llround(t * 1e9);
      tcp << st << "," << st << "," << k << "," << 0.01 * t << ",-0.4,0.3,0,0,0,1\n";
      if (k == 7) tcp << st << "," << st << "," << k << ",9,9,9,0,0,0,1\n";  // a repeated stamp: left out
    }
  };
  write_tcp(-0.2, 3.2);
  EXPECT_EQ(PackTcpFileFor(d / "n2_traj8_1_mesh.csv"), d / "n2_traj8_1_tcp.csv");
  EXPECT_TRUE(PackTcpFileFor(d / "take.csv").empty());
  const Recording raw = ReadPackMesh(d / "n2_traj8_1_mesh.csv");
  PackProcessing steps;
  steps.transform = false;
  steps.resample_ts_s = 0.02;
  steps.trim_pad = 5;
  const Recording r = Process(raw, Eigen::Isometry3d::Identity(), steps);
  const nlohmann::json trim = r.meta["processing"].back();
  ASSERT_EQ(trim["step"], "trim");
  const double shift = -trim["kept_from_s"].get<double>() + 5 * 0.02;
  const Track tcp = ReadPackTcp(d / "n2_traj8_1_tcp.csv", d / "n2_traj8_1_mesh.csv", r);
  ASSERT_GE(tcp.t_s.size(), 10u);
  EXPECT_LE(tcp.t_s.front(), r.t_s.front());
  EXPECT_GE(tcp.t_s.back(), r.t_s.back());
  for (size_t i = 0; i < tcp.t_s.size(); ++i) {
    // The stamps are read as doubles: 256 ns of resolution at 1.6e18 ns, 1e-6 s here at most.
    EXPECT_NEAR(tcp.values(static_cast<Eigen::Index>(i), 0), 0.01 * (tcp.t_s[i] - shift), 0.01 * 1e-6) << i;
    EXPECT_EQ(tcp.values(static_cast<Eigen::Index>(i), 6), 1.0);
    if (i > 0) EXPECT_GT(tcp.t_s[i], tcp.t_s[i - 1]);
  }
  // A TCP that stops before the motion ends does not cover the frames.
  write_tcp(-0.2, 1.5);
  try {
    ReadPackTcp(d / "n2_traj8_1_tcp.csv", d / "n2_traj8_1_mesh.csv", r);
    ADD_FAILURE() << "a TCP over half the frames was taken";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("n2_traj8_1_tcp.csv: covers"));
    EXPECT_THAT(e.what(), HasSubstr("expected a TCP over every frame"));
  }
  fs::remove_all(d);
}

TEST(Metrics, RewardWeighsRowsLikeTheAuthors) {
  const mesh::Grid g{2, 2};
  Eigen::MatrixXd real = Eigen::MatrixXd::Zero(12, 2), model = real;
  model(0, 0) = 0.01;  // node 0 (bottom row, w = 1), x, 1 cm at one of two frames
  model(2, 1) = 0.02;  // node 2 (top row, w = 1/2), x, 2 cm
  // -(1 * 1^2/2 + 0.25 * 2^2/2) cm^2
  EXPECT_NEAR(RowWeightedReward(real, model, g), -(0.5 + 0.5), 1e-12);
}

// The metrics read the matrices in place; every figure must be the one of the row-wise
// expressions they replaced, to the last bit (learning and diagnosis results depend on it).
TEST(Metrics, InPlaceSumsEqualTheRowWiseExpressionsBitForBit) {
  const mesh::Grid g{5, 4};
  const int n = g.num_nodes();
  std::srand(7);
  const Eigen::MatrixXd real = Eigen::MatrixXd::Random(3 * n, 613), model = real + 0.01 * Eigen::MatrixXd::Random(3 * n, 613);
  const Eigen::MatrixXd d = real - model;
  const Eigen::VectorXd node = NodeRmse(real, model, n);
  for (int k = 0; k < n; ++k) {
    const double sq = d.row(k).squaredNorm() + d.row(n + k).squaredNorm() + d.row(2 * n + k).squaredNorm();
    EXPECT_EQ(node[k], std::sqrt(sq / static_cast<double>(real.cols()))) << "node " << k;
  }
  const double l = node[g.lower_left()], r = node[g.lower_right()];
  EXPECT_EQ(LowerCornerRmse(real, model, g), std::sqrt(0.5 * (l * l + r * r)));
  const Eigen::VectorXd rows = RowSquaredErrorSums(real, model);
  for (Eigen::Index i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i], d.row(i).squaredNorm()) << "row " << i;
}

}  // namespace
}  // namespace clothmpc::recording
