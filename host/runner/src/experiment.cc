#include "clothmpc/runner/experiment.h"

#include <cmath>
#include <cstring>
#include <functional>
#include <tuple>

#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/config/schema.h"
#include "clothmpc/mesh/frames.h"
#include "clothmpc/mesh/mesh.h"
#include "clothmpc/runner/effect_model.h"

namespace clothmpc::runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::vector<std::string> IssueLines(const std::vector<config::Issue>& issues) {
  std::vector<std::string> lines;
  for (const config::Issue& i : issues) lines.push_back(i.message);
  return lines;
}

// Where each entry handed on from /disturbances landed and where it came from, so that a
// value its component refuses is also named as the user wrote it.
using HandedOn = std::vector<std::pair<std::string, std::string>>;  // {target pointer, source pointer}

// Appends /disturbances/<what> (a list) to /<slot>/<key> when the component's schema has
// that key; otherwise one line saying which component would model it.
void InjectDisturbance(ValidatedConfig& out, const std::string& what, const std::string& slot,
                       int kind, const std::string& key, const std::string& needs, HandedOn& handed_on) {
  json& v = out.doc.value;
  if (!v.contains("disturbances") || !v["disturbances"].is_object()) return;
  const json& list = v["disturbances"].value(what, json::array());
  if (!list.is_array() || list.empty()) return;  // the schema reports a non-list
  const std::string from = "/disturbances/" + what;
  std::string plugin = "(none)";
  const loader::Plugin* p = nullptr;
  if (v.contains(slot) && v[slot].is_object() && v[slot].value("plugin", json()).is_string()) {
    plugin = v[slot]["plugin"].get<std::string>();
    p = out.registry.Find(kind, plugin);
  } else if (!v.contains(slot)) {
    plugin = slot == "sensor" ? "sensor/ideal" : "robot/ideal";  // the host's defaults
    p = out.registry.Find(kind, plugin);
  }
  if (p == nullptr) return;  // an unknown plug-in: the validator says so
  if (!p->schema.contains("properties") || !p->schema["properties"].contains(key)) {
    throw InputError(config::FormatIssue(out.doc, from, config::ValueText(list),
                                         "needs " + needs + "; /" + slot + "/plugin is \"" +
                                             plugin + "\", which takes no \"" + key + "\""));
  }
  json& target = v[slot][key];
  if (target.is_null()) target = json::array();
  if (!target.is_array()) return;  // the plug-in's schema reports it
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string at = "/" + slot + "/" + key + "/" + std::to_string(target.size());
    out.doc.origin[at] = out.doc.OriginOf(from + "/" + std::to_string(i));
    handed_on.push_back({at, from + "/" + std::to_string(i)});
    target.push_back(list[i]);
  }
}

// /disturbances/wind is the effect/wind plug-in on the SOM (one wind law for the plant, the
// simulator node and the discrepancy workflow): appended to /som/effects with its window, before
// validation so that the effect's schema checks it. A wind object of the wrong shape is left to
// the experiment's schema, which names it.
// The /disturbances/wind object of `v` when it blows: a velocity of three numbers, not all zero
// (null otherwise, also for a malformed one, which the schema reports).
const json* BlowingWind(const json& v) {
  if (!v.contains("disturbances") || !v["disturbances"].is_object()) return nullptr;
  const json& d = v["disturbances"];
  if (!d.contains("wind") || !d["wind"].is_object() || !d["wind"].contains("velocity_m_per_s")) return nullptr;
  const json& w = d["wind"]["velocity_m_per_s"];
  if (!w.is_array() || w.size() != 3) return nullptr;
  bool blows = false;
  for (const json& c : w) {
    if (!c.is_number()) return nullptr;
    blows = blows || c.get<double>() != 0.0;
  }
  return blows ? &d["wind"] : nullptr;
}

void InjectWind(ValidatedConfig& out, HandedOn& handed_on) {
  json& v = out.doc.value;
  const json* blowing = BlowingWind(v);
  if (blowing == nullptr || !v.contains("som") || !v["som"].is_object()) return;
  const json& wind = *blowing;
  const json& w = wind["velocity_m_per_s"];
  json& effects = v["som"]["effects"];
  if (effects.is_null()) effects = json::array();
  if (!effects.is_array()) return;  // the schema reports it
  const std::string from = "/disturbances/wind", at = "/som/effects/" + std::to_string(effects.size());
  json entry = {{"plugin", "effect/wind"}};
  const char* axes[] = {"velocity_x_m_per_s", "velocity_y_m_per_s", "velocity_z_m_per_s"};
  for (int a = 0; a < 3; ++a) {
    entry[axes[a]] = w[a];
    out.doc.origin[at + "/" + axes[a]] = out.doc.OriginOf(from + "/velocity_m_per_s");
  }
  for (const char* key : {"drag_coefficient", "air_density_kg_per_m3", "t_start_s", "t_end_s"}) {
    if (!wind.contains(key)) continue;
    entry[key] = wind[key];
    out.doc.origin[at + "/" + key] = out.doc.OriginOf(from + "/" + key);
  }
  out.doc.origin[at] = out.doc.OriginOf(from);
  handed_on.push_back({at, from});
  effects.push_back(std::move(entry));
}

}  // namespace

void StripInjectedDisturbances(json& v) {
  if (!v.contains("disturbances") || !v["disturbances"].is_object()) return;
  const json& d = v["disturbances"];
  for (const auto& [what, slot, key] : {std::tuple<const char*, const char*, const char*>{"camera_block", "sensor", "occluders"},
                                        {"push", "robot", "pushes"}}) {
    const json list = d.value(what, json::array());
    if (!list.is_array() || list.empty() || !v.contains(slot) || !v[slot].contains(key)) continue;
    json& target = v[slot][key];
    if (!target.is_array() || target.size() < list.size()) continue;
    target.erase(target.end() - static_cast<std::ptrdiff_t>(list.size()), target.end());
  }
  // The wind: the last effect of /som/effects when it blows (InjectWind appends it).
  if (BlowingWind(v) == nullptr || !v.contains("som") || !v["som"].contains("effects")) return;
  json& effects = v["som"]["effects"];
  if (!effects.is_array() || effects.empty() || effects.back().value("plugin", "") != "effect/wind") return;
  effects.erase(effects.end() - 1);
  if (effects.empty()) v["som"].erase("effects");
}

std::vector<fs::path> PluginFolders(const config::Document& doc) {
  std::vector<fs::path> folders;
  if (!doc.value.contains("plugin_path") || !doc.value["plugin_path"].is_array()) return folders;
  const json& pp = doc.value["plugin_path"];
  std::vector<std::string> issues;
  for (size_t i = 0; i < pp.size(); ++i) {
    if (!pp[i].is_string()) continue;  // the schema reports it
    const std::string pointer = "/plugin_path/" + std::to_string(i);
    const fs::path p = pp[i].get<std::string>();
    const fs::path folder = p.is_absolute() ? p : doc.DirOf(pointer) / p;
    std::error_code ec;
    const fs::file_status st = fs::status(folder, ec);
    if (st.type() == fs::file_type::directory) {
      folders.push_back(folder);
      continue;
    }
    const std::string what = st.type() == fs::file_type::not_found
                                 ? "no such folder (" + folder.lexically_normal().string() + ")"
                                 : "is a file, not a folder (" + folder.lexically_normal().string() + ")";
    issues.push_back(config::FormatIssue(doc, pointer, config::ValueText(pp[i]),
                                         what + "; expected a folder of plug-ins (libclothmpc_*.so)"));
  }
  if (!issues.empty()) throw InputError(issues);
  return folders;
}

ValidatedConfig LoadAndValidate(const fs::path& config_path, const std::vector<std::string>& sets,
                                bool require_closed_loop_keys) {
  std::vector<config::Override> overrides;
  for (const std::string& s : sets) overrides.push_back({s, "--set"});
  return LoadAndValidateOverrides(config_path, overrides, require_closed_loop_keys);
}

ValidatedConfig LoadAndValidateOverrides(const fs::path& config_path, const std::vector<config::Override>& overrides,
                                         bool require_closed_loop_keys) {
  ValidatedConfig out;
  out.doc = config::Load(config_path);
  for (const config::Override& o : overrides) config::ApplySet(out.doc, o.assignment, o.origin);
  // The plug-in path first, so that the plug-ins it names can be validated.
  out.registry.Scan(loader::SearchPath(PluginFolders(out.doc)));
  // /bsom is the observer's backup model: an observer whose schema takes a "model" entry gets
  // /bsom there unless it names its own.
  json& v = out.doc.value;
  if (v.contains("bsom") && v.contains("observer") && v["observer"].is_object() &&
      !v["observer"].contains("model") && v["observer"].value("plugin", json()).is_string()) {
    const loader::Plugin* obs = out.registry.Find(CLOTHMPC_KIND_OBSERVER, v["observer"]["plugin"].get<std::string>());
    if (obs != nullptr && obs->schema.contains("properties") && obs->schema["properties"].contains("model")) {
      v["observer"]["model"] = v["bsom"];
      out.doc.origin["/observer/model"] = out.doc.OriginOf("/bsom");
    }
  }
  // /disturbances that a component models are handed to it before validation, so that its
  // own schema checks them: camera blocking -> /sensor/occluders, pushes -> /robot/pushes, the
  // wind -> an effect/wind entry of /som/effects.
  HandedOn handed_on;
  InjectDisturbance(out, "camera_block", "sensor", CLOTHMPC_KIND_SENSOR, "occluders",
                    "a sensor that models occluders (e.g. sensor/rgbd_sim)", handed_on);
  InjectDisturbance(out, "push", "robot", CLOTHMPC_KIND_ROBOT, "pushes",
                    "a robot that models pushes (e.g. robot/wam_sim)", handed_on);
  InjectWind(out, handed_on);
  config::Validator validator([&](const std::string& kind, const std::string& name,
                                  std::string* allowed) -> const json* {
    const loader::Plugin* p = out.registry.Find(loader::KindFromName(kind), name);
    if (p == nullptr) {
      *allowed = out.registry.KnownText(loader::KindFromName(kind));
      return nullptr;
    }
    return &p->schema;
  });
  const json schema = require_closed_loop_keys ? ExperimentSchema() : ExperimentSchemaWithoutRequired();
  std::vector<config::Issue> issues = validator.Validate(out.doc, schema);
  for (config::Issue& i : issues) {
    for (const auto& [at, from] : handed_on) {
      if (i.pointer == at || i.pointer.rfind(at + "/", 0) == 0) i.message += " (handed on from " + from + ")";
    }
  }
  if (!issues.empty()) throw InputError(IssueLines(issues));
  return out;
}

json ExperimentSchemaWithoutRequired() {
  json schema = ExperimentSchema();
  std::function<void(json&)> relax = [&](json& s) {
    if (!s.is_object()) return;
    s.erase("required");
    if (s.contains("properties")) {
      for (auto& [k, sub] : s["properties"].items()) relax(sub);
    }
  };
  relax(schema);
  return schema;
}

std::unique_ptr<loader::HostServices> MakeHostServices(const loader::Registry* registry,
                                                       json context) {
  return std::make_unique<loader::HostServices>(
      registry, std::move(context),
      [registry](const json& entry, const json& nested_context, const clothmpc_host_api* api,
                 const void** vtable, clothmpc_instance** instance) {
        CreateModelInstance(*registry, entry, nested_context, api, vtable, instance);
      });
}

std::unique_ptr<loader::ModelComponent> CreateModel(const ValidatedConfig& cfg, const ExperimentSpec& spec,
                                                    const std::string& pointer, double ts_s) {
  return CreateModel(cfg, pointer, ts_s, spec.components.At(pointer), spec.seed);
}

std::unique_ptr<loader::ModelComponent> CreateModel(const ValidatedConfig& cfg,
                                                    const std::string& pointer, double ts_s) {
  return CreateModel(cfg, ParseExperimentSpec(cfg.doc), pointer, ts_s);
}

std::unique_ptr<loader::ModelComponent> CreateModel(const ValidatedConfig& cfg,
                                                    const std::string& pointer, double ts_s,
                                                    const json& entry, uint64_t seed) {
  const config::Document& doc = cfg.doc;
  if (!entry.is_object() || !entry.contains("plugin")) {
    throw InputError(config::FormatIssue(doc, pointer, "", "required: a model entry {\"plugin\": \"model/<name>\", ...}"));
  }
  const json context = {{"ts_s", ts_s},
                        {"seed", seed},
                        {"data_dir", DataDir().string()},
                        {"config_dir", doc.path.parent_path().string()},
                        {"project_dir", ProjectDir().string()},
                        {"cloth_width_m", 0.0},
                        {"role", "replay"}};
  try {
    return CreateModelComponent(cfg.registry, entry, context);
  } catch (const ModelEntryError& e) {
    throw InputError(config::FormatIssue(doc, pointer + e.pointer(), e.value(), e.what()));
  }
}

namespace {

// /reference: the trajectory, numbered or a file (docs/configuration.md).
reference::Trajectory LoadReference(const config::Document& doc, const ReferenceSpec& ref) {
  reference::Trajectory trajectory;
  try {
    if (ref.kind == ReferenceSpec::Trajectory::kNumbered) {
      trajectory = reference::ResolveNumbered(ref.number, ref.source, ProjectDir(), DataDir());
    } else {
      std::error_code ec;
      if (!fs::exists(ref.file, ec)) throw InputError("no such file (resolved to " + ref.file.string() + ")");
      trajectory = reference::LoadTrajectoryFile(ref.file);
    }
  } catch (const InputError& e) {
    throw InputError(config::FormatIssue(doc, "/reference/trajectory", config::ValueText(ref.trajectory_as_given), e.what()));
  }
  if (trajectory.size() < 2) {
    throw InputError(config::FormatIssue(doc, "/reference/trajectory", config::ValueText(ref.trajectory_as_given),
                                         "the trajectory needs at least 2 rows"));
  }
  return trajectory;
}

// The MPC problem of the paper (Sec. III) from /controller; the link length is the cloth's width.
mpc::ProblemOptions ProblemOptionsOf(const ControllerSpec& c, double cloth_width_m) {
  mpc::ProblemOptions o;
  o.horizon_steps = c.horizon_steps;
  o.penalty = c.penalty;
  o.adaptive_q = c.adaptive_q;
  o.q = c.q;
  o.r = c.r;
  o.max_step_m = c.max_step_m;
  o.link = c.rigid_link ? mpc::Link::kEquality : mpc::Link::kOff;
  o.link_tolerance_m2 = c.link_tolerance_m2;
  o.link_length_m = cloth_width_m;
  o.state_bounds.enabled = c.state_bounds.enabled;
  for (int a = 0; a < 3; ++a) {
    o.state_bounds.position_min_W[a] = c.state_bounds.position_min_m[a];
    o.state_bounds.position_max_W[a] = c.state_bounds.position_max_m[a];
  }
  o.state_bounds.speed_max_m_per_s = c.state_bounds.speed_max_m_per_s;
  return o;
}

// The controller predicts with the COM's matrices: force effects are linearised into them,
// actuation and sensing effects cannot be (effect_linear.cc). Checked at the loop's start
// state, so that a COM they cannot describe is an input error naming the effect.
void CheckComEffects(const Experiment& ex, const std::vector<EffectSummary>& com_effects) {
  if (com_effects.empty()) return;
  const mesh::Grid g{ex.com->n_rows(), ex.com->n_cols()};
  const mesh::CornerPair lower0 = mesh::Deinterleave(ex.trajectory.rows[0]);
  try {
    ex.com->Reset(mesh::InitialStateFromLowerCorners(g, lower0.left_W, lower0.right_W));
    ex.com->GetLinear();
  } catch (const RuntimeError& e) {
    std::string at = "/com/effects";
    const json* fx = &ex.spec.components.com["effects"];
    for (const EffectSummary& s : com_effects) {
      if ((s.hooks & (CLOTHMPC_EFFECT_GRASP | CLOTHMPC_EFFECT_OUTPUT)) == 0) continue;
      if (std::string(e.what()).find(": " + s.name + " ") == std::string::npos) continue;
      at += "/" + std::to_string(s.index) + "/plugin";
      fx = &ex.spec.components.com["effects"][s.index]["plugin"];
      break;
    }
    throw InputError(config::FormatIssue(ex.cfg.doc, at, config::ValueText(*fx),
                                         std::string(e.what()) + " (the controller predicts with "
                                         "the COM's linear matrices; put it on /som or /bsom)"));
  }
}

// The components, each with its derived seed (context_for), in the order of their salts.
void CreateComponents(Experiment& ex) {
  const config::Document& doc = ex.cfg.doc;
  ex.host = MakeHostServices(&ex.cfg.registry, ex.context);
  auto context_for = [&](const std::string& role, int salt) {
    json c = ex.context;
    c["role"] = role;
    c["seed"] = ex.spec.seed * 1000003ull + static_cast<uint64_t>(salt);
    return c;
  };
  auto create = [&](auto& slot, auto tag, int kind, const std::string& pointer, const std::string& role,
                    int salt) {
    using T = typename decltype(tag)::type;
    const json& entry = ex.spec.components.At(pointer);
    try {
      slot = loader::Create<T>(ex.cfg.registry, kind, entry, context_for(role, salt), ex.host->api());
    } catch (const InputError& e) {
      throw InputError(config::FormatIssue(doc, pointer + "/plugin", config::ValueText(entry["plugin"]), e.what()));
    }
  };
  // Models may carry "effects" (effect_model.h): the host wraps them.
  auto create_model = [&](const std::string& pointer, const std::string& role, int salt,
                          std::vector<EffectSummary>* effects) {
    try {
      return CreateModelComponent(ex.cfg.registry, ex.spec.components.At(pointer), context_for(role, salt),
                                  ex.host->api(), effects);
    } catch (const ModelEntryError& e) {
      throw InputError(config::FormatIssue(doc, pointer + e.pointer(), e.value(), e.what()));
    }
  };
  struct SolverTag { using type = loader::SolverComponent; };
  struct ObserverTag { using type = loader::ObserverComponent; };
  struct RobotTag { using type = loader::RobotComponent; };
  struct SensorTag { using type = loader::SensorComponent; };
  ex.som = create_model("/som", "som", 1, nullptr);
  std::vector<EffectSummary> com_effects;
  ex.com = create_model("/com", "com", 2, &com_effects);
  if (!ex.com->is_linear()) {
    throw InputError(config::FormatIssue(doc, "/com/plugin", config::ValueText(ex.spec.components.com["plugin"]),
                                         "the COM must be a linear model (get_linear)"));
  }
  CheckComEffects(ex, com_effects);
  create(ex.solver, SolverTag{}, CLOTHMPC_KIND_SOLVER, "/solver", "solver", 3);
  create(ex.observer, ObserverTag{}, CLOTHMPC_KIND_OBSERVER, "/observer", "observer", 4);
  create(ex.robot, RobotTag{}, CLOTHMPC_KIND_ROBOT, "/robot", "robot", 5);
  create(ex.sensor, SensorTag{}, CLOTHMPC_KIND_SENSOR, "/sensor", "sensor", 6);
}

}  // namespace

// The steps: the spec (the one read of the document), the reference, the controller's options,
// the context every plug-in gets (sdk::Context), the components.
std::unique_ptr<Experiment> Build(ValidatedConfig cfg) {
  auto ex = std::make_unique<Experiment>();
  ex->cfg = std::move(cfg);
  ex->spec = ParseExperimentSpec(ex->cfg.doc);
  const ExperimentSpec& spec = ex->spec;
  ex->ts_s = spec.controller.ts_s;
  ex->trajectory = LoadReference(ex->cfg.doc, spec.reference);
  const reference::Row& r0 = ex->trajectory.rows[0];
  ex->cloth_width_m = Eigen::Vector3d(r0[1] - r0[0], r0[3] - r0[2], r0[5] - r0[4]).norm();
  ex->lead = spec.reference.lead_steps;
  const double hold_steps = spec.reference.extra_hold_s / ex->ts_s;
  ex->num_steps = ex->trajectory.size() - 1 + static_cast<int>(std::lround(hold_steps));
  ex->problem_options = ProblemOptionsOf(spec.controller, ex->cloth_width_m);
  ex->warm_start = spec.controller.warm_start;
  ex->parametrisation = spec.controller.parametrisation;
  ex->context = {{"ts_s", ex->ts_s},
                 {"seed", spec.seed},
                 {"data_dir", DataDir().string()},
                 {"config_dir", spec.config_path.parent_path().string()},
                 {"project_dir", ProjectDir().string()},
                 {"cloth_width_m", ex->cloth_width_m}};
  CreateComponents(*ex);
  return ex;
}

}  // namespace clothmpc::runner
