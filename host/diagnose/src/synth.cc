#include "clothmpc/diagnose/synth.h"

#include <unistd.h>

#include <cmath>
#include <random>

#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/runner/closed_loop.h"
#include "clothmpc/runner/plant.h"
#include "clothmpc/vision/vision.h"

namespace clothmpc::diagnose {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The camera's true pose (sensor/rgbd_sim's camera_position_m and camera_rotation_rows, world
// frame; the plug-in's defaults are the authors' T_RC, vision::DefaultT_WC).
Eigen::Matrix4d TrueCameraPose(const json& sensor) {
  Eigen::Matrix4d T = vision::DefaultT_WC();
  if (sensor.contains("camera_position_m")) {
    for (int a = 0; a < 3; ++a) T(a, 3) = sensor["camera_position_m"][a].get<double>();
  }
  if (sensor.contains("camera_rotation_rows")) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) T(r, c) = sensor["camera_rotation_rows"][r][c].get<double>();
    }
  }
  return T;
}


// The arm's actual path: the command through the SOM's robot-side effects (actuation delay).
std::vector<std::unique_ptr<loader::EffectComponent>> RobotSideEffects(const runner::Experiment& ex,
                                                                      const json& som_entry, const mesh::Grid& g,
                                                                      double ts, const Eigen::VectorXd& x0) {
  std::vector<std::unique_ptr<loader::EffectComponent>> robot_side;
  if (!som_entry.contains("effects")) return robot_side;
  json ctx = ex.context;
  ctx["n_rows"] = g.n_rows, ctx["n_cols"] = g.n_cols, ctx["ts_s"] = ts, ctx["cloth_mass_kg"] = 0.0,
  ctx["model"] = ex.som->name();
  for (const json& e : som_entry["effects"]) {
    if (e.value("plugin", "") != "effect/actuation_delay") continue;
    robot_side.push_back(loader::Create<loader::EffectComponent>(ex.cfg.registry, CLOTHMPC_KIND_EFFECT, e, ctx));
    clothmpc_cloth_view view{};
    view.struct_size = sizeof(view);
    view.n_rows = g.n_rows, view.n_cols = g.n_cols, view.state = x0.data(), view.t_s = 0;
    robot_side.back()->Reset(view);
  }
  return robot_side;
}

// Takes every measurement the sensor has delivered by t; the newest becomes the step's frame
// (world positions, through the vision chain for a camera). False when there is none.
bool TakeFrame(loader::SensorComponent& sensor, vision::VisionChain& chain, double t, std::vector<double>& pos,
               std::vector<double>& vel, std::vector<Eigen::VectorXd>& frames, recording::Recording& rec,
               SynthSummary& s) {
  bool got = false;
  while (true) {
    clothmpc_measurement m{};
    m.struct_size = sizeof(m);
    m.positions = pos.data();
    m.velocities = vel.data();
    m.capacity_nodes = static_cast<uint32_t>(pos.size() / 3);
    if (!sensor.Poll(t, m)) break;
    const int nm = static_cast<int>(m.n_rows * m.n_cols);
    Eigen::VectorXd p(3 * nm);
    if (m.frame == CLOTHMPC_FRAME_WORLD) {
      for (int i = 0; i < 3 * nm; ++i) p[i] = pos[static_cast<size_t>(i)];
      rec.grid = {static_cast<int>(m.n_rows), static_cast<int>(m.n_cols)};
    } else {
      const vision::VisionSample vs = chain.Process(m);
      if (!vs.usable) {
        ++s.vision_unusable;
        if (frames.empty()) throw RuntimeError("synth: the first vision sample is unusable (" + vs.reason + "); check /sensor");
        p = frames.back();
      } else {
        p = vs.state.head(3 * vs.grid.num_nodes());
        rec.grid = vs.grid;
      }
    }
    if (got) frames.back() = p;  // the newest of several
    else frames.push_back(p);
    got = true;
  }
  return got;
}

// The frame times: one per step, or a camera's own clock (jittered intervals, lost frames).
std::vector<double> FrameTimes(const SynthOptions& o, size_t steps, double ts, std::mt19937_64& rng, SynthSummary& s) {
  std::vector<double> times;
  if (o.frame_interval_max_s > 0) {
    std::uniform_real_distribution<double> interval(o.frame_interval_min_s, o.frame_interval_max_s), drop(0.0, 1.0);
    const double end = static_cast<double>(steps - 1) * ts;
    times.push_back(0.0);
    for (double t = interval(rng); t <= end + 1e-12; t += interval(rng)) {
      if (drop(rng) < o.drop_fraction) {
        ++s.dropped;
        continue;
      }
      times.push_back(t);
    }
  } else {
    for (size_t k = 0; k < steps; ++k) times.push_back(static_cast<double>(k) * ts);
  }
  return times;
}

// The recording's positions at `times`: the cloth interpolated between the two steps around each
// camera frame, plus the white node noise.
void FillPositions(const SynthOptions& o, const std::vector<Eigen::VectorXd>& frames, const std::vector<double>& times,
                   double ts, std::mt19937_64& rng, recording::Recording& rec) {
  std::normal_distribution<double> noise(0.0, 1.0);
  rec.positions.resize(3 * rec.grid.num_nodes(), static_cast<Eigen::Index>(times.size()));
  for (size_t j = 0; j < times.size(); ++j) {
    Eigen::VectorXd p = frames[std::min(j, frames.size() - 1)];
    if (o.frame_interval_max_s > 0) {
      const double u = times[j] / ts;
      const size_t k = std::min(frames.size() - 1, static_cast<size_t>(std::floor(u)));
      const double w = k + 1 < frames.size() ? u - static_cast<double>(k) : 0.0;
      p = (1 - w) * frames[k] + w * frames[std::min(k + 1, frames.size() - 1)];
    }
    if (o.node_noise_m > 0) {
      for (Eigen::Index i = 0; i < p.size(); ++i) p[i] += o.node_noise_m * noise(rng);
    }
    rec.positions.col(static_cast<Eigen::Index>(j)) = p;
    rec.t_s.push_back(o.frame_interval_max_s > 0 ? times[j] : static_cast<double>(j) * ts);
  }
}

// Atomic as a folder: written beside, renamed into place.
void WriteRecordingAtomically(const fs::path& out, const recording::Recording& rec) {
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  const fs::path tmp = parent / ("." + out.filename().string() + ".synth-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  recording::Write(tmp, rec);
  if (fs::exists(out, ec)) fs::remove_all(out, ec);
  fs::rename(tmp, out, ec);
  if (ec) throw RuntimeError(out.string() + ": cannot move the recording into place: " + ec.message());
}

}  // namespace

SynthSummary Synthesize(runner::ValidatedConfig cfg, const SynthOptions& o, const fs::path& out) {
  const double ts = runner::ParseExperimentSpec(cfg.doc).controller.ts_s;
  // Building a config, not reading one: a camera is set to one frame per step, published at
  // once, before the experiment is built (and parsed) from the document.
  json& sensor = cfg.doc.value["sensor"];
  const bool camera = sensor.value("plugin", "") == "sensor/rgbd_sim";
  if (camera) {
    // One camera frame per step, published at once: the recording's frames are the steps.
    if (1.0 / ts > 1000) throw InputError(config::FormatIssue(cfg.doc, "/controller/ts_s", std::to_string(ts), "sensor/rgbd_sim takes at most 1000 frames/s; expected ts_s >= 0.001 s"));
    sensor["frame_rate_hz"] = 1.0 / ts;
    sensor["publish_rate_hz"] = 1.0 / ts;
    sensor["frame_phase_s"] = 0.0;
    sensor["publish_phase_s"] = 0.0;
    sensor["latency_s"] = 0.0;
  }
  const Eigen::Matrix4d T_WC = TrueCameraPose(sensor);
  std::unique_ptr<runner::Experiment> ex = runner::Build(std::move(cfg));
  const json& som_entry = ex->spec.components.som;
  SynthSummary s;
  s.ts_s = ts;
  s.som = ex->som->name();
  s.sensor = ex->sensor->name();
  const mesh::Grid g{ex->som->n_rows(), ex->som->n_cols()};
  const int n = g.num_nodes();
  const mesh::CornerPair lower0 = mesh::Deinterleave(ex->trajectory.rows[0]);
  const Eigen::VectorXd x0 = mesh::InitialStateFromLowerCorners(g, lower0.left_W, lower0.right_W);
  ex->som->Reset(x0);
  const Eigen::Vector3d up_l = mesh::NodePosition(x0, n, g.upper_left()) - lower0.left_W;
  const Eigen::Vector3d up_r = mesh::NodePosition(x0, n, g.upper_right()) - lower0.right_W;
  const int rows = ex->trajectory.size();
  const int steps = o.duration_s > 0 ? static_cast<int>(std::lround(o.duration_s / ts)) : rows - 1;
  auto command = [&](int k) {
    mesh::CornerPair c = mesh::Deinterleave(ex->trajectory.rows[static_cast<size_t>(std::min(k, rows - 1))]);
    c.left_W += up_l;
    c.right_W += up_r;
    return c;
  };
  std::vector<std::unique_ptr<loader::EffectComponent>> robot_side;
  if (o.with_tcp) robot_side = RobotSideEffects(*ex, som_entry, g, ts, x0);
  vision::VisionChainOptions vo;
  vo.T_WC = T_WC;
  vision::VisionChain chain(vo);
  std::mt19937_64 rng(o.seed * 7919ull + 17ull);
  std::vector<double> pos(static_cast<size_t>(3 * 200 * 200)), vel(pos.size());
  recording::Recording rec;
  recording::Track grasp, tcp;
  grasp.values.resize(steps + 1, 6);
  tcp.values.resize(steps + 1, 7);
  std::vector<Eigen::VectorXd> frames;
  Eigen::VectorXd x = x0;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * ts;
    const mesh::CornerPair cmd = command(k);
    if (k > 0) {
      ex->som->Step(runner::ToSdkGrasp(cmd), ts);
      x = ex->som->State();
    }
    mesh::CornerPair arm = cmd;
    for (auto& e : robot_side) {
      if (k == 0) break;
      const clothmpc_grasp a = e->TransformGrasp(runner::ToSdkGrasp(arm), t);
      arm.left_W = Eigen::Vector3d(a.left_W[0], a.left_W[1], a.left_W[2]);
      arm.right_W = Eigen::Vector3d(a.right_W[0], a.right_W[1], a.right_W[2]);
    }
    grasp.t_s.push_back(t);
    grasp.values.row(k) << cmd.left_W.transpose(), cmd.right_W.transpose();
    const Eigen::Isometry3d X_WT = mesh::TcpFromCorners(arm, o.tcp_offset_m);
    const Eigen::Quaterniond q(X_WT.linear());
    tcp.t_s.push_back(t);
    tcp.values.row(k) << X_WT.translation().transpose(), q.x(), q.y(), q.z(), q.w();
    clothmpc_pose pose = runner::ToSdkPose(X_WT);
    clothmpc_cloth_view view{};
    view.struct_size = sizeof(view);
    view.n_rows = g.n_rows, view.n_cols = g.n_cols, view.state = x.data(), view.t_s = t;
    ex->sensor->Sense(view, &pose);
    const bool got = TakeFrame(*ex->sensor, chain, t, pos, vel, frames, rec, s);
    if (!got) {
      throw RuntimeError("synth: " + s.sensor + " delivered nothing at t = " + std::to_string(t) +
                         " s; it must deliver one sample per step (sensor/ideal without period, or sensor/rgbd_sim)");
    }
  }
  const std::vector<double> times = FrameTimes(o, frames.size(), ts, rng, s);
  FillPositions(o, frames, times, ts, rng, rec);
  rec.grasp = grasp;
  if (o.with_tcp) rec.tcp = tcp;
  rec.meta = {{"source", "clothmpc synth"}, {"seed", o.seed}};
  s.frames = rec.num_frames();
  s.grid = rec.grid;
  WriteRecordingAtomically(out, rec);
  return s;
}

}  // namespace clothmpc::diagnose
