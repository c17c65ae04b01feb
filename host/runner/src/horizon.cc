#include "clothmpc/runner/horizon.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/mesh/frames.h"

namespace clothmpc::runner {

VelocityEstimate ParseVelocityEstimate(const std::string& name) {
  if (name == "backward") return VelocityEstimate::kBackward;
  if (name == "central") return VelocityEstimate::kCentral;
  if (name == "zero") return VelocityEstimate::kZero;
  throw InputError("--velocity " + name + ": expected backward, central or zero");
}

const char* VelocityEstimateName(VelocityEstimate v) {
  switch (v) {
    case VelocityEstimate::kBackward: return "backward";
    case VelocityEstimate::kCentral: return "central";
    case VelocityEstimate::kZero: return "zero";
  }
  return "?";
}

HorizonStartMode ParseHorizonStart(const std::string& name) {
  if (name == "state") return HorizonStartMode::kState;
  if (name == "reset") return HorizonStartMode::kReset;
  if (name == "offset") return HorizonStartMode::kOffset;
  if (name == "observer") return HorizonStartMode::kObserver;
  if (name == "deviation") return HorizonStartMode::kDeviation;
  throw InputError("--horizon-start " + name + ": expected state, reset, offset, observer or deviation");
}

const char* HorizonStartName(HorizonStartMode m) {
  switch (m) {
    case HorizonStartMode::kState: return "state";
    case HorizonStartMode::kReset: return "reset";
    case HorizonStartMode::kOffset: return "offset";
    case HorizonStartMode::kObserver: return "observer";
    case HorizonStartMode::kDeviation: return "deviation";
  }
  return "?";
}

double HorizonResult::skill_vs_rigid() const {
  return rigid.at_horizon_m > 0 ? 1 - model.at_horizon_m / rigid.at_horizon_m : 0;
}

double HorizonResult::skill_vs_constant_velocity() const {
  return constant_velocity.at_horizon_m > 0 ? 1 - model.at_horizon_m / constant_velocity.at_horizon_m : 0;
}

double HorizonResult::skill_vs_turning() const {
  return turning.at_horizon_m > 0 ? 1 - model.at_horizon_m / turning.at_horizon_m : 0;
}

namespace {

// Sums of squared corner errors and their counts, at and over the horizon.
struct Sums {
  double at = 0, over = 0;
  long n_at = 0, n_over = 0;
  HorizonScore Score() const {
    return {n_at > 0 ? std::sqrt(at / static_cast<double>(n_at)) : 0.0,
            n_over > 0 ? std::sqrt(over / static_cast<double>(n_over)) : 0.0};
  }
  void Add(const Sums& o) {
    at += o.at;
    over += o.over;
    n_at += o.n_at;
    n_over += o.n_over;
  }
};

Eigen::Vector3d Node(const Eigen::MatrixXd& positions, int n, int k, Eigen::Index t) {
  return {positions(k, t), positions(n + k, t), positions(2 * n + k, t)};
}

Eigen::Vector3d NodeOf(const Eigen::VectorXd& p, int n, int k) { return {p[k], p[n + k], p[2 * n + k]}; }

// R applied to every node of a 3n vector of node displacements (x block, y block, z block).
Eigen::VectorXd Turned(const Eigen::VectorXd& b, int n, const Eigen::Matrix3d& R) {
  Eigen::VectorXd out(3 * n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d v = R * NodeOf(b, n, k);
    out[k] = v.x(), out[n + k] = v.y(), out[2 * n + k] = v.z();
  }
  return out;
}

// The grasp's local frame (the MPC's, mesh::LocalFrame) of driving corners (xL, yL, zL, xR, yR, zR).
Eigen::Matrix3d GraspFrame(const Eigen::VectorXd& corners) {
  return mesh::LocalFrame({corners.head<3>(), corners.segment<3>(3)});
}

// One step of h with the grasped corners ending at `corners` (xL, yL, zL, xR, yR, zR).
void StepTo(loader::ModelComponent& model, const Eigen::VectorXd& corners, double h) {
  clothmpc_grasp g{};
  g.struct_size = sizeof(g);
  for (int a = 0; a < 3; ++a) {
    g.left_W[a] = corners[a];
    g.right_W[a] = corners[3 + a];
  }
  model.Step(g, h);
}

// kDeviation: the shape the model holds under a fixed grasp, from `x0`: stepped with the grasp
// held until it is still (no node moves more than kStillM in a step nor faster than kStillM per
// second: a discrete model's first step from rest may move nothing). A model that is not still
// after kSettleMaxS of model time (a mode with little damping keeps ringing) gives its mean shape
// over the last kMeanS, which for a linear model converges on its equilibrium; settle_s says so.
constexpr double kStillM = 1e-7, kSettleMaxS = 30.0, kMeanS = 10.0;
Eigen::VectorXd SettledShape(loader::ModelComponent& model, const Eigen::VectorXd& x0, const Eigen::VectorXd& corners,
                             double h, int n, double* settle_s) {
  model.Reset(x0);
  Eigen::VectorXd last = model.State().head(3 * n);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(3 * n);
  long mean_steps = 0;
  const long steps = static_cast<long>(std::ceil(kSettleMaxS / h - 1e-9));
  const long mean_from = steps - static_cast<long>(std::ceil(kMeanS / h - 1e-9));
  for (long k = 1; k <= steps; ++k) {
    StepTo(model, corners, h);
    const Eigen::VectorXd state = model.State();
    if (!state.allFinite()) {
      throw InputError(model.name() + " diverged while settling under the first grasp (--horizon-start deviation)");
    }
    const double moved = (state.head(3 * n) - last).lpNorm<Eigen::Infinity>();
    last = state.head(3 * n);
    if (moved <= kStillM && state.tail(3 * n).lpNorm<Eigen::Infinity>() <= kStillM) {
      *settle_s = static_cast<double>(k) * h;
      return last;
    }
    if (k > mean_from) {
      mean += last;
      ++mean_steps;
    }
  }
  *settle_s = static_cast<double>(steps) * h;
  return mean / static_cast<double>(std::max(1L, mean_steps));
}

// The state measured at frame i: its positions, velocities by the chosen differences.
Eigen::VectorXd MeasuredState(const recording::Recording& rec, int n, int i, VelocityEstimate velocity) {
  const int T = rec.num_frames();
  Eigen::VectorXd x(6 * n);
  x.head(3 * n) = rec.positions.col(i);
  const bool at_first = i == 0, at_last = i + 1 >= T;
  switch (velocity) {
    case VelocityEstimate::kBackward:
      if (at_first) {
        x.tail(3 * n).setZero();
      } else {
        x.tail(3 * n) = (rec.positions.col(i) - rec.positions.col(i - 1)) / (rec.t_s[i] - rec.t_s[i - 1]);
      }
      break;
    case VelocityEstimate::kCentral: {
      const int a = at_first ? 0 : i - 1, b = at_last ? i : i + 1;
      x.tail(3 * n) = (rec.positions.col(b) - rec.positions.col(a)) / (rec.t_s[b] - rec.t_s[a]);
      break;
    }
    case VelocityEstimate::kZero: x.tail(3 * n).setZero(); break;
  }
  return x;
}

// What every window of one horizon replay shares.
struct HorizonContext {
  const recording::Recording& rec;  // on the model's grid
  const HorizonOptions& options;
  mesh::Grid grid;
  Drive drive;
  Eigen::MatrixXd U;  // the driving corners at the frames
  int n = 0, T = 0;
  double h = 0, H = 0;
};

// kObserver: the estimate at every frame. The model steps on its own grid t_0 + k Ts, driven
// as in the replay; a frame is blended in at the first step at or after its time.
std::vector<Eigen::VectorXd> ObserverEstimates(loader::ModelComponent& model, const HorizonContext& c, HorizonResult& out) {
  const HorizonOptions& options = c.options;
  const recording::Recording& rec = c.rec;
  if (!model.SetsState()) throw InputError(model.name() + " has no set_state; --horizon-start observer needs it");
  if (!(options.vision_weight > 0 && options.vision_weight <= 1)) {
    throw InputError("vision weight " + std::to_string(options.vision_weight) + ": expected W_V in (0, 1]");
  }
  out.vision_weight = options.vision_weight;
  std::vector<Eigen::VectorXd> estimate;
  const double W = options.vision_weight, t0 = rec.t_s.front();
  Eigen::VectorXd x = (1 - W) * model.State() + W * MeasuredState(rec, c.n, 0, options.velocity);
  model.SetState(x);
  estimate.push_back(x);
  long k = 0;
  for (int i = 1; i < c.T; ++i) {
    std::vector<double> times;
    while (t0 + static_cast<double>(k) * c.h + 1e-9 < rec.t_s[i]) times.push_back(t0 + static_cast<double>(++k) * c.h);
    if (!times.empty()) {
      const Eigen::MatrixXd d = DrivingCornersAt(rec, c.drive, times, options.replay.tcp_offset_m);
      for (Eigen::Index col = 0; col < d.cols(); ++col) {
        StepTo(model, d.col(col), c.h);
        ++out.model_steps;
      }
    }
    x = (1 - W) * model.State() + W * MeasuredState(rec, c.n, i, options.velocity);
    model.SetState(x);
    estimate.push_back(x);
  }
  return estimate;
}

// Start frames: every frame whose window ends inside the recording, at least every_s apart;
// a backward difference needs the frame before, a central one the frame after.
std::vector<int> StartFrames(const HorizonContext& c) {
  const recording::Recording& rec = c.rec;
  std::vector<int> starts;
  double next = -std::numeric_limits<double>::infinity();
  const int first = c.options.velocity == VelocityEstimate::kBackward ? 1 : 0;
  for (int i = first; i + 1 < c.T; ++i) {
    if (rec.t_s[i] + c.H > rec.t_s.back() + 1e-9) break;
    if (rec.t_s[i] < next - 1e-12) continue;
    starts.push_back(i);
    next = rec.t_s[i] + c.options.every_s;
  }
  if (starts.empty()) throw InputError("no start frame leaves a whole horizon inside the recording");
  return starts;
}

// The model's lower corners over one window (S: its positions at the window's steps, or, for
// kOffset, its open-loop trajectory moved by the offset at the start) and the three baselines',
// each scored at every frame of the window and at its last. Returns the last frame scored, -1
// when the window holds none (a gap longer than H).
int ScoreWindow(const HorizonContext& c, int i, const Eigen::MatrixXd& S, const Eigen::MatrixXd& open_loop, HorizonStartMode start,
                Sums& m, Sums& r, Sums& cv_sums, Sums& turning_sums) {
  const recording::Recording& rec = c.rec;
  const int n = c.n;
  const int ll = c.grid.lower_left(), lr = c.grid.lower_right();
  const long K = S.cols() - 1;
  const double ti = rec.t_s[i];
  const Eigen::VectorXd x = MeasuredState(rec, n, i, c.options.velocity);
  int last = -1;
  std::vector<std::array<double, 4>> last_errors;  // model, rigid, cv, turning at the window's last frame
  for (int j = i + 1; j < c.T && rec.t_s[j] <= ti + c.H + 1e-9; ++j) {
    const double s = (rec.t_s[j] - ti) / c.h;
    const long k = std::clamp(static_cast<long>(std::ceil(s - 1e-9)), 1L, K);
    const double w = std::clamp(s - static_cast<double>(k - 1), 0.0, 1.0);
    const Eigen::VectorXd pm = start == HorizonStartMode::kOffset ? Eigen::VectorXd(open_loop.col(j))
                                                                   : Eigen::VectorXd((1 - w) * S.col(k - 1) + w * S.col(k));
    last_errors.clear();
    const Eigen::Matrix3d turn = GraspTurn(c.U.col(i), c.U.col(j));  // the turning baseline's, both corners
    for (const auto& [lower, side] : {std::pair<int, int>{ll, 0}, {lr, 3}}) {
      const Eigen::Vector3d real = Node(rec.positions, n, lower, j);
      const Eigen::Vector3d Li = Node(rec.positions, n, lower, i);
      // kOffset: the model's displacement since the start, from the measured start.
      const Eigen::Vector3d offset =
          start == HorizonStartMode::kOffset ? Eigen::Vector3d(Li - Node(open_loop, n, lower, i)) : Eigen::Vector3d::Zero();
      const Eigen::Vector3d rigid = c.U.col(j).segment<3>(side) + (Li - c.U.col(i).segment<3>(side));
      const Eigen::Vector3d cv = Li + NodeOf(x.tail(3 * n), n, lower) * (rec.t_s[j] - ti);
      const Eigen::Vector3d turning = c.U.col(j).segment<3>(side) + turn * (Li - c.U.col(i).segment<3>(side));
      const double em = (NodeOf(pm, n, lower) + offset - real).squaredNorm();
      const double er = (rigid - real).squaredNorm(), ec = (cv - real).squaredNorm();
      const double et = (turning - real).squaredNorm();
      m.over += em;
      r.over += er;
      cv_sums.over += ec;
      turning_sums.over += et;
      m.n_over += 1;
      r.n_over += 1;
      cv_sums.n_over += 1;
      turning_sums.n_over += 1;
      last_errors.push_back({em, er, ec, et});
    }
    last = j;
  }
  if (last < 0) return last;
  for (const auto& e : last_errors) {
    m.at += e[0];
    r.at += e[1];
    cv_sums.at += e[2];
    turning_sums.at += e[3];
    m.n_at += 1;
    r.n_at += 1;
    cv_sums.n_at += 1;
    turning_sums.n_at += 1;
  }
  return last;
}

}  // namespace

HorizonResult HorizonReplay(loader::ModelComponent& model, const recording::Recording& rec_in,
                            const HorizonOptions& options) {
  if (!(options.horizon_s > 0) || !std::isfinite(options.horizon_s)) {
    throw InputError("--horizon-s " + std::to_string(options.horizon_s) + ": expected a horizon > 0 s");
  }
  if (!(options.every_s >= 0) || !std::isfinite(options.every_s)) {
    throw InputError("--horizon-every-s " + std::to_string(options.every_s) + ": expected a spacing >= 0 s");
  }
  HorizonResult out;
  out.horizon_s = options.horizon_s;
  out.velocity = options.velocity;
  const mesh::Grid grid{model.n_rows(), model.n_cols()};
  const recording::Recording rec = recording::ToGrid(rec_in, grid);
  const Drive drive = ResolveDrive(rec, options.replay.drive);
  HorizonContext c{rec, options, grid, drive, DrivingCornersAt(rec, drive, rec.t_s, options.replay.tcp_offset_m)};
  c.n = grid.num_nodes(), c.T = rec.num_frames();
  const int n = c.n, T = c.T;
  const Eigen::MatrixXd& U = c.U;
  const double h = model.info().ts_s > 0 ? model.info().ts_s : rec.UniformStep();
  if (!(h > 0)) throw InputError("the model has no step of its own and the recording is not uniform in time");
  out.model_ts_s = h;
  const double H = options.horizon_s;
  c.h = h, c.H = H;
  if (T < 2 || rec.t_s.back() - rec.t_s.front() < H) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "the recording spans %.3f s; a horizon of %.3f s needs a longer one",
                  T > 0 ? rec.t_s.back() - rec.t_s.front() : 0.0, H);
    throw InputError(buf);
  }

  // The first reset gives the model its rest shape, as Replay does (frame 0 at rest, or flat).
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6 * n);
  x0.head(3 * n) = rec.positions.col(0);
  if (options.replay.start == Start::kFlat) {
    const Eigen::Vector3d ul = U.col(0).head<3>(), ur = U.col(0).tail<3>(), d = ur - ul;
    const double w = d.norm();
    x0 = mesh::FlatMesh(grid, w, w, 0.5 * (ul + ur) - Eigen::Vector3d(0, 0, w / 2), std::atan2(d.y(), d.x()));
  }
  out.start = options.start;
  if (out.start == HorizonStartMode::kState && !model.SetsState()) out.start = HorizonStartMode::kReset;
  // kDeviation: b, what the first frame has that the model's own shape under the first grasp
  // has not, in the grasp's first local frame; every window adds it back turned with the grasp.
  const bool deviation = out.start == HorizonStartMode::kDeviation;
  Eigen::VectorXd bias;
  if (deviation) {
    if (!model.SetsState()) throw InputError(model.name() + " has no set_state; --horizon-start deviation needs it");
    const Eigen::VectorXd settled = SettledShape(model, x0, U.col(0), h, n, &out.settle_s);
    out.model_steps += static_cast<int>(std::lround(out.settle_s / h));
    bias = Turned(rec.positions.col(0) - settled, n, GraspFrame(U.col(0)).transpose());
    out.deviation_rms_m = std::sqrt(bias.squaredNorm() / n);
  }
  // b in world at driving corners `corners`.
  auto bias_at = [&](const Eigen::VectorXd& corners) { return Turned(bias, n, GraspFrame(corners)); };
  // kOffset: the model's own trajectory along the whole recording, once.
  Eigen::MatrixXd open_loop;
  if (out.start == HorizonStartMode::kOffset) {
    const ReplayResult replay = Replay(model, rec, options.replay);
    open_loop = replay.model;
    out.model_steps += replay.model_steps;
  }
  model.Reset(x0);
  const std::vector<Eigen::VectorXd> estimate =
      out.start == HorizonStartMode::kObserver ? ObserverEstimates(model, c, out) : std::vector<Eigen::VectorXd>();
  const std::vector<int> starts = StartFrames(c);

  // Each window: the model from the start frame's state, K steps driven as in the replay.
  const long K = static_cast<long>(std::ceil(H / h - 1e-9));
  Sums pooled_model, pooled_rigid, pooled_cv, pooled_turning;
  Eigen::MatrixXd S(3 * n, K + 1);
  std::vector<double> step_times(static_cast<size_t>(K));
  for (int i : starts) {
    const double ti = rec.t_s[i];
    Eigen::VectorXd x = MeasuredState(rec, n, i, options.velocity);
    if (deviation) x.head(3 * n) -= bias_at(U.col(i));
    if (out.start == HorizonStartMode::kState || deviation) {
      model.SetState(x);
    } else if (out.start == HorizonStartMode::kReset) {
      model.Reset(x);
    } else if (out.start == HorizonStartMode::kObserver) {
      model.SetState(estimate[static_cast<size_t>(i)]);
    }
    if (out.start != HorizonStartMode::kOffset) S.col(0) = model.State().head(3 * n);
    if (deviation) S.col(0) += bias_at(U.col(i));
    for (long k = 0; k < K; ++k) step_times[static_cast<size_t>(k)] = ti + static_cast<double>(k + 1) * h;
    const Eigen::MatrixXd drive_k = out.start == HorizonStartMode::kOffset
                                        ? Eigen::MatrixXd()
                                        : DrivingCornersAt(rec, drive, step_times, options.replay.tcp_offset_m);
    for (long k = 0; k < K && out.start != HorizonStartMode::kOffset; ++k) {
      StepTo(model, drive_k.col(k), h);
      ++out.model_steps;
      S.col(k + 1) = model.State().head(3 * n);
      if (deviation) S.col(k + 1) += bias_at(drive_k.col(k));
    }
    Sums m, r, cv, turning;
    const int last = ScoreWindow(c, i, S, open_loop, out.start, m, r, cv, turning);
    if (last < 0) continue;  // no frame inside this window (a gap longer than H)
    out.starts.push_back({ti, rec.t_s[last] - ti, m.Score(), r.Score(), cv.Score(), turning.Score()});
    pooled_model.Add(m);
    pooled_rigid.Add(r);
    pooled_cv.Add(cv);
    pooled_turning.Add(turning);
  }
  out.model = pooled_model.Score();
  out.rigid = pooled_rigid.Score();
  out.constant_velocity = pooled_cv.Score();
  out.turning = pooled_turning.Score();
  return out;
}

namespace {

// replay.json's "start_state": what each window started from.
const char* StartDescription(HorizonStartMode m) {
  switch (m) {
    case HorizonStartMode::kState:
      return "set_state: each start frame's positions and velocities, the rest shape of the first reset";
    case HorizonStartMode::kReset:
      return "reset at every start: each start frame's positions and velocities are also the rest shape";
    case HorizonStartMode::kOffset:
      return "offset: the model's open-loop trajectory, its lower corners moved by the offset measured at the start";
    case HorizonStartMode::kObserver:
      return "observer: the B-SOM's estimate, every frame blended in with the vision weight";
    case HorizonStartMode::kDeviation:
      return "deviation: each start frame minus b, the first frame's difference to the model's shape settled under "
             "the first grasp, b added back to the prediction, turned with the grasp";
  }
  return "?";
}

}  // namespace

nlohmann::json HorizonJson(const HorizonResult& r) {
  auto score = [](const HorizonScore& s) {
    return nlohmann::json{{"at_horizon_m", s.at_horizon_m}, {"over_horizon_m", s.over_horizon_m}};
  };
  const double skill_over =
      r.rigid.over_horizon_m > 0 ? 1 - r.model.over_horizon_m / r.rigid.over_horizon_m : 0;
  double lead = 0;
  for (const HorizonStart& s : r.starts) lead += s.lead_s;
  return {{"horizon_s", r.horizon_s},
          {"starts", r.starts.size()},
          {"mean_lead_s", r.starts.empty() ? 0.0 : lead / static_cast<double>(r.starts.size())},
          {"velocity", VelocityEstimateName(r.velocity)},
          {"start", HorizonStartName(r.start)},
          {"start_state", StartDescription(r.start)},
          {"vision_weight", r.vision_weight},
          {"deviation_rms_m", r.deviation_rms_m},
          {"settle_s", r.settle_s},
          {"model_ts_s", r.model_ts_s},
          {"model", score(r.model)},
          {"rigid", score(r.rigid)},
          {"constant_velocity", score(r.constant_velocity)},
          {"turning_rigid", score(r.turning)},
          {"skill_vs_rigid", r.skill_vs_rigid()},
          {"skill_over_horizon_vs_rigid", skill_over},
          {"skill_vs_constant_velocity", r.skill_vs_constant_velocity()},
          {"skill_vs_turning_rigid", r.skill_vs_turning()},
          {"model_beats_rigid", r.skill_vs_rigid() > 0},
          {"model_beats_constant_velocity", r.skill_vs_constant_velocity() > 0},
          {"model_beats_turning_rigid", r.skill_vs_turning() > 0}};
}

void WriteHorizonCsv(const std::filesystem::path& dir, const HorizonResult& r) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw RuntimeError(dir.string() + ": cannot create folder: " + ec.message());
  std::ostringstream csv;
  // The turning baseline's two columns come last: readers of the earlier columns keep their places.
  csv << "t_start_s,lead_s,model_at_m,rigid_at_m,constant_velocity_at_m,model_over_m,rigid_over_m,constant_velocity_over_m,"
         "turning_rigid_at_m,turning_rigid_over_m\n";
  char buf[320];
  for (const HorizonStart& s : r.starts) {
    std::snprintf(buf, sizeof(buf), "%.6f,%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", s.t_s, s.lead_s,
                  s.model.at_horizon_m, s.rigid.at_horizon_m, s.constant_velocity.at_horizon_m, s.model.over_horizon_m,
                  s.rigid.over_horizon_m, s.constant_velocity.over_horizon_m, s.turning.at_horizon_m,
                  s.turning.over_horizon_m);
    csv << buf;
  }
  WriteFileAtomically(dir / "horizon.csv", csv.str());
}

}  // namespace clothmpc::runner
