// The one reader of the experiment config document (experiment_spec.h). Every value is taken
// from the validated document as the schema filled it: no default and no range is written here
// (experiment_spec_test.cc fails if one is).
#include "clothmpc/runner/experiment_spec.h"

#include <cmath>

#include "clothmpc/common/error.h"

namespace clothmpc::runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The value at `pointer`, which the schema's defaults fill: its absence is a host bug.
const json& Filled(const json& v, const std::string& pointer) {
  const json::json_pointer p(pointer);
  if (!v.contains(p)) {
    throw RuntimeError("experiment spec: " + pointer + " is missing from the validated config (the schema's default "
                       "fills it; was the document validated?)");
  }
  return v[p];
}

template <class T>
T Get(const json& v, const std::string& pointer) {
  return Filled(v, pointer).get<T>();
}

Eigen::Vector3d Vec3(const json& v, const std::string& pointer) {
  const json& a = Filled(v, pointer);
  return Eigen::Vector3d(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
}

// A weight: a scalar on all six corner axes, or per axis [x, y, z] on both corners.
mpc::Vec6 PerAxis(const json& v) {
  mpc::Vec6 out;
  if (v.is_number()) {
    out.setConstant(v.get<double>());
  } else {
    for (int a = 0; a < 3; ++a) out[2 * a] = out[2 * a + 1] = v[a].get<double>();
  }
  return out;
}

ReferenceSpec ParseReference(const config::Document& doc) {
  const json& v = doc.value;
  ReferenceSpec r;
  r.source = Get<std::string>(v, "/reference/source");
  r.lead_steps = Get<std::string>(v, "/reference/alignment") == "matlab" ? 1 : 0;
  r.extra_hold_s = Get<double>(v, "/reference/extra_hold_s");
  const json::json_pointer at("/reference/trajectory");
  if (!v.contains(at)) return r;  // a replay's config needs none (LoadAndValidate, relaxed)
  const json& t = v[at];
  r.trajectory_as_given = t;
  if (t.is_number_integer()) {
    r.kind = ReferenceSpec::Trajectory::kNumbered;
    r.number = t.get<int>();
  } else {
    r.kind = ReferenceSpec::Trajectory::kFile;
    const fs::path p = t.get<std::string>();
    r.file = p.is_absolute() ? p : (doc.DirOf("/reference/trajectory") / p).lexically_normal();
  }
  return r;
}

WorkspaceSpec ParseWorkspace(const config::Document& doc) {
  const json& ws = Filled(doc.value, "/controller/workspace");
  WorkspaceSpec w;
  w.text = config::ValueText(ws);
  if (ws.is_null()) return w;
  w.enabled = true;
  w.min_m = Vec3(ws, "/min_m");
  w.max_m = Vec3(ws, "/max_m");
  if (!(w.min_m.array() < w.max_m.array()).all()) {
    throw InputError(config::FormatIssue(doc, "/controller/workspace", w.text,
                                         "expected min_m below max_m on every axis"));
  }
  return w;
}

StateBoundsSpec ParseStateBounds(const json& v) {
  StateBoundsSpec b;
  b.enabled = Get<bool>(v, "/controller/state_bounds/enabled");
  b.position_min_m = Vec3(v, "/controller/state_bounds/position_min_m");
  b.position_max_m = Vec3(v, "/controller/state_bounds/position_max_m");
  b.speed_max_m_per_s = Get<double>(v, "/controller/state_bounds/speed_max_m_per_s");
  return b;
}

// The combinations the schema cannot state.
void CheckController(const config::Document& doc, const ControllerSpec& c) {
  if (c.parametrisation != mpc::Parametrisation::kTcpPose) return;
  if (!c.rigid_link) {
    throw InputError(config::FormatIssue(doc, "/controller/parametrisation", "\"tcp_pose\"",
                                         "the TCP-pose variables are the single arm; set "
                                         "/controller/rigid_link to true or use \"corners\""));
  }
  if (c.state_bounds.enabled) {
    throw InputError(config::FormatIssue(doc, "/controller/state_bounds/enabled", "true",
                                         "state bounds need /controller/parametrisation = "
                                         "\"corners\""));
  }
}

ControllerSpec ParseController(const config::Document& doc) {
  const json& v = doc.value;
  ControllerSpec c;
  c.ts_s = Get<double>(v, "/controller/ts_s");
  c.ts_s_stated = doc.origin.count("/controller/ts_s") > 0;
  c.horizon_steps = Get<int>(v, "/controller/horizon_steps");
  c.q = PerAxis(Filled(v, "/controller/q"));
  const json& kappa = Filled(v, "/controller/kappa");
  c.kappa_set = kappa.is_number();
  c.r = c.kappa_set ? mpc::Vec6(c.q * std::pow(10.0, kappa.get<double>())) : PerAxis(Filled(v, "/controller/r"));
  c.penalty = Get<std::string>(v, "/controller/penalty") == "u" ? mpc::Penalty::kU : mpc::Penalty::kDeltaU;
  const std::string adaptive = Get<std::string>(v, "/controller/adaptive_q");
  c.adaptive_q = adaptive == "joint"        ? mpc::AdaptiveQ::kJoint
                 : adaptive == "per_corner" ? mpc::AdaptiveQ::kPerCorner
                                            : mpc::AdaptiveQ::kOff;
  c.max_step_m = Get<double>(v, "/controller/max_step_m");
  c.workspace = ParseWorkspace(doc);
  c.parametrisation = Get<std::string>(v, "/controller/parametrisation") == "tcp_pose" ? mpc::Parametrisation::kTcpPose
                                                                                      : mpc::Parametrisation::kCorners;
  c.rigid_link = Get<bool>(v, "/controller/rigid_link");
  c.link_tolerance_m2 = Get<double>(v, "/controller/link_tolerance_m2");
  c.state_bounds = ParseStateBounds(v);
  c.warm_start = Get<std::string>(v, "/controller/warm_start") == "reference" ? mpc::WarmStart::kReference
                                                                             : mpc::WarmStart::kShifted;
  c.timeout_s = Get<double>(v, "/controller/timeout_s");
  c.time_align_sequences = Get<bool>(v, "/controller/time_align_sequences");
  c.solve_time_s = Get<double>(v, "/controller/solve_time_s");
  c.tcp_offset_m = Get<double>(v, "/controller/tcp_offset_m");
  CheckController(doc, c);
  return c;
}

VisionSpec ParseVision(const config::Document& doc) {
  const json& v = doc.value;
  VisionSpec s;
  const json& pose = Filled(v, "/vision/camera_pose");
  s.camera_pose_as_given = pose;
  if (pose.is_object()) {
    s.camera_pose = VisionSpec::CameraPose::kGiven;
    for (int i = 0; i < 3; ++i) {
      s.T_WC_given(i, 3) = pose["position_m"][i].get<double>();
      for (int j = 0; j < 3; ++j) s.T_WC_given(i, j) = pose["rotation_rows"][i][j].get<double>();
    }
  } else if (pose == "default") {
    s.camera_pose = VisionSpec::CameraPose::kDefault;
  } else if (pose == "calibrate") {
    s.camera_pose = VisionSpec::CameraPose::kCalibrate;
  } else {
    throw InputError(config::FormatIssue(doc, "/vision/camera_pose", config::ValueText(pose),
                                         "\"calibrate\", \"default\" or {\"position_m\": [x, y, z], "
                                         "\"rotation_rows\": [[..], [..], [..]]}"));
  }
  s.calibration_duration_s = Get<double>(v, "/vision/calibration/duration_s");
  s.calibration_gate = Get<double>(v, "/vision/calibration/gate");
  s.calibration_orthonormalise = Get<bool>(v, "/vision/calibration/orthonormalise");
  s.offset_along_cloth_z = Get<std::string>(v, "/vision/calibration/offset_axis") == "cloth_z";
  return s;
}

DisturbancesSpec ParseDisturbances(const json& v) {
  DisturbancesSpec d;
  d.camera_block = Filled(v, "/disturbances/camera_block");
  d.push = Filled(v, "/disturbances/push");
  d.wind.velocity_m_per_s = Vec3(v, "/disturbances/wind/velocity_m_per_s");
  d.wind.t_start_s = Get<double>(v, "/disturbances/wind/t_start_s");
  d.wind.t_end_s = Get<double>(v, "/disturbances/wind/t_end_s");
  d.wind.drag_coefficient = Get<double>(v, "/disturbances/wind/drag_coefficient");
  d.wind.air_density_kg_per_m3 = Get<double>(v, "/disturbances/wind/air_density_kg_per_m3");
  d.observer_offset_m = Vec3(v, "/disturbances/observer_offset_m");
  return d;
}

OutputSpec ParseOutput(const json& v) {
  OutputSpec o;
  o.dir = Get<std::string>(v, "/output/dir");
  const std::string progress = Get<std::string>(v, "/output/progress");
  o.progress = progress == "on" ? OutputSpec::Progress::kOn
               : progress == "off" ? OutputSpec::Progress::kOff
                                   : OutputSpec::Progress::kAuto;
  o.rosbag = Get<bool>(v, "/output/rosbag");
  o.mesh_every_steps = Get<int>(v, "/output/mesh_every_steps");
  return o;
}

ComponentsSpec ParseComponents(const json& v) {
  ComponentsSpec c;
  auto entry = [&](const char* key) { return v.contains(key) ? v[key] : json(); };
  c.com = entry("com");
  c.som = entry("som");
  c.bsom = entry("bsom");
  c.solver = entry("solver");
  c.observer = entry("observer");
  c.robot = entry("robot");
  c.sensor = entry("sensor");
  return c;
}

}  // namespace

const json& ComponentsSpec::At(const std::string& pointer) const {
  if (pointer == "/com") return com;
  if (pointer == "/som") return som;
  if (pointer == "/bsom") return bsom;
  if (pointer == "/solver") return solver;
  if (pointer == "/observer") return observer;
  if (pointer == "/robot") return robot;
  if (pointer == "/sensor") return sensor;
  throw InputError(pointer + ": expected a component entry (/com, /som, /bsom, /solver, /observer, /robot, /sensor)");
}

ExperimentSpec ParseExperimentSpec(const config::Document& doc) {
  const json& v = doc.value;
  ExperimentSpec s;
  s.config_path = doc.path;
  s.description = Get<std::string>(v, "/description");
  s.seed = Get<uint64_t>(v, "/seed");
  s.wall_clock = Get<std::string>(v, "/clock") == "wall";
  s.reference = ParseReference(doc);
  s.controller = ParseController(doc);
  if (s.wall_clock && s.controller.solve_time_s > 0) {
    // The wall clock's solves take the time they take; a modelled one would be a second clock.
    throw InputError(config::FormatIssue(doc, "/controller/solve_time_s", config::ValueText(v["controller"]["solve_time_s"]),
                                         "a modelled solve time is for /clock \"deterministic\" (the wall clock "
                                         "measures its solves); set it to 0 or the clock to \"deterministic\""));
  }
  s.vision = ParseVision(doc);
  s.disturbances = ParseDisturbances(v);
  s.output = ParseOutput(v);
  s.components = ParseComponents(v);
  return s;
}

}  // namespace clothmpc::runner
