// `clothmpc replay CONFIG --recording DIR`: a model on a recording, at the MPC's horizon and open
// loop from frame 0 (docs/recordings.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/common/error.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/horizon.h"
#include "clothmpc/runner/replay.h"
#include "clothmpc/sdk/abi.h"
#include "commands.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The replay's options, read and checked from the command line.
struct Args {
  std::vector<std::string> positional;
  std::string recording;
  std::string model = "/som";
  std::string drive = "auto";
  double horizon_s = -1;         // --horizon-s (< 0: the config's Hp Ts)
  double horizon_every_s = 0.1;  // --horizon-every-s: a window per camera frame, not per step
  std::string velocity = "backward";
  std::string horizon_start = "state";
  bool no_horizon = false;
  std::vector<std::string> sets;
  std::string out;
};

Args ReadArgs(const ParsedArgs& p) {
  Args a;
  a.positional = p.positional();
  a.recording = p.Get("--recording");
  a.model = p.Get("--model", a.model);
  a.drive = p.Get("--drive", a.drive);
  a.velocity = p.Get("--velocity", a.velocity);
  a.horizon_start = p.Get("--horizon-start", a.horizon_start);
  a.no_horizon = p.Has("--no-horizon");
  a.sets = p.All("--set");
  a.out = p.Get("--out");
  for (const std::string s : {"--horizon-s", "--horizon-every-s"}) {
    if (!p.Has(s)) continue;
    const std::string v = p.Get(s);
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    const bool every = s == "--horizon-every-s";
    if (*end != '\0' || !std::isfinite(x) || (every ? !(x >= 0) : !(x > 0)) || x > 60) {
      throw InputError(s + " " + v + (every ? ": expected a spacing in [0, 60] s" : ": expected a horizon in (0, 60] s"));
    }
    (every ? a.horizon_every_s : a.horizon_s) = x;
  }
  return a;
}

// Provenance: the recording as it was (grid, timing, the import's processing), what the
// replay did to it, and the parameters the model ran with and where its entry came from.
void AddProvenance(json& about, const recording::Recording& rec, const runner::ReplayResult& r, const loader::ModelComponent& m,
                   const runner::ValidatedConfig& cfg, const runner::ExperimentSpec& spec, const std::string& model_pointer) {
  const bool nested = (rec.grid.n_rows - 1) % std::max(1, r.grid.n_rows - 1) == 0 &&
                      (rec.grid.n_cols - 1) % std::max(1, r.grid.n_cols - 1) == 0;
  json recording_info = {{"n_rows", rec.grid.n_rows}, {"n_cols", rec.grid.n_cols}, {"frames", rec.num_frames()},
                         {"uniform_step_s", rec.UniformStep() > 0 ? json(rec.UniformStep()) : json(nullptr)},
                         {"processing", rec.meta.value("processing", json::array())}};
  if (rec.grid.n_rows != r.grid.n_rows || rec.grid.n_cols != r.grid.n_cols) {
    recording_info["brought_to_model_grid"] = nested ? "nested sub-mesh (every node is a recorded node)"
                                                     : "bilinear resampling over (row, col)";
  }
  about["recording_as_read"] = recording_info;
  json parameters = json::object();
  const std::vector<std::string> names = m.ParamNames();
  const Eigen::VectorXd values = m.Params();
  for (size_t i = 0; i < names.size(); ++i) parameters[names[i]] = values[static_cast<Eigen::Index>(i)];
  about["parameters"] = parameters;
  // The record of where the model came from (written into replay.json, not read): the resolved
  // entry and the provenance of its keys, as the document holds them.
  about["model_entry"] = spec.components.At(model_pointer);
  about["model_entry_from"] = cfg.doc.OriginOf(model_pointer);
  // The keys the config (or --set) gave; every other one is the plug-in's default, and a
  // parameter given by neither comes from the plug-in's own source (the linear COM's LUT row
  // for its n and Ts, the data pack's model/ThetaMdl_LUT.csv unless lut_file says otherwise).
  json given = json::array();
  for (const auto& [pointer, file] : cfg.doc.origin) {
    const std::string prefix = model_pointer + "/";
    if (pointer.rfind(prefix, 0) == 0 && pointer.find('/', prefix.size()) == std::string::npos) {
      given.push_back(pointer.substr(prefix.size()));
    }
  }
  about["model_entry_keys_given"] = given;
}

int Replay(const Args& a) {
  if (a.positional.size() != 1) throw InputError("clothmpc replay takes exactly one CONFIG; see --help");
  const fs::path config = a.positional[0];
  if (a.recording.empty()) throw InputError("clothmpc replay needs --recording DIR; see --help");
  const recording::Recording rec = recording::Read(a.recording);
  runner::ReplayOptions options;
  options.drive = runner::ParseDrive(a.drive);
  try {
    runner::ResolveDrive(rec, options.drive);
  } catch (const InputError& e) {
    throw InputError(a.recording + ": ", e);
  }
  runner::ValidatedConfig cfg = runner::LoadAndValidate(config, a.sets, false);
  // A config that states /controller/ts_s (a fitted model is discrete at its own step): the
  // model steps at it and is compared at each frame's time. Otherwise uniform frames give the
  // step (one model step per frame, the authors'), and camera frame times the default Ts.
  const runner::ExperimentSpec spec = runner::ParseExperimentSpec(cfg.doc);
  const double config_ts = spec.controller.ts_s;
  const double dt = spec.controller.ts_s_stated || !(rec.UniformStep() > 0) ? config_ts : rec.UniformStep();
  if (a.model != "/som" && a.model != "/com" && a.model != "/bsom") {
    throw InputError("--model " + a.model + ": expected /som, /com or /bsom (the config's model entries)");
  }
  std::unique_ptr<loader::ModelComponent> model = runner::CreateModel(cfg, spec, a.model, dt);
  // The horizon first: it is how the MPC uses the model (every Ts, Hp Ts ahead of the estimate).
  const bool horizon = !a.no_horizon;
  runner::HorizonOptions hopt;
  hopt.replay = options;
  hopt.velocity = runner::ParseVelocityEstimate(a.velocity);
  hopt.every_s = a.horizon_every_s;
  hopt.start = runner::ParseHorizonStart(a.horizon_start);
  // W_V of the config's observer (a B-SOM's vision_weight), else the B-SOM plug-in's default:
  // the one place the paper's value is written.
  const json& observer = spec.components.observer;
  if (observer.is_object() && observer.contains("vision_weight")) {
    hopt.vision_weight = observer["vision_weight"].get<double>();
  } else if (const loader::Plugin* bsom = cfg.registry.Find(CLOTHMPC_KIND_OBSERVER, "observer/bsom");
             bsom != nullptr && bsom->schema.contains("properties") && bsom->schema["properties"].contains("vision_weight")) {
    hopt.vision_weight = bsom->schema["properties"]["vision_weight"].value("default", hopt.vision_weight);
  }
  hopt.horizon_s = a.horizon_s > 0 ? a.horizon_s : spec.controller.horizon_steps * spec.controller.ts_s;
  std::optional<runner::HorizonResult> hr;
  if (horizon) {
    try {
      hr = runner::HorizonReplay(*model, rec, hopt);
    } catch (const InputError& e) {
      throw InputError(a.recording + ": ", e);
    }
  }
  const runner::ReplayResult r = runner::Replay(*model, rec, options);
  const fs::path out = a.out.empty() ? fs::path("runs") / ("replay_" + fs::path(a.recording).filename().string()) : fs::path(a.out);
  json about = {{"config", config.string()}, {"model", model->name()}, {"recording", a.recording},
                {"ts_s", dt}, {"n_rows", r.grid.n_rows}, {"n_cols", r.grid.n_cols},
                {"drive", runner::DriveName(r.drive)}, {"model_steps", r.model_steps},
                {"frames_uniform_at_model_step", r.per_frame}};
  AddProvenance(about, rec, r, *model, cfg, spec, a.model);
  if (hr) {
    about["horizon"] = runner::HorizonJson(*hr);
    runner::WriteHorizonCsv(out, *hr);  // the folder exists after this; replay.json comes last
  }
  runner::WriteReplay(out, r, about);
  std::printf("%s on %s (%dx%d, %d frames, Ts %.0f ms)\n", model->name().c_str(), a.recording.c_str(), r.grid.n_rows,
              r.grid.n_cols, static_cast<int>(r.t_s.size()), dt * 1e3);
  if (hr) {
    std::printf("  at the horizon %.2f s (%zu starts, velocity %s): lower corners %.2f cm; rigid %.2f cm (skill %+.2f), "
                "constant velocity %.2f cm (skill %+.2f), rigid turning with the grasp %.2f cm (skill %+.2f)%s\n",
                hr->horizon_s, hr->starts.size(), runner::VelocityEstimateName(hr->velocity), hr->model.at_horizon_m * 100,
                hr->rigid.at_horizon_m * 100, hr->skill_vs_rigid(), hr->constant_velocity.at_horizon_m * 100,
                hr->skill_vs_constant_velocity(), hr->turning.at_horizon_m * 100, hr->skill_vs_turning(),
                hr->skill_vs_rigid() <= 0 ? " (the model does NOT beat the rigid baseline)"
                : hr->skill_vs_turning() <= 0 ? " (the model does NOT beat the turning rigid baseline)" : "");
  }
  std::printf("  open loop from frame 0: reward %.4f cm^2, lower-corner RMSE %.2f cm\n", r.reward, r.lower_corner_rmse_m * 100);
  std::printf("  no-model baseline (lower corners rigid with the grasp): %.2f cm; skill %+.2f%s\n",
              r.rigid_lower_corner_rmse_m * 100, r.skill_vs_rigid,
              r.skill_vs_rigid > 0 ? "" : " (the model does NOT beat the baseline)");
  std::printf("  rigid, turning with the grasp: %.2f cm; skill %+.2f%s\n", r.turning_lower_corner_rmse_m * 100,
              r.skill_vs_turning, r.skill_vs_turning > 0 ? "" : " (the model does NOT beat it)");
  std::printf("  wrote %s/{replay.json, replay.csv, node_error.csv%s}\n", out.string().c_str(), hr ? ", horizon.csv" : "");
  return 0;
}

}  // namespace

const CommandSpec& ReplaySpec() {
  static const CommandSpec spec = {
      "replay",
      "a model on a recording: at the MPC's horizon, then open loop",
      {{"CONFIG --recording DIR",
        {"--model", "--drive", "--horizon-s", "--horizon-every-s", "--velocity", "--horizon-start", "--no-horizon", "--set",
         "--out"},
        true}},
      "First the prediction at the MPC's horizon, as the controller uses the model: from every\n"
      "frame (at least --horizon-every-s S apart; default 0.1 s, the camera's rate; 0 = every\n"
      "frame), the state estimated from\n"
      "the recording (that frame's positions; velocities by --velocity backward (default), central\n"
      "or zero differences), rolled H ahead (default the config's Hp Ts) driven as below, the\n"
      "lower corners scored at each frame of the window; beside it three no-model predictors on\n"
      "the same frames, rigid (the lower corners keep their offset to the upper ones), constant\n"
      "velocity, and rigid turning with the grasp (the offset kept in the grasp's local frame),\n"
      "and the skill 1 - model/baseline (horizon.csv: one row per start).\n"
      "--horizon-start: state (default: set_state, the rest shape stays that of the first\n"
      "reset), reset (the start frame also becomes the rest shape) or offset (the model's own\n"
      "open-loop trajectory moved by the lower-corner offset measured at the start: an output\n"
      "disturbance held over the window, as offset-free MPC does), observer (the B-SOM's\n"
      "estimate: the model runs along the recording with every frame blended in at the config's\n"
      "/observer/vision_weight W_V, x <- (1 - W_V) x + W_V x_frame, and each window starts from it)\n"
      "or deviation (the model in deviation from its own rest shape: b = the first frame minus the\n"
      "model's shape settled under the first grasp; each window starts from the frame minus b and\n"
      "the prediction adds b back, turned with the grasp's local frame).\n"
      "\n"
      "Then the open-loop replay:\n"
      "Drives the model of the config entry --model (default /som) open loop from frame 0 at rest\n"
      "(the authors' sim_ol_theta_realcloth), at the recording's step, with --drive: mesh (the\n"
      "recorded upper corners, the authors'), command (grasp.csv, the commanded path), tcp\n"
      "(tcp.csv through the rigid piece), auto (default: command when grasp.csv exists, else\n"
      "mesh). Writes replay.json (the authors' row-weighted reward, lower-corner and whole-mesh\n"
      "RMSE, per-node RMSE, the drive), replay.csv (lower corners per frame) and\n"
      "node_error.csv (every node's error per frame) into DIR (default\n"
      "runs/replay_<recording name>).\n",
      {{"--recording", "DIR", "the recording (canonical folder)"},
       {"--model", "/som", "the config entry of the model (default /som)"},
       {"--drive", "D", "auto (default), mesh, command or tcp"},
       {"--horizon-s", "H", "the horizon [s] (default: the config's Hp Ts)"},
       {"--horizon-every-s", "S", "the spacing of the horizon's start frames [s] (default 0.1; 0 = every frame)"},
       {"--velocity", "V", "backward (default), central or zero: the start velocity from the frames"},
       {"--horizon-start", "M", "state (default), reset, offset, observer or deviation"},
       {"--no-horizon", "", "only the open-loop replay"},
       kSetFlag,
       {"--out", "DIR", "the output folder (default runs/replay_<recording name>)"}},
      ""};
  return spec;
}

int ReplayCommand(const ParsedArgs& args) { return Replay(ReadArgs(args)); }

}  // namespace clothmpc::app
