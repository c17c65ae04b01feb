// Tests of sensor/rgbd_sim: the simulated camera into the host's vision chain (core/vision)
// on a flat and on a swung, curved cloth; depth noise against its model; dropouts and the NaN
// fill; an occluder; the clocks; the calibration in simulation; the plug-in through its C
// vtable. Tolerances are stated where they are asserted, with the measured values beside.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/sdk/abi.h"
#include "clothmpc/testing/plugin_library.h"
#include "clothmpc/vision/vision.h"
#include "rgbd_sim.h"

namespace clothmpc::rgbd_sim {
namespace {

using ::testing::HasSubstr;

const mesh::Grid kGrid{10, 10};

// The paper's 0.3 m cloth hanging flat 1 m in front of the default camera (the lower corners
// of traj 6's start are about here): x in [-0.15, 0.15], y = -0.4, z in [0.1, 0.4].
Eigen::VectorXd FlatCloth(const mesh::Grid& g = kGrid, double y = -0.4) {
  return mesh::InitialStateFromLowerCorners(g, Eigen::Vector3d(-0.15, y, 0.1),
                                            Eigen::Vector3d(0.15, y, 0.1));
}

// The same cloth swung towards the camera and curved, inextensibly: the angle to the
// vertical grows linearly from 0 at the top edge to `bottom_angle_rad` at the bottom edge, so
// a point at arc length s below the top moves by ((1 - cos ks)/k) towards the camera and sits
// sin(ks)/k below the top (k = bottom_angle / 0.3 m).
Eigen::VectorXd CurvedCloth(double bottom_angle_rad, const mesh::Grid& g = kGrid) {
  Eigen::VectorXd x = FlatCloth(g);
  const int n = g.num_nodes();
  const double h = 0.3, top = 0.4, k = bottom_angle_rad / h;
  for (int r = 0; r < g.n_rows; ++r) {
    const double s = h * (g.n_rows - 1 - r) / (g.n_rows - 1);
    for (int c = 0; c < g.n_cols; ++c) {
      const int i = g.node(r, c);
      x[n + i] = -0.4 - (1 - std::cos(k * s)) / k;
      x[2 * n + i] = top - std::sin(k * s) / k;
    }
  }
  return x;
}

Eigen::Matrix3Xd Positions(const Eigen::VectorXd& x, int n) {
  Eigen::Matrix3Xd p(3, n);
  for (int k = 0; k < n; ++k) p.col(k) = mesh::NodePosition(x, n, k);
  return p;
}

Options Noiseless() {
  Options o;
  o.noise = false;
  return o;
}

// Captures one frame of the state x and runs it through a VisionChain with the true X_WC.
vision::VisionSample CaptureToWorld(RgbdSim& sim, const Eigen::VectorXd& x, double t,
                                    vision::VisionChain* chain_in = nullptr,
                                    RecoveredMesh* raw_out = nullptr) {
  vision::VisionChain local;
  vision::VisionChain& chain = chain_in ? *chain_in : local;
  chain.SetCameraPose(sim.X_WC().matrix());
  const RecoveredMesh m = sim.Capture(kGrid, Positions(x, kGrid.num_nodes()), t);
  if (raw_out) *raw_out = m;
  return chain.Process(m.p_C, m.n_rows, m.n_cols, CLOTHMPC_FRAME_CAMERA_RAW, t, t + 0.1);
}

struct Errors {
  double max_m = 0, mean_m = 0, corners_max_m = 0, mean_abs_coord_m = 0;
};

Errors Compare(const vision::VisionSample& s, const Eigen::VectorXd& truth, const mesh::Grid& g) {
  Errors e;
  const int n = g.num_nodes();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d d = mesh::NodePosition(s.state, n, k) - mesh::NodePosition(truth, n, k);
    e.max_m = std::max(e.max_m, d.norm());
    e.mean_m += d.norm() / n;
    e.mean_abs_coord_m += d.cwiseAbs().sum() / (3.0 * n);
    if (k == g.lower_left() || k == g.lower_right()) {
      e.corners_max_m = std::max(e.corners_max_m, d.norm());
    }
  }
  return e;
}

// ---------------------------------------------------------------------------------------------
// Noiseless camera -> vision chain -> world nodes
// ---------------------------------------------------------------------------------------------

TEST(RgbdSimGeometry, NoiselessFlatClothIsRecoveredWithinTwoPixels) {
  RgbdSim sim(Noiseless(), 1);
  const Eigen::VectorXd truth = FlatCloth();
  const vision::VisionSample s = CaptureToWorld(sim, truth, 0.0);
  ASSERT_TRUE(s.usable) << s.reason;
  EXPECT_EQ(s.grid, kGrid);
  const Errors e = Compare(s, truth, kGrid);
  std::printf("flat noiseless: max %.3g mm, mean %.3g mm, lower corners %.3g mm\n",
              1e3 * e.max_m, 1e3 * e.mean_m, 1e3 * e.corners_max_m);
  // One pixel is 1.9 mm at 1 m: the mask's extreme pixels and float depth limit the error to
  // about half a pixel per axis (measured: max 0.9 mm, mean 0.5 mm).
  EXPECT_LT(e.max_m, 2e-3);
  EXPECT_LT(e.mean_m, 1e-3);
  EXPECT_LT(e.corners_max_m, 1.5e-3);
}

// A segmentation that loses a band of k pixels along the cloth's outline sees the cloth smaller
// by k pixels per side: at 1 m (1.9 mm per pixel) k = 5 takes 9.5 mm off each edge, so the
// lower corners come out about 9.5 mm higher and 9.5 mm further in, and the width 19 mm less.
TEST(RgbdSimGeometry, AnErodedSegmentationSeesTheClothSmallerByTheBandOnEverySide) {
  const Eigen::VectorXd truth = FlatCloth();
  const int n = kGrid.num_nodes();
  RgbdSim exact(Noiseless(), 1);
  const vision::VisionSample s0 = CaptureToWorld(exact, truth, 0.0);
  ASSERT_TRUE(s0.usable) << s0.reason;
  for (int k : {3, 5, 8}) {
    Options o = Noiseless();
    o.segmentation_erosion_px = k;
    RgbdSim sim(o, 1);
    const vision::VisionSample s = CaptureToWorld(sim, truth, 0.0);
    ASSERT_TRUE(s.usable) << s.reason;
    const double band = k * 1.0 / o.camera.fx_px;  // metres at the cloth's 1 m depth
    const Eigen::Vector3d l0 = mesh::NodePosition(s0.state, n, kGrid.lower_left());
    const Eigen::Vector3d r0 = mesh::NodePosition(s0.state, n, kGrid.lower_right());
    const Eigen::Vector3d l = mesh::NodePosition(s.state, n, kGrid.lower_left());
    const Eigen::Vector3d r = mesh::NodePosition(s.state, n, kGrid.lower_right());
    const Eigen::Vector3d ul = mesh::NodePosition(s.state, n, kGrid.upper_left());
    std::printf("erosion %d px: lower corners up %.2f / %.2f mm, in %.2f / %.2f mm (band %.2f mm)\n", k,
                1e3 * (l.z() - l0.z()), 1e3 * (r.z() - r0.z()), 1e3 * (l.x() - l0.x()), 1e3 * (r0.x() - r.x()),
                1e3 * band);
    // Within a pixel (1.9 mm) of the band, per axis and corner.
    for (double moved : {l.z() - l0.z(), r.z() - r0.z(), l.x() - l0.x(), r0.x() - r.x()}) {
      EXPECT_NEAR(moved, band, 1.9e-3);
    }
    EXPECT_NEAR((r0 - l0).norm() - (r - l).norm(), 2 * band, 2 * 1.9e-3);
    EXPECT_NEAR(mesh::NodePosition(s0.state, n, kGrid.upper_left()).z() - ul.z(), band, 1.9e-3);
  }
}

// The segmentation's wander moves every published mesh as a whole: 300 meshes 0.1 s apart of
// a still cloth, σ (10, 5, 8) mm and 0.2 s: the offsets' spread per camera axis within 20 % of
// σ and their correlation from one mesh to the next near exp(-0.1 / 0.2) = 0.61; by default
// none (the mesh is the same bit for bit).
TEST(RgbdSimGeometry, TheSegmentationsWanderMovesTheMeshAsAWholeWithTheGivenSpreadAndMemory) {
  const Eigen::VectorXd x = FlatCloth();
  const Eigen::Matrix3Xd p = Positions(x, kGrid.num_nodes());
  RgbdSim exact(Noiseless(), 1);
  const RecoveredMesh still = exact.Capture(kGrid, p, 0.0);
  Options o = Noiseless();
  o.segmentation_wander_m = Eigen::Vector3d(0.010, 0.005, 0.008);
  o.segmentation_wander_correlation_s = 0.2;
  RgbdSim sim(o, 1);
  std::vector<Eigen::Vector3d> e;
  for (int l = 0; l < 300; ++l) {
    const RecoveredMesh m = sim.Capture(kGrid, p, 0.1 * l);
    const Eigen::Vector3d d = m.p_C.col(0) - still.p_C.col(0);
    EXPECT_LT((m.p_C.colwise() - d - still.p_C).cwiseAbs().maxCoeff(), 1e-12) << "moved as a whole";
    e.push_back(d);
  }
  for (int i = 0; i < 3; ++i) {
    double s2 = 0, c = 0;
    for (size_t l = 0; l < e.size(); ++l) {
      s2 += e[l][i] * e[l][i];
      if (l > 0) c += e[l][i] * e[l - 1][i];
    }
    const double sd = std::sqrt(s2 / e.size()), rho = c / s2;
    std::printf("wander axis %d: sd %.2f mm (sigma %.2f), lag-1 correlation %.2f\n", i, 1e3 * sd, 1e3 * o.segmentation_wander_m[i], rho);
    EXPECT_NEAR(sd, o.segmentation_wander_m[i], 0.2 * o.segmentation_wander_m[i]) << i;
    EXPECT_NEAR(rho, std::exp(-0.1 / 0.2), 0.12) << i;
  }
  RgbdSim none(Noiseless(), 1);
  EXPECT_EQ((none.Capture(kGrid, p, 0.5).p_C - still.p_C).cwiseAbs().maxCoeff(), 0.0);
}

TEST(RgbdSimGeometry, NoiselessSwungCurvedClothIsRecoveredWithinFourMillimetres) {
  RgbdSim sim(Noiseless(), 1);
  for (double angle : {0.3, 0.6}) {
    const Eigen::VectorXd truth = CurvedCloth(angle);
    const vision::VisionSample s = CaptureToWorld(sim, truth, 0.0);
    ASSERT_TRUE(s.usable) << s.reason;
    const Errors e = Compare(s, truth, kGrid);
    std::printf("curved %.1f rad noiseless: max %.3g mm, mean %.3g mm, lower corners %.3g mm\n",
                angle, 1e3 * e.max_m, 1e3 * e.mean_m, 1e3 * e.corners_max_m);
    // The Coons patch follows the bowed outline; what is left is the pixel error and the
    // slide of the nodes along a surface curved in depth (measured at 0.6 rad: max 2.2 mm,
    // mean 1.7 mm, lower corners 2.2 mm; the plain bilinear grid had 28 mm at the left edge).
    EXPECT_LT(e.max_m, 4e-3) << angle;
    EXPECT_LT(e.corners_max_m, 3e-3) << angle;
    EXPECT_LT(e.mean_abs_coord_m, 0.03 / 10) << angle;  // a tenth of the B-SOM gate
  }
}

// ---------------------------------------------------------------------------------------------
// Noise and dropouts
// ---------------------------------------------------------------------------------------------

// Standard deviation of the depth error of the interior nodes (their windows lie inside the
// mask) over `frames` frames, measured against the noiseless camera's nodes.
double InteriorDepthNoise(double y_cloth, int frames) {
  Options noisy;
  noisy.depth_sigma_a_m = 0.0;
  noisy.depth_sigma_b_per_m = 1.42e-3;
  RgbdSim clean(Noiseless(), 1), sim(noisy, 42);
  const Eigen::VectorXd truth = FlatCloth(kGrid, y_cloth);
  const Eigen::Matrix3Xd p = Positions(truth, kGrid.num_nodes());
  const RecoveredMesh ref = clean.Capture(kGrid, p, 0.0);
  double sum2 = 0;
  int count = 0;
  for (int f = 0; f < frames; ++f) {
    const RecoveredMesh m = sim.Capture(kGrid, p, 0.0);
    for (int a = 1; a + 1 < m.n_rows; ++a) {
      for (int b = 1; b + 1 < m.n_cols; ++b) {
        const int k = a + b * m.n_rows;
        const double d = m.p_C(2, k) - ref.p_C(2, k);
        sum2 += d * d;
        ++count;
      }
    }
  }
  return std::sqrt(sum2 / count);
}

TEST(RgbdSimNoise, DepthErrorGrowsWithTheSquareOfTheDepthAsConfigured) {
  const double near = InteriorDepthNoise(-0.4, 20);  // depth 1.0 m
  const double far = InteriorDepthNoise(1.1, 20);    // depth 2.5 m
  // A node's depth is the median of 25 pixels: its standard deviation is about
  // sqrt(pi/2) sigma / 5 = 0.25 sigma(z) (0.36 mm at 1 m, 2.2 mm at 2.5 m).
  std::printf("depth noise of a node: %.3g mm at 1 m, %.3g mm at 2.5 m\n", 1e3 * near,
              1e3 * far);
  EXPECT_NEAR(near, 0.25 * 1.42e-3 * 1.0, 0.25 * 0.25 * 1.42e-3);
  EXPECT_NEAR(far, 0.25 * 1.42e-3 * 6.25, 0.25 * 0.25 * 1.42e-3 * 6.25);
  EXPECT_GT(far / near, 4.0);  // 6.25 expected
}

TEST(RgbdSimNoise, DropoutsGiveNaNNodesThatTheFillRepairs) {
  Options o;
  o.depth_sigma_b_per_m = 0.0;  // dropouts only
  o.dropout_probability = 0.3;
  o.depth_window_half_px = 0;   // a node's depth is one pixel: it drops out with p = 0.3
  RgbdSim sim(o, 7);
  const Eigen::VectorXd truth = FlatCloth();
  int usable = 0, repaired = 0, exact_interior = 0;
  double worst_fill = 0;
  for (int f = 0; f < 20; ++f) {
    RecoveredMesh raw;
    vision::VisionChain chain;
    const vision::VisionSample s = CaptureToWorld(sim, truth, 0.0, &chain, &raw);
    EXPECT_GT(raw.nan_nodes, 10) << f;  // 30 expected of 100
    EXPECT_EQ(raw.nan_nodes, (raw.p_C.array().isNaN().colwise().any()).count());
    if (!s.usable) {
      EXPECT_THAT(s.reason, HasSubstr("NaN after the fill"));
      continue;
    }
    ++usable;
    repaired += s.filled_nodes;
    EXPECT_EQ(s.filled_nodes, raw.nan_nodes);
    // Which canonical nodes were filled: raw (a from the top, b from the left) at a + b n_rows
    // is canonical (n_rows - 1 - a, b) for this camera (the reorder transposes and flips).
    const int n = kGrid.num_nodes();
    // The fill works in place, so a missing node may take values filled before it; every
    // filled value is still a mean of means of the nodes with a depth that border its cluster
    // of missing nodes (a convex combination), so its error is at most its distance to the
    // farthest of them. bound[k]: that distance for each missing canonical node k.
    std::vector<char> missing(n, 0);
    for (int a = 0; a < kGrid.n_rows; ++a) {
      for (int b = 0; b < kGrid.n_cols; ++b) {
        missing[kGrid.node(kGrid.n_rows - 1 - a, b)] = raw.p_C.col(a + b * kGrid.n_rows).hasNaN() ? 1 : 0;
      }
    }
    std::vector<double> bound(n, 0.0);
    std::vector<int> cluster_of(n, -1);
    for (int k0 = 0; k0 < n; ++k0) {
      if (!missing[k0] || cluster_of[k0] >= 0) continue;
      std::vector<int> cluster = {k0}, border;
      cluster_of[k0] = k0;
      for (size_t q = 0; q < cluster.size(); ++q) {
        const int r0 = cluster[q] / kGrid.n_cols, c0 = cluster[q] % kGrid.n_cols;
        for (auto [dr, dc] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
          const int rr = r0 + dr, cc = c0 + dc;
          if (rr < 0 || rr >= kGrid.n_rows || cc < 0 || cc >= kGrid.n_cols) continue;
          const int kk = kGrid.node(rr, cc);
          if (!missing[kk]) {
            border.push_back(kk);
          } else if (cluster_of[kk] < 0) {
            cluster_of[kk] = k0;
            cluster.push_back(kk);
          }
        }
      }
      for (int k : cluster) {
        for (int b : border) {
          bound[k] = std::max(bound[k], (mesh::NodePosition(truth, n, k) - mesh::NodePosition(truth, n, b)).norm());
        }
      }
    }
    for (int a = 0; a < kGrid.n_rows; ++a) {
      for (int b = 0; b < kGrid.n_cols; ++b) {
        const int k = kGrid.node(kGrid.n_rows - 1 - a, b);
        const bool was_nan = raw.p_C.col(a + b * kGrid.n_rows).hasNaN();
        const double err =
            (mesh::NodePosition(s.state, n, k) - mesh::NodePosition(truth, n, k)).norm();
        const int r = kGrid.n_rows - 1 - a;
        const bool interior = r > 0 && r + 1 < kGrid.n_rows && b > 0 && b + 1 < kGrid.n_cols;
        if (!was_nan) {
          EXPECT_LT(err, 2e-3) << k;  // untouched: the noiseless bound
        } else if (interior && err < 2e-3) {
          ++exact_interior;  // all 4 neighbours valid: their mean is the node (flat, even)
        } else {
          // The fill's bias: the mean lies inside the cloth (a lone missing edge node 11 mm
          // off with 3 neighbours, a corner 24 mm with 2; a cluster more). The authors' rule.
          EXPECT_LT(err, bound[k] + 2e-3) << k;
          worst_fill = std::max(worst_fill, err);
        }
      }
    }
  }
  std::printf("dropouts 0.3, 1 px windows: %d of 20 frames usable, %d nodes repaired (%d interior "
              "ones exact), worst biased fill %.3g mm\n", usable, repaired, exact_interior,
              1e3 * worst_fill);
  EXPECT_GT(exact_interior, 20);
  EXPECT_GT(usable, 5);
  EXPECT_GT(repaired, 100);
}

// ---------------------------------------------------------------------------------------------
// Occluders
// ---------------------------------------------------------------------------------------------

TEST(RgbdSimOccluder, ABoxInFrontOfTheClothSpoilsTheMeshOnlyDuringItsWindow) {
  // Half-way between camera and cloth, covering the left ~70 % of the cloth and both its left
  // corners, drifting 2 cm to the right during [0.3, 0.7] s (a person walking by, Sec. V-E).
  Options o = Noiseless();
  Occluder person;
  person.t_start_s = 0.3;
  person.t_end_s = 0.7;
  person.size_m = {0.13, 0.05, 0.3};
  person.center_start_m = {0.015, -0.9, 0.225};
  person.center_end_m = {0.035, -0.9, 0.225};
  o.occluders.push_back(person);
  RgbdSim sim(o, 1);
  const Eigen::VectorXd truth = FlatCloth();
  const double ts = 0.02;
  vision::VisionChain chain;
  chain.SetCameraPose(sim.X_WC().matrix());
  int during = 0, outside = 0;
  std::vector<double> m(3 * 100), v(3 * 100);
  for (int k = 1; k <= 60; ++k) {
    sim.Sense(kGrid, truth.data(), k * ts);
    Frame f;
    while (sim.Poll(k * ts, f)) {
      const vision::VisionSample s = chain.Process(f.mesh.p_C, f.mesh.n_rows, f.mesh.n_cols,
                                                   CLOTHMPC_FRAME_CAMERA_RAW, f.capture_time_s,
                                                   f.delivery_time_s);
      const bool blocked = person.ActiveAt(f.capture_time_s);
      if (blocked) {
        ++during;
        const double err = s.usable ? Compare(s, truth, kGrid).mean_abs_coord_m : HUGE_VAL;
        std::printf("t %.3f blocked: %s, mean |dx| %.3g m\n", f.capture_time_s,
                    s.usable ? "usable" : s.reason.c_str(), err);
        // The B-SOM gate (mean |x_V - x_SOM| > 0.03 m) must discard it, or it is unusable.
        EXPECT_GT(err, 0.03) << f.capture_time_s;
      } else {
        ++outside;
        ASSERT_TRUE(s.usable) << s.reason;
        EXPECT_LT(Compare(s, truth, kGrid).max_m, 2e-3) << f.capture_time_s;
      }
    }
  }
  EXPECT_EQ(during, 5);   // captures 0.3, 0.4, ..., 0.7
  EXPECT_GE(outside, 6);
}

// ---------------------------------------------------------------------------------------------
// Clocks
// ---------------------------------------------------------------------------------------------

struct Received {
  double capture, delivery, polled, stamp;
};

std::vector<Received> RunClock(const Options& o, double ts, int steps,
                               const std::function<Eigen::VectorXd(double)>& state_at,
                               std::vector<Eigen::VectorXd>* meshes = nullptr) {
  RgbdSim sim(o, 3);
  std::vector<Received> out;
  for (int k = 1; k <= steps; ++k) {
    const Eigen::VectorXd x = state_at(k * ts);
    sim.Sense(kGrid, x.data(), k * ts);
    Frame f;
    while (sim.Poll(k * ts, f)) {
      out.push_back({f.capture_time_s, f.delivery_time_s, k * ts, f.stamp_s});
      if (meshes) {
        vision::VisionChain chain;
        chain.SetCameraPose(sim.X_WC().matrix());
        meshes->push_back(chain.Process(f.mesh.p_C, f.mesh.n_rows, f.mesh.n_cols,
                                        CLOTHMPC_FRAME_CAMERA_RAW, f.capture_time_s,
                                        f.delivery_time_s).state);
      }
    }
  }
  return out;
}

TEST(RgbdSimClock, CapturesOnTheCameraClockDeliveredAfterTheLatencyAtThePublishRate) {
  Options o = Noiseless();  // 30 Hz camera, 10 Hz node, 0.1 s latency
  const Eigen::VectorXd x = FlatCloth();
  const std::vector<Received> got = RunClock(o, 0.02, 100, [&](double) { return x; });
  ASSERT_GE(got.size(), 18u);  // 2 s at 10 Hz, less the last latency
  for (size_t i = 0; i < got.size(); ++i) {
    const double m = got[i].capture * 30.0;
    EXPECT_NEAR(m, std::round(m), 1e-9) << "capture on the camera clock";
    EXPECT_NEAR(got[i].delivery, got[i].capture + 0.1, 1e-12);
    EXPECT_GE(got[i].polled, got[i].delivery - 1e-9);
    EXPECT_LT(got[i].polled, got[i].delivery + 0.02) << "received at the first step after";
    if (i > 0) {
      EXPECT_NEAR(got[i].capture - got[i - 1].capture, 0.1, 1e-9);
    }
  }
  EXPECT_NEAR(got.front().capture, 0.1, 1e-9);  // the first truth comes at t = Ts

  // Incommensurate clocks: camera 30 Hz from 5 ms, node 7 Hz. Each publication takes the
  // newest frame: captures on the camera clock, spaced by whole frames near 1/7 s.
  o.frame_phase_s = 0.005;
  o.publish_rate_hz = 7.0;
  const std::vector<Received> odd = RunClock(o, 0.02, 150, [&](double) { return x; });
  ASSERT_GE(odd.size(), 15u);
  for (size_t i = 0; i < odd.size(); ++i) {
    const double m = (odd[i].capture - 0.005) * 30.0;
    EXPECT_NEAR(m, std::round(m), 1e-9);
    // The node at l/7 takes the frame in (l/7 - 1/30, l/7].
    const double l = std::ceil(odd[i].capture * 7.0 - 1e-9);
    EXPECT_LE(odd[i].capture, l / 7.0 + 1e-9);
    EXPECT_GT(odd[i].capture, l / 7.0 - 1.0 / 30.0);
    if (i > 0) {
      EXPECT_NEAR(odd[i].capture - odd[i - 1].capture, 1.0 / 7.0, 1.0 / 30.0 + 1e-9);
    }
  }
}

// The header stamp: the acquisition time by default; with stamp "publish" the delivery time,
// as the authors' segmentation node stamped its meshes, and the frames themselves unchanged.
TEST(RgbdSimClock, TheStampIsTheCaptureTimeOrWithStampPublishTheDeliveryTime) {
  Options o = Noiseless();
  o.latency_s = 0.29;
  const Eigen::VectorXd x = FlatCloth();
  const std::vector<Received> capture = RunClock(o, 0.02, 100, [&](double) { return x; });
  o.stamp_at_publish = true;
  const std::vector<Received> publish = RunClock(o, 0.02, 100, [&](double) { return x; });
  ASSERT_EQ(capture.size(), publish.size());
  ASSERT_GE(capture.size(), 15u);
  for (size_t i = 0; i < capture.size(); ++i) {
    EXPECT_EQ(capture[i].stamp, capture[i].capture);
    EXPECT_EQ(publish[i].stamp, publish[i].delivery);
    EXPECT_NEAR(publish[i].delivery - publish[i].capture, 0.29, 1e-12);
    EXPECT_EQ(publish[i].capture, capture[i].capture);
  }
  nlohmann::json entry = {{"stamp", "publish"}};
  EXPECT_TRUE(ParseOptions(entry).stamp_at_publish);
  entry["stamp"] = "acquisition";
  try {
    ParseOptions(entry);
    ADD_FAILURE() << "stamp \"acquisition\" was taken";
  } catch (const std::exception& e) {
    EXPECT_THAT(e.what(), HasSubstr("stamp"));
    EXPECT_THAT(e.what(), HasSubstr("publish"));
  }
}

TEST(RgbdSimClock, AFrameBetweenControlStepsShowsTheClothAtItsCaptureTime) {
  // The cloth translates along x at 0.5 m/s; frames at 5 ms + m/30 s fall between the 20 ms
  // control steps, so the truth at the step would be up to 10 mm off.
  Options o = Noiseless();
  o.frame_phase_s = 0.005;
  const Eigen::VectorXd x0 = FlatCloth();
  const int n = kGrid.num_nodes();
  const auto at = [&](double t) {
    Eigen::VectorXd x = x0;
    x.segment(0, n).array() += 0.5 * t;
    return x;
  };
  std::vector<Eigen::VectorXd> meshes;
  const std::vector<Received> got = RunClock(o, 0.02, 60, at, &meshes);
  ASSERT_GE(got.size(), 4u);
  for (size_t i = 0; i < got.size(); ++i) {
    const double mean_x = meshes[i].segment(0, n).mean();
    const double truth_x = at(got[i].capture).segment(0, n).mean();
    const double step_x = at(std::ceil(got[i].capture / 0.02 - 1e-9) * 0.02).segment(0, n).mean();
    EXPECT_NEAR(mean_x, truth_x, 0.5e-3) << got[i].capture;
    EXPECT_GT(std::abs(step_x - truth_x), 2e-3) << "the test must discriminate";
  }
}

TEST(RgbdSimClock, FramesRenderedWhileTheLoopRunsOnAreTheFramesRenderedInPlace) {
  // Sense renders in a worker thread; the frames (noise and dropouts from the one seeded
  // generator, in capture order) must be those of Capture called in place at each capture
  // time, bit for bit, whether Poll comes late (latency 0.1 s) or at once (latency 0).
  Options o;  // noise and dropouts on
  o.dropout_probability = 0.01;
  const Eigen::VectorXd x0 = CurvedCloth(0.4);
  const int n = kGrid.num_nodes();
  const auto at = [&](double t) {
    Eigen::VectorXd x = x0;
    x.segment(0, n).array() += 0.2 * t;
    return x;
  };
  for (const double latency : {0.1, 0.0}) {
    o.latency_s = latency;
    RgbdSim background(o, 11), in_place(o, 11);
    int frames = 0;
    for (int k = 1; k <= 40; ++k) {
      const Eigen::VectorXd x = at(0.02 * k);
      background.Sense(kGrid, x.data(), 0.02 * k);
      Frame f;
      while (background.Poll(0.02 * k, f)) {
        const RecoveredMesh m = in_place.Capture(kGrid, Positions(at(f.capture_time_s), n), f.capture_time_s);
        ASSERT_EQ(f.mesh.p_C.cols(), m.p_C.cols());
        for (Eigen::Index i = 0; i < m.p_C.size(); ++i) {
          const double a = f.mesh.p_C.data()[i], b = m.p_C.data()[i];
          EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << latency << " " << f.capture_time_s << " " << i;
        }
        ++frames;
      }
    }
    EXPECT_GE(frames, latency > 0 ? 6 : 7) << latency;
  }
}

// ---------------------------------------------------------------------------------------------
// Calibration in simulation
// ---------------------------------------------------------------------------------------------

TEST(RgbdSimCalibration, TwentyNoisyFramesOfTheHangingClothGiveTheCameraPose) {
  const Eigen::VectorXd truth = FlatCloth();
  const int n = kGrid.num_nodes();
  mesh::CornerPair upper;
  upper.left_W = mesh::NodePosition(truth, n, kGrid.upper_left());
  upper.right_W = mesh::NodePosition(truth, n, kGrid.upper_right());
  const Eigen::Isometry3d X_WE = mesh::TcpFromCorners(upper, 0.09);
  for (bool ortho : {true, false}) {
    Options o;  // noisy by default: sigma = 1.42e-3 z^2
    RgbdSim sim(o, 2024);
    vision::VisionChainOptions co;
    co.calibration.orthonormalise = ortho;
    vision::VisionChain chain(co);
    int frames = 0;
    for (int k = 1; frames < 20; ++k) {
      sim.Sense(kGrid, truth.data(), k * 0.02);
      Frame f;
      while (sim.Poll(k * 0.02, f)) {
        const vision::CalibrationStep step = chain.Calibrate(
            f.mesh.p_C, f.mesh.n_rows, f.mesh.n_cols, CLOTHMPC_FRAME_CAMERA_RAW, X_WE);
        ASSERT_TRUE(step.usable) << step.reason;
        EXPECT_NE(step.outcome, vision::CalibrationOutcome::kRejectedGate);
        ++frames;
      }
    }
    chain.FinishCalibration();
    const Eigen::Matrix4d T = chain.camera_pose();
    const Eigen::Matrix4d T_true = sim.X_WC().matrix();
    const double dp = (T.block<3, 1>(0, 3) - T_true.block<3, 1>(0, 3)).norm();
    const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
    const double dR = (R - T_true.block<3, 3>(0, 0)).cwiseAbs().maxCoeff();
    const double angle =
        Eigen::AngleAxisd(Eigen::Quaterniond(Eigen::Matrix3d(T_true.block<3, 3>(0, 0).transpose() *
                                                             (ortho ? R : vision::Orthonormalised(T).block<3, 3>(0, 0))))
                              .normalized())
            .angle();
    // Then the cloth seen through the calibrated camera: node error in world.
    const vision::VisionSample s = [&] {
      RgbdSim probe(o, 99);
      const RecoveredMesh m = probe.Capture(kGrid, Positions(truth, n), 0.0);
      return chain.Process(m.p_C, m.n_rows, m.n_cols, CLOTHMPC_FRAME_CAMERA_RAW, 10.0, 10.1);
    }();
    ASSERT_TRUE(s.usable);
    const Errors e = Compare(s, truth, kGrid);
    std::printf("calibration (orthonormalise %d): |dp| %.3g mm, max |dR| %.3g, angle %.3g mrad; "
                "nodes through it: mean %.3g mm, max %.3g mm\n",
                ortho, 1e3 * dp, dR, 1e3 * angle, 1e3 * e.mean_m, 1e3 * e.max_m);
    EXPECT_LT(dp, 5e-3);
    EXPECT_LT(angle, 10e-3);
    EXPECT_LT(e.mean_m, 3e-3);
  }
}

// ---------------------------------------------------------------------------------------------
// Options and the plug-in through its C vtable
// ---------------------------------------------------------------------------------------------

TEST(RgbdSimOptions, EveryRayPacketGivesTheSameImage) {
  const Eigen::Matrix3Xd p = Positions(CurvedCloth(0.4), kGrid.num_nodes());
  Options o = Noiseless();
  o.ray_packet = 1;
  RgbdSim ref(o, 1);
  const RecoveredMesh m1 = ref.Capture(kGrid, p, 0.0);
  for (int packet : {4, 8, 16}) {
    o.ray_packet = packet;
    RgbdSim sim(o, 1);
    const RecoveredMesh m = sim.Capture(kGrid, p, 0.0);
    EXPECT_EQ(sim.image().label, ref.image().label) << packet;
    EXPECT_EQ((m.p_C - m1.p_C).cwiseAbs().maxCoeff(), 0.0) << packet;
  }
}

struct Plugin {
  const clothmpc_plugin_descriptor* d = nullptr;
  const clothmpc_sensor_vtable* vt = nullptr;
  Plugin() : d(::clothmpc::testing::OpenPlugin(CLOTHMPC_RGBD_SIM_PLUGIN_PATH)) {
    if (d != nullptr) vt = static_cast<const clothmpc_sensor_vtable*>(d->vtable);
  }
};

std::string CreateError(const Plugin& p, const std::string& config) {
  char msg[1024] = {0};
  clothmpc_error err{msg, sizeof(msg)};
  clothmpc_instance* s = p.vt->create(config.c_str(), R"({"seed": 1})", nullptr, &err);
  if (s != nullptr) {
    p.vt->destroy(s);
    return "";
  }
  return msg;
}

TEST(RgbdSimPlugin, ThroughTheCVtable) {
  const Plugin p;
  ASSERT_NE(p.d, nullptr);
  EXPECT_STREQ(p.d->name, "sensor/rgbd_sim");
  EXPECT_EQ(p.d->kind, CLOTHMPC_KIND_SENSOR);
  EXPECT_EQ(p.d->abi_major, CLOTHMPC_ABI_MAJOR);
  EXPECT_EQ(nlohmann::json::parse(p.d->params_schema_json)["properties"].size(), 27u);

  // Bad configs: the key, the value and what is allowed.
  EXPECT_EQ(CreateError(p, R"({"ray_packet": 3})"),
            "sensor/rgbd_sim: /ray_packet = 3; expected one of 1, 4, 8, 16");
  EXPECT_EQ(CreateError(p, R"({"frame_rate_hz": 30, "publish_rate_hz": 40})"),
            "sensor/rgbd_sim: /publish_rate_hz = 40; expected a number in (0, frame_rate_hz = "
            "30]: the node cannot publish more frames than the camera takes");
  EXPECT_THAT(CreateError(p, R"({"depth_sigma": 0.01})"),
              HasSubstr("/depth_sigma is not a known key (did you mean \"depth_sigma_a_m\"?); known: "));
  EXPECT_EQ(CreateError(p, R"({"camera_rotation_rows": [[1, 0, 0], [0, 1, 0], [0, 1, 0]]})"),
            "sensor/rgbd_sim: /camera_rotation_rows = [[1,0,0],[0,1,0],[0,1,0]]; expected 3 rows "
            "of 3 numbers forming a rotation (orthonormal to 1e-6, determinant +1)");
  EXPECT_EQ(CreateError(p, R"({"occluders": [{"t_start_s": 1, "t_end_s": 0.5, "size_m": [1, 1, 1], "center_start_m": [0, 0, 0], "center_end_m": [0, 0, 0]}]})"),
            "sensor/rgbd_sim: /occluders/0/t_end_s = 0.5; expected a number >= 1");
  EXPECT_EQ(CreateError(p, R"({"occluders": [{"t_start_s": 1, "t_end_s": 2, "size_m": [1, 1, 1]}]})"),
            "sensor/rgbd_sim: /occluders/0/center_start_m is required");
  EXPECT_EQ(CreateError(p, R"({"n_rows": 1})"),
            "sensor/rgbd_sim: /n_rows = 1; expected 0 (the cloth's size) or an integer in [2, 200]");

  // A good one: 7 x 7 meshes of a 10 x 10 cloth, every step a frame at once.
  char msg[1024] = {0};
  clothmpc_error err{msg, sizeof(msg)};
  clothmpc_instance* s = p.vt->create(
      R"({"n_rows": 7, "noise": false, "frame_rate_hz": 50, "publish_rate_hz": 50, "latency_s": 0})",
      R"({"seed": 5})", nullptr, &err);
  ASSERT_NE(s, nullptr) << msg;
  clothmpc_sensor_info info{};
  info.struct_size = sizeof(info);
  ASSERT_EQ(p.vt->get_info(s, &info, &err), CLOTHMPC_OK) << msg;
  EXPECT_EQ(info.n_rows, 7);
  EXPECT_EQ(info.n_cols, 7);
  EXPECT_EQ(info.frame, CLOTHMPC_FRAME_CAMERA_RAW);
  const Eigen::VectorXd x = FlatCloth();
  clothmpc_cloth_view view{sizeof(view), kGrid.n_rows, kGrid.n_cols, x.data(), 0.02};
  ASSERT_EQ(p.vt->sense(s, &view, nullptr, &err), CLOTHMPC_OK) << msg;
  std::vector<double> pos(3 * 49, 0.0);
  clothmpc_measurement m{};
  m.struct_size = sizeof(m);
  m.positions = pos.data();
  m.capacity_nodes = 10;  // too small
  int32_t available = 0;
  EXPECT_EQ(p.vt->poll(s, 0.02, &m, &available, &err), CLOTHMPC_ERROR);
  EXPECT_STREQ(msg, "sensor/rgbd_sim: poll: measurement buffer holds 10 nodes, need 49");
  view.t_s = 0.04;
  ASSERT_EQ(p.vt->sense(s, &view, nullptr, &err), CLOTHMPC_OK) << msg;
  m.capacity_nodes = 49;
  ASSERT_EQ(p.vt->poll(s, 0.04, &m, &available, &err), CLOTHMPC_OK) << msg;
  ASSERT_EQ(available, 1);
  EXPECT_EQ(m.frame, CLOTHMPC_FRAME_CAMERA_RAW);
  EXPECT_EQ(m.has_velocity, 0);
  EXPECT_EQ(m.n_rows, 7);
  EXPECT_NEAR(m.capture_time_s, 0.04, 1e-12);
  vision::VisionChain chain;  // the default T_RC is the sensor's default pose
  const vision::VisionSample vs = chain.Process(m);
  ASSERT_TRUE(vs.usable) << vs.reason;
  const Eigen::VectorXd truth7 = mesh::ToGrid(x, kGrid, {7, 7});
  EXPECT_LT(Compare(vs, truth7, {7, 7}).max_m, 2e-3);
  p.vt->destroy(s);
}

}  // namespace
}  // namespace clothmpc::rgbd_sim
