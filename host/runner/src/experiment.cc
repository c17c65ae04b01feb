#include "clothmpc/runner/experiment.h"

#include <cmath>
#include <cstring>
#include <functional>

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

mpc::Vec6 PerAxis(const json& v) {
  mpc::Vec6 out;
  if (v.is_number()) {
    out.setConstant(v.get<double>());
  } else {
    for (int a = 0; a < 3; ++a) out[2 * a] = out[2 * a + 1] = v[a].get<double>();
  }
  return out;
}

// Appends /disturbances/<what> (a list) to /<slot>/<key> when the component's schema has
// that key; otherwise one line saying which component would model it.
void InjectDisturbance(ValidatedConfig& out, const std::string& what, const std::string& slot,
                       int kind, const std::string& key, const std::string& needs) {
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
    out.doc.origin["/" + slot + "/" + key + "/" + std::to_string(target.size())] =
        out.doc.OriginOf(from + "/" + std::to_string(i));
    target.push_back(list[i]);
  }
}

}  // namespace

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
  // own schema checks them: camera blocking -> /sensor/occluders, pushes -> /robot/pushes.
  InjectDisturbance(out, "camera_block", "sensor", CLOTHMPC_KIND_SENSOR, "occluders",
                    "a sensor that models occluders (e.g. sensor/rgbd_sim)");
  InjectDisturbance(out, "push", "robot", CLOTHMPC_KIND_ROBOT, "pushes",
                    "a robot that models pushes (e.g. robot/wam_sim)");
  config::Validator validator([&](const std::string& kind, const std::string& name,
                                  std::string* allowed) -> const json* {
    const loader::Plugin* p = out.registry.Find(loader::KindFromName(kind), name);
    if (p == nullptr) {
      *allowed = out.registry.KnownText(loader::KindFromName(kind));
      return nullptr;
    }
    return &p->schema;
  });
  json schema = ExperimentSchema();
  if (!require_closed_loop_keys) {
    // A replay needs only the model entry: drop every "required" of the host's schema.
    std::function<void(json&)> relax = [&](json& s) {
      if (!s.is_object()) return;
      s.erase("required");
      if (s.contains("properties")) {
        for (auto& [k, sub] : s["properties"].items()) relax(sub);
      }
    };
    relax(schema);
  }
  const std::vector<config::Issue> issues = validator.Validate(out.doc, schema);
  if (!issues.empty()) throw InputError(IssueLines(issues));
  return out;
}

HostServices::HostServices(const loader::Registry* registry, json context)
    : registry_(registry), context_(std::move(context)) {
  api_.struct_size = sizeof(api_);
  api_.host = this;
  api_.create_component = &CreateComponent;
  api_.destroy_component = &DestroyComponent;
}

clothmpc_status HostServices::CreateComponent(void* host, int32_t kind, const char* entry_json,
                                              const void** vtable, clothmpc_instance** instance,
                                              clothmpc_error* error) {
  auto* self = static_cast<HostServices*>(host);
  auto fail = [&](const std::string& why) {
    if (error != nullptr && error->message != nullptr && error->capacity > 0) {
      const size_t n = std::min<size_t>(why.size(), error->capacity - 1);
      std::memcpy(error->message, why.data(), n);
      error->message[n] = '\0';
    }
    return CLOTHMPC_ERROR;
  };
  try {
    const json entry = json::parse(entry_json ? entry_json : "{}");
    json context = self->context_;
    context["role"] = "nested";
    if (kind == CLOTHMPC_KIND_MODEL && entry.is_object() && entry.contains("effects")) {
      // e.g. the B-SOM's backup model with effects: the host's wrapper (effect_model.h).
      CreateModelInstance(*self->registry_, entry, context, self->api(), vtable, instance);
      return CLOTHMPC_OK;
    }
    const loader::Plugin& p = self->registry_->Get(kind, entry.at("plugin").get<std::string>());
    const std::string context_text = context.dump();
    const auto* header = static_cast<const clothmpc_vtable_header*>(p.vtable);
    clothmpc_instance* made = header->create(entry_json, context_text.c_str(), self->api(), error);
    if (made == nullptr) return CLOTHMPC_ERROR;  // the plug-in wrote its message
    *instance = made;
    *vtable = p.vtable;
    return CLOTHMPC_OK;
  } catch (const std::exception& e) {
    return fail(e.what());
  }
}

void HostServices::DestroyComponent(void*, const void* vtable, clothmpc_instance* instance) {
  if (vtable != nullptr && instance != nullptr) {
    static_cast<const clothmpc_vtable_header*>(vtable)->destroy(instance);
  }
}

std::unique_ptr<loader::ModelComponent> CreateModel(const ValidatedConfig& cfg,
                                                    const std::string& pointer, double ts_s) {
  const config::Document& doc = cfg.doc;
  const json::json_pointer ptr(pointer);
  if (!doc.value.contains(ptr) || !doc.value[ptr].is_object() || !doc.value[ptr].contains("plugin")) {
    throw InputError(config::FormatIssue(doc, pointer, "", "required: a model entry {\"plugin\": \"model/<name>\", ...}"));
  }
  return CreateModel(cfg, pointer, ts_s, doc.value[ptr]);
}

std::unique_ptr<loader::ModelComponent> CreateModel(const ValidatedConfig& cfg,
                                                    const std::string& pointer, double ts_s,
                                                    const json& entry) {
  const config::Document& doc = cfg.doc;
  const json context = {{"ts_s", ts_s},
                        {"seed", doc.value.value("seed", 0)},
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

std::unique_ptr<Experiment> Build(ValidatedConfig cfg) {
  auto ex = std::make_unique<Experiment>();
  ex->cfg = std::move(cfg);
  const config::Document& doc = ex->cfg.doc;
  const json& v = doc.value;
  const json& ctl = v["controller"];
  ex->ts_s = ctl["ts_s"].get<double>();

  // Reference.
  const json& ref = v["reference"];
  try {
    if (ref["trajectory"].is_number_integer()) {
      ex->trajectory = reference::ResolveNumbered(ref["trajectory"].get<int>(),
                                                  ref["source"].get<std::string>(), ProjectDir(),
                                                  DataDir());
    } else {
      fs::path p = ref["trajectory"].get<std::string>();
      if (!p.is_absolute()) p = (doc.DirOf("/reference/trajectory") / p).lexically_normal();
      std::error_code ec;
      if (!fs::exists(p, ec)) throw InputError("no such file (resolved to " + p.string() + ")");
      ex->trajectory = reference::LoadTrajectoryFile(p);
    }
  } catch (const InputError& e) {
    throw InputError(config::FormatIssue(doc, "/reference/trajectory",
                                         config::ValueText(ref["trajectory"]), e.what()));
  }
  if (ex->trajectory.size() < 2) {
    throw InputError(config::FormatIssue(doc, "/reference/trajectory",
                                         config::ValueText(ref["trajectory"]),
                                         "the trajectory needs at least 2 rows"));
  }
  const reference::Row& r0 = ex->trajectory.rows[0];
  ex->cloth_width_m = Eigen::Vector3d(r0[1] - r0[0], r0[3] - r0[2], r0[5] - r0[4]).norm();
  ex->lead = ref["alignment"] == "matlab" ? 1 : 0;
  const double hold_steps = ref["extra_hold_s"].get<double>() / ex->ts_s;
  ex->num_steps = ex->trajectory.size() - 1 + static_cast<int>(std::lround(hold_steps));

  // Controller options.
  mpc::ProblemOptions& o = ex->problem_options;
  o.horizon_steps = ctl["horizon_steps"].get<int>();
  o.penalty = ctl["penalty"] == "u" ? mpc::Penalty::kU : mpc::Penalty::kDeltaU;
  o.adaptive_q = ctl["adaptive_q"] == "joint"        ? mpc::AdaptiveQ::kJoint
                 : ctl["adaptive_q"] == "per_corner" ? mpc::AdaptiveQ::kPerCorner
                                                     : mpc::AdaptiveQ::kOff;
  o.q = PerAxis(ctl["q"]);
  o.r = ctl["kappa"].is_number() ? mpc::Vec6(o.q * std::pow(10.0, ctl["kappa"].get<double>()))
                                 : PerAxis(ctl["r"]);
  o.max_step_m = ctl["max_step_m"].get<double>();
  o.link = ctl["rigid_link"].get<bool>() ? mpc::Link::kEquality : mpc::Link::kOff;
  o.link_tolerance_m2 = ctl["link_tolerance_m2"].get<double>();
  o.link_length_m = ex->cloth_width_m;
  const json& sb = ctl["state_bounds"];
  o.state_bounds.enabled = sb["enabled"].get<bool>();
  for (int a = 0; a < 3; ++a) {
    o.state_bounds.position_min_W[a] = sb["position_min_m"][a].get<double>();
    o.state_bounds.position_max_W[a] = sb["position_max_m"][a].get<double>();
  }
  o.state_bounds.speed_max_m_per_s = sb["speed_max_m_per_s"].get<double>();
  ex->warm_start = ctl["warm_start"] == "reference" ? mpc::WarmStart::kReference
                                                    : mpc::WarmStart::kShifted;
  if (ctl["parametrisation"] == "tcp_pose") {
    ex->parametrisation = mpc::Parametrisation::kTcpPose;
    if (!ctl["rigid_link"].get<bool>()) {
      throw InputError(config::FormatIssue(doc, "/controller/parametrisation", "\"tcp_pose\"",
                                           "the TCP-pose variables are the single arm; set "
                                           "/controller/rigid_link to true or use \"corners\""));
    }
    if (o.state_bounds.enabled) {
      throw InputError(config::FormatIssue(doc, "/controller/state_bounds/enabled", "true",
                                           "state bounds need /controller/parametrisation = "
                                           "\"corners\""));
    }
  }

  // The context every plug-in gets (sdk::Context).
  const fs::path data = DataDir();
  ex->context = {{"ts_s", ex->ts_s},
                 {"seed", v["seed"]},
                 {"data_dir", data.string()},
                 {"config_dir", doc.path.parent_path().string()},
                 {"project_dir", ProjectDir().string()},
                 {"cloth_width_m", ex->cloth_width_m}};

  ex->host = std::make_unique<HostServices>(&ex->cfg.registry, ex->context);
  auto context_for = [&](const std::string& role, int salt) {
    json c = ex->context;
    c["role"] = role;
    c["seed"] = v["seed"].get<uint64_t>() * 1000003ull + static_cast<uint64_t>(salt);
    return c;
  };
  auto create = [&](auto& slot, auto tag, int kind, const std::string& pointer, const std::string& role,
                    int salt) {
    using T = typename decltype(tag)::type;
    const json& entry = v[json::json_pointer(pointer)];
    try {
      slot = loader::Create<T>(ex->cfg.registry, kind, entry, context_for(role, salt), ex->host->api());
    } catch (const InputError& e) {
      throw InputError(config::FormatIssue(doc, pointer + "/plugin",
                                           config::ValueText(entry["plugin"]), e.what()));
    }
  };
  // Models may carry "effects" (effect_model.h): the host wraps them.
  auto create_model = [&](const std::string& pointer, const std::string& role, int salt,
                          std::vector<EffectSummary>* effects) {
    try {
      return CreateModelComponent(ex->cfg.registry, v[json::json_pointer(pointer)],
                                  context_for(role, salt), ex->host->api(), effects);
    } catch (const ModelEntryError& e) {
      throw InputError(config::FormatIssue(doc, pointer + e.pointer(), e.value(), e.what()));
    }
  };
  struct SolverTag { using type = loader::SolverComponent; };
  struct ObserverTag { using type = loader::ObserverComponent; };
  struct RobotTag { using type = loader::RobotComponent; };
  struct SensorTag { using type = loader::SensorComponent; };
  ex->som = create_model("/som", "som", 1, nullptr);
  std::vector<EffectSummary> com_effects;
  ex->com = create_model("/com", "com", 2, &com_effects);
  if (!ex->com->is_linear()) {
    throw InputError(config::FormatIssue(doc, "/com/plugin", config::ValueText(v["com"]["plugin"]),
                                         "the COM must be a linear model (get_linear)"));
  }
  if (!com_effects.empty()) {
    // The controller predicts with the COM's matrices: force effects are linearised into them,
    // actuation and sensing effects cannot be (effect_linear.cc). Checked here, at the loop's
    // start state, so that a COM they cannot describe is an input error.
    const mesh::Grid g{ex->com->n_rows(), ex->com->n_cols()};
    const mesh::CornerPair lower0 = mesh::Deinterleave(ex->trajectory.rows[0]);
    try {
      ex->com->Reset(mesh::InitialStateFromLowerCorners(g, lower0.left_W, lower0.right_W));
      ex->com->GetLinear();
    } catch (const RuntimeError& e) {
      std::string at = "/com/effects";
      for (const EffectSummary& s : com_effects) {
        if ((s.hooks & (CLOTHMPC_EFFECT_GRASP | CLOTHMPC_EFFECT_OUTPUT)) == 0) continue;
        if (std::string(e.what()).find(": " + s.name + " ") == std::string::npos) continue;
        at += "/" + std::to_string(s.index) + "/plugin";
        break;
      }
      throw InputError(config::FormatIssue(doc, at, config::ValueText(v[json::json_pointer(at)]),
                                           std::string(e.what()) + " (the controller predicts with "
                                           "the COM's linear matrices; put it on /som or /bsom)"));
    }
  }
  create(ex->solver, SolverTag{}, CLOTHMPC_KIND_SOLVER, "/solver", "solver", 3);
  create(ex->observer, ObserverTag{}, CLOTHMPC_KIND_OBSERVER, "/observer", "observer", 4);
  create(ex->robot, RobotTag{}, CLOTHMPC_KIND_ROBOT, "/robot", "robot", 5);
  create(ex->sensor, SensorTag{}, CLOTHMPC_KIND_SENSOR, "/sensor", "sensor", 6);
  return ex;
}

}  // namespace clothmpc::runner
