// Prediction at the MPC's horizon: the way the controller uses its model (the OOP of the paper's Sec. III-B: x_{k|k} = x_k, then Hp steps of the model).
// The MPC never replays a whole recording from frame 0; every Ts it predicts Hp Ts ahead from
// the current estimate x_0 with its planned inputs. HorizonReplay scores a model the same way on
// a recording: from each start frame it sets the state estimated from the recording (positions
// of that frame, velocities by differences of frames), rolls the model H ahead driven by the
// recorded upper corners, and scores the lower corners at each frame of the window (t_i, t_i+H]
// against what the camera saw. Three no-model predictors are scored on the same frames:
//   rigid:             L(t) = U(t) + (L(t_i) - U(t_i)): the lower corners keep their offset to
//                      the driving upper corners ("the cloth moves with the grasp");
//   constant velocity: L(t) = L(t_i) + v_L(t_i) (t - t_i), with the model's start velocity;
//   turning rigid:     L(t) = U(t) + R(t) R(t_i)ᵀ (L(t_i) - U(t_i)), R the grasp's local frame
//                      (mesh::LocalFrame): the offset turns with the grasp, as a cloth model's does.
// The model starts each window from set_state (ABI 1.4), so its rest shape stays the one its
// first reset gave it; a model without set_state is reset at every start (its rest shape is then
// each start frame, which replay.json says).
#ifndef CLOTHMPC_RUNNER_HORIZON_H_
#define CLOTHMPC_RUNNER_HORIZON_H_

#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/runner/replay.h"

namespace clothmpc::runner {

/// How the start velocity of every node is estimated from the recording.
enum class VelocityEstimate {
  kBackward,  ///< (p_i - p_{i-1}) / (t_i - t_{i-1}): what an estimator has online (default)
  kCentral,   ///< (p_{i+1} - p_{i-1}) / (t_{i+1} - t_{i-1}): offline, uses one future frame
  kZero       ///< at rest (the authors' open-loop start, at every frame)
};

/// "backward", "central", "zero". @throws InputError naming the allowed values.
VelocityEstimate ParseVelocityEstimate(const std::string& name);
const char* VelocityEstimateName(VelocityEstimate v);

/// What the model starts each window from.
enum class HorizonStartMode {
  kState,   ///< set_state to the start frame's positions and velocities (default)
  kReset,   ///< reset to them: the start frame also becomes the rest shape
  kOffset,  ///< the model's own open-loop state along the recording, its lower corners moved by
            ///< the offset measured at the start (an output disturbance held over the window, as
            ///< offset-free MPC does): scores the predicted displacement, like the rigid one
  kObserver,  ///< the B-SOM's estimate (paper Sec. III-C): the model runs along the recording and
              ///< every frame is blended in, x <- (1 - W_V) x + W_V x_frame; each window starts
              ///< from the estimate at its frame. A frame is never the model's state outright, so a
              ///< shape the model cannot hold (the vision grid is not the cloth's material) is not
              ///< forced
  kDeviation  ///< the model in deviation from its own rest shape: b = (first frame) - (the
              ///< model's shape settled under the first grasp), the static shape the model gets
              ///< wrong; each window starts from the frame minus b and predicts the model plus b,
              ///< b turned with the grasp's local frame (offset-free MPC's constant disturbance on
              ///< the state). A cloth at rest under any grasp pose is then predicted exactly,
              ///< whatever shape the model holds
};

/// "state", "reset", "offset", "observer", "deviation". @throws InputError naming the allowed
/// values.
HorizonStartMode ParseHorizonStart(const std::string& name);
const char* HorizonStartName(HorizonStartMode m);

struct HorizonOptions {
  double horizon_s = 0.5;  ///< H > 0; the MPC's Hp Ts
  double every_s = 0;      ///< spacing of the start frames; 0 = every frame
  VelocityEstimate velocity = VelocityEstimate::kBackward;
  HorizonStartMode start = HorizonStartMode::kState;
  /// W_V of kObserver, in (0, 1]; no default here: the caller gives the B-SOM's (the config's
  /// observer entry, else the observer/bsom plug-in's declared default).
  double vision_weight = std::numeric_limits<double>::quiet_NaN();
  ReplayOptions replay;    ///< the drive, the first reset's start shape, the rigid piece
};

/// Root mean square of the two lower corners' 3D errors [m], at the horizon (the last frame of
/// each window) and over the horizon (every frame of every window).
struct HorizonScore {
  double at_horizon_m = 0;
  double over_horizon_m = 0;
};

struct HorizonStart {
  double t_s = 0;             ///< the start frame's time
  double lead_s = 0;          ///< time from the start to the window's last frame
  HorizonScore model, rigid, constant_velocity;  ///< of this window alone
  HorizonScore turning;  ///< the rigid baseline turned with the grasp (TurningRigidAt)
};

struct HorizonResult {
  double horizon_s = 0;
  VelocityEstimate velocity = VelocityEstimate::kBackward;
  HorizonStartMode start = HorizonStartMode::kState;  ///< as run (kState falls back to kReset)
  double vision_weight = 0;  ///< W_V of kObserver
  /// kDeviation: RMS over the nodes of b [m] and how long the model took to settle [s].
  double deviation_rms_m = 0, settle_s = 0;
  double model_ts_s = 0;
  int model_steps = 0;
  HorizonScore model, rigid, constant_velocity;  ///< pooled over every start
  /// The rigid baseline turned with the grasp: each lower corner keeps its offset to its upper
  /// corner in the grasp's local frame (mesh::LocalFrame), so a cloth that turns with the robot's
  /// wrist costs it nothing. A sceptic's second zero-parameter predictor: a cloth model turns
  /// with its grasp too, and must beat this to show it predicts anything but the turn.
  HorizonScore turning;
  std::vector<HorizonStart> starts;
  /// 1 - model / baseline at the horizon (> 0: the model predicts better than it).
  double skill_vs_rigid() const;
  double skill_vs_constant_velocity() const;
  double skill_vs_turning() const;
};

/// Scores `model` on `rec` at the horizon (see the top of this file). The recording is brought
/// to the model's grid as Replay does. @throws InputError when the recording is shorter than
/// one horizon plus a frame, or options are out of range.
HorizonResult HorizonReplay(loader::ModelComponent& model, const recording::Recording& rec,
                            const HorizonOptions& options);

/// The "horizon" object of replay.json: pooled scores, the baselines, skills, the settings.
nlohmann::json HorizonJson(const HorizonResult& r);

/// Writes horizon.csv (one row per start: t, lead, the model and the three baselines at and over
/// the horizon) atomically into `dir`.
void WriteHorizonCsv(const std::filesystem::path& dir, const HorizonResult& r);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_HORIZON_H_
