// Header-only C++ adapter over the C ABI in abi.h: write a plug-in as a C++ class, export it
// with one macro. Everything here is inline and compiled into the plug-in, so no C++ symbol
// crosses the boundary (plug-ins build with -fvisibility=hidden).
#ifndef CLOTHMPC_SDK_PLUGIN_H_
#define CLOTHMPC_SDK_PLUGIN_H_

#include <algorithm>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/abi.h"

namespace clothmpc::sdk {

/// Thrown by plug-in code for user-caused failures; its message reaches the host verbatim.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What the host tells every instance about the experiment it is part of.
struct Context {
  double ts_s = 0.0;        ///< control period T_s [s]
  uint64_t seed = 0;        ///< per-component seed (derived from /seed)
  std::string role;         ///< "com", "bsom", "som", "solver", ... (free text)
  std::string data_dir;     ///< the authors' data pack, or "" when absent
  std::string config_dir;   ///< folder of the top-level config (relative paths resolve here)
  std::string project_dir;  ///< the clothmpc source/installation root
  double cloth_width_m = 0.0; ///< distance between the grasped corners, from the reference
  int n_rows = 0;             ///< effects: the wrapped model's mesh (0 for other kinds)
  int n_cols = 0;
  double cloth_mass_kg = 0.0; ///< effects: the cloth's mass when the host knows it, else 0
  nlohmann::json raw;       ///< the whole context object
  const clothmpc_host_api* host = nullptr;

  static Context Parse(const char* context_json, const clothmpc_host_api* host_api) {
    Context c;
    c.raw = nlohmann::json::parse(context_json ? context_json : "{}");
    c.ts_s = c.raw.value("ts_s", 0.0);
    c.seed = c.raw.value("seed", uint64_t{0});
    c.role = c.raw.value("role", std::string());
    c.data_dir = c.raw.value("data_dir", std::string());
    c.config_dir = c.raw.value("config_dir", std::string());
    c.project_dir = c.raw.value("project_dir", std::string());
    c.cloth_width_m = c.raw.value("cloth_width_m", 0.0);
    c.n_rows = c.raw.value("n_rows", 0);
    c.n_cols = c.raw.value("n_cols", 0);
    c.cloth_mass_kg = c.raw.value("cloth_mass_kg", 0.0);
    c.host = host_api;
    return c;
  }
};

namespace detail {

inline void WriteError(clothmpc_error* error, const char* message) noexcept {
  if (error == nullptr || error->message == nullptr || error->capacity == 0) return;
  const size_t n = std::min<size_t>(std::strlen(message), error->capacity - 1);
  std::memcpy(error->message, message, n);
  error->message[n] = '\0';
}

// Runs `body`, turning any exception into a status + message. The ABI never sees a throw.
template <class Body>
clothmpc_status Guard(clothmpc_error* error, Body&& body) noexcept {
  try {
    body();
    return CLOTHMPC_OK;
  } catch (const std::exception& e) {
    WriteError(error, e.what());
  } catch (...) {
    WriteError(error, "unknown exception in plug-in");
  }
  return CLOTHMPC_ERROR;
}

inline void CheckLength(uint32_t got, size_t expected, const char* what) {
  if (got != expected) {
    throw Error(std::string(what) + ": buffer of " + std::to_string(got) + " doubles, expected " +
                std::to_string(expected));
  }
}

}  // namespace detail

// ---------------------------------------------------------------------------------------------
// Base classes, one per kind. Override what the kind needs; defaults throw a clear error.
// ---------------------------------------------------------------------------------------------

/// A cloth model (paper: COM, B-SOM, SOM).
class Model {
 public:
  virtual ~Model() = default;
  virtual int n_rows() const = 0;
  virtual int n_cols() const = 0;
  int num_nodes() const { return n_rows() * n_cols(); }
  virtual double ts_s() const = 0;
  virtual bool is_linear() const { return false; }
  /// Sets the full 6N state (world frame).
  virtual void Reset(const double* state) = 0;
  virtual void GetState(double* state) const = 0;
  /// Advances dt_s; the grasped corners end at `grasp`.
  virtual void Step(const clothmpc_grasp& grasp, double dt_s) = 0;
  virtual void SetExternalForce(const double* /*force_N*/) {
    throw Error("this model does not accept external forces");
  }
  virtual std::vector<std::string> ParamNames() const { return {}; }
  virtual std::vector<double> GetParams() const { return {}; }
  virtual void SetParams(const std::vector<double>& /*values*/) {
    throw Error("this model has no learnable parameters");
  }
  virtual void GetLinear(clothmpc_linear_model& /*out*/) const {
    throw Error("this model is not linear");
  }
  /// Extra point masses [kg] (N) with weight and inertia, kept across Reset (ABI 1.3). A model
  /// that takes them overrides this and declares `static constexpr bool kTakesNodeMass = true;`
  /// (the adapter then fills set_node_mass; otherwise it stays NULL and the host refuses a mass
  /// effect on the model with a clear message).
  static constexpr bool kTakesNodeMass = false;
  virtual void SetNodeMass(const double* /*extra_kg*/) {
    throw Error("this model cannot take extra node masses");
  }
  /// Sets positions and velocities (6N, world) and keeps the rest geometry of the last Reset
  /// (ABI 1.4): a state estimate, not a new cloth. A model that can overrides this and declares
  /// `static constexpr bool kSetsState = true;` (the adapter then fills set_state; otherwise it
  /// stays NULL and the host falls back to, or refuses in favour of, reset with a message).
  static constexpr bool kSetsState = false;
  virtual void SetState(const double* /*state*/) {
    throw Error("this model cannot set its state without a reset");
  }

  // ABI bookkeeping: param_name returns pointers into this cache.
  std::vector<std::string> param_name_cache_;
};

/// Solves the condensed MPC problem (see clothmpc_problem).
class Solver {
 public:
  virtual ~Solver() = default;
  virtual void Solve(const clothmpc_problem& problem, clothmpc_solution& solution) = 0;
};

/// A measurement filter or a state estimator.
class Observer {
 public:
  virtual ~Observer() = default;
  virtual clothmpc_observer_info Info() const = 0;
  virtual void Reset(const double* state, int n_rows, int n_cols, double t_s) = 0;
  virtual void Predict(const clothmpc_grasp& /*applied*/, double /*t_s*/) {}
  /// Returns a clothmpc_feedback_outcome. Filters fill `filtered` (host buffers).
  virtual int Correct(const clothmpc_measurement& measurement, double t_now_s,
                      clothmpc_measurement* filtered) = 0;
  virtual void GetEstimate(double* state, size_t length) const = 0;
};

/// A robot backend.
class Robot {
 public:
  virtual ~Robot() = default;
  virtual void Reset(const clothmpc_robot_command& initial) = 0;
  virtual void Command(const clothmpc_robot_command& command) = 0;
  virtual void Advance(double dt_s) = 0;
  virtual clothmpc_robot_state State() const = 0;
};

/// A sensor.
class Sensor {
 public:
  virtual ~Sensor() = default;
  virtual clothmpc_sensor_info Info() const = 0;
  virtual void Sense(const clothmpc_cloth_view& truth, const clothmpc_pose* X_WT) = 0;
  /// Fills `out` and returns true when a measurement is due by t_now_s.
  virtual bool Poll(double t_now_s, clothmpc_measurement& out) = 0;
};

/// A physical effect that augments any model (abi.h, "effect"). Override the hooks it uses
/// and return their CLOTHMPC_EFFECT_* bits from hooks(); the host calls no other. Times are
/// the wrapped model's (0 at reset). Effects must be deterministic given their reset.
class Effect {
 public:
  virtual ~Effect() = default;
  virtual uint32_t hooks() const = 0;
  /// Starts over from the initial state (6N, world): rest geometry, histories.
  virtual void Reset(const clothmpc_cloth_view& /*initial*/) {}
  /// Adds the nodal forces [N] (3N, world) for the true state `cloth` into `force_N`.
  virtual void Force(const clothmpc_cloth_view& /*cloth*/, double* /*force_N*/) {}
  /// The grasp the model gets for the command whose corners are reached at t_s.
  virtual void TransformGrasp(const clothmpc_grasp& commanded, double /*t_s*/,
                              clothmpc_grasp& applied) {
    applied = commanded;
  }
  /// The state the model reports for the state `cloth` (6N).
  virtual void TransformOutput(const clothmpc_cloth_view& cloth, double* observed) {
    const size_t n = 6 * static_cast<size_t>(cloth.n_rows) * cloth.n_cols;
    std::copy(cloth.state, cloth.state + n, observed);
  }
  virtual std::vector<std::string> ParamNames() const { return {}; }
  virtual std::vector<double> GetParams() const { return {}; }
  /// @pre values.size() == ParamNames().size() (the adapter checks it).
  virtual void SetParams(const std::vector<double>& values) {
    if (!values.empty()) throw Error("this effect has no parameters");
  }
  /// With the CLOTHMPC_EFFECT_MASS hook: adds the extra point masses [kg] (N) into extra_kg.
  virtual void NodeMass(int /*n_rows*/, int /*n_cols*/, double* /*extra_kg*/) {}
  std::vector<std::string> param_name_cache_;
};

/// A model created through the host from a component entry (e.g. the backup model of a B-SOM
/// observer), owned by the plug-in that asked for it. Calls throw Error with the model's
/// message.
class HostModel {
 public:
  HostModel(const clothmpc_host_api* host, const nlohmann::json& entry) : host_(host) {
    if (host_ == nullptr || host_->create_component == nullptr) {
      throw Error("this host cannot create nested components");
    }
    const std::string text = entry.dump();
    const void* vt = nullptr;
    if (host_->create_component(host_->host, CLOTHMPC_KIND_MODEL, text.c_str(), &vt, &self_,
                                Err()) != CLOTHMPC_OK) {
      throw Error(message_);
    }
    vt_ = static_cast<const clothmpc_model_vtable*>(vt);
    info_.struct_size = sizeof(info_);
    Check(vt_->get_info(self_, &info_, Err()));
  }
  HostModel(const HostModel&) = delete;
  HostModel& operator=(const HostModel&) = delete;
  ~HostModel() {
    if (self_ != nullptr) host_->destroy_component(host_->host, vt_, self_);
  }
  const clothmpc_model_info& info() const { return info_; }
  int num_nodes() const { return info_.n_rows * info_.n_cols; }
  void Reset(const double* state) { Check(vt_->reset(self_, state, 6 * num_nodes(), Err())); }
  void GetState(double* state) const { Check(vt_->get_state(self_, state, 6 * num_nodes(), Err())); }
  void Step(const clothmpc_grasp& grasp, double dt_s) { Check(vt_->step(self_, &grasp, dt_s, Err())); }

 private:
  clothmpc_error* Err() const {
    error_.message = message_;
    error_.capacity = sizeof(message_);
    message_[0] = '\0';
    return &error_;
  }
  void Check(clothmpc_status s) const {
    if (s != CLOTHMPC_OK) throw Error(message_);
  }
  const clothmpc_host_api* host_;
  const clothmpc_model_vtable* vt_ = nullptr;
  clothmpc_instance* self_ = nullptr;
  clothmpc_model_info info_{};
  mutable char message_[1024] = {0};
  mutable clothmpc_error error_{};
};

namespace detail {

template <class Base, class T>
clothmpc_instance* Create(const char* config_json, const char* context_json,
                          const clothmpc_host_api* host, clothmpc_error* error) noexcept {
  Base* made = nullptr;
  Guard(error, [&] {
    const nlohmann::json config = nlohmann::json::parse(config_json ? config_json : "{}");
    made = new T(config, Context::Parse(context_json, host));
  });
  return reinterpret_cast<clothmpc_instance*>(made);
}

template <class Base>
void Destroy(clothmpc_instance* self) noexcept {
  delete reinterpret_cast<Base*>(self);
}

template <class Base>
Base& Self(clothmpc_instance* self) {
  if (self == nullptr) throw Error("null instance");
  return *reinterpret_cast<Base*>(self);
}

inline const char* ParamName(std::vector<std::string>& cache,
                             const std::vector<std::string>& names, uint32_t index) {
  cache = names;
  return index < cache.size() ? cache[index].c_str() : nullptr;
}

template <class T>
clothmpc_model_vtable MakeModelVtable() {
  clothmpc_model_vtable v{};
  v.struct_size = sizeof(v);
  v.create = &Create<Model, T>;
  v.destroy = &Destroy<Model>;
  v.get_info = [](clothmpc_instance* s, clothmpc_model_info* info, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      Model& m = Self<Model>(s);
      info->struct_size = sizeof(*info);
      info->n_rows = m.n_rows();
      info->n_cols = m.n_cols();
      info->is_linear = m.is_linear() ? 1 : 0;
      info->num_params = static_cast<int32_t>(m.ParamNames().size());
      info->ts_s = m.ts_s();
    });
  };
  v.reset = [](clothmpc_instance* s, const double* x, uint32_t n, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      Model& m = Self<Model>(s);
      CheckLength(n, 6 * static_cast<size_t>(m.num_nodes()), "reset");
      m.Reset(x);
    });
  };
  v.get_state = [](clothmpc_instance* s, double* x, uint32_t n, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      Model& m = Self<Model>(s);
      CheckLength(n, 6 * static_cast<size_t>(m.num_nodes()), "get_state");
      m.GetState(x);
    });
  };
  v.step = [](clothmpc_instance* s, const clothmpc_grasp* g, double dt,
              clothmpc_error* e) noexcept {
    return Guard(e, [&] { Self<Model>(s).Step(*g, dt); });
  };
  v.set_external_force = [](clothmpc_instance* s, const double* f, uint32_t n,
                            clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      Model& m = Self<Model>(s);
      CheckLength(n, 3 * static_cast<size_t>(m.num_nodes()), "set_external_force");
      m.SetExternalForce(f);
    });
  };
  v.get_params = [](clothmpc_instance* s, double* p, uint32_t n, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      const std::vector<double> values = Self<Model>(s).GetParams();
      CheckLength(n, values.size(), "get_params");
      std::copy(values.begin(), values.end(), p);
    });
  };
  v.set_params = [](clothmpc_instance* s, const double* p, uint32_t n,
                    clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      Model& m = Self<Model>(s);
      CheckLength(n, m.ParamNames().size(), "set_params");
      m.SetParams(std::vector<double>(p, p + n));
    });
  };
  v.param_name = [](clothmpc_instance* s, uint32_t i) noexcept -> const char* {
    try {
      Model& m = Self<Model>(s);
      return ParamName(m.param_name_cache_, m.ParamNames(), i);
    } catch (...) {
      return nullptr;
    }
  };
  v.get_linear = [](clothmpc_instance* s, clothmpc_linear_model* out,
                    clothmpc_error* e) noexcept {
    return Guard(e, [&] { Self<Model>(s).GetLinear(*out); });
  };
  if constexpr (T::kTakesNodeMass) {
    v.set_node_mass = [](clothmpc_instance* s, const double* m, uint32_t n,
                         clothmpc_error* e) noexcept {
      return Guard(e, [&] {
        Model& model = Self<Model>(s);
        CheckLength(n, static_cast<size_t>(model.num_nodes()), "set_node_mass");
        model.SetNodeMass(m);
      });
    };
  }
  if constexpr (T::kSetsState) {
    v.set_state = [](clothmpc_instance* s, const double* x, uint32_t n,
                     clothmpc_error* e) noexcept {
      return Guard(e, [&] {
        Model& model = Self<Model>(s);
        CheckLength(n, 6 * static_cast<size_t>(model.num_nodes()), "set_state");
        model.SetState(x);
      });
    };
  }
  return v;
}

template <class T>
clothmpc_solver_vtable MakeSolverVtable() {
  clothmpc_solver_vtable v{};
  v.struct_size = sizeof(v);
  v.create = &Create<Solver, T>;
  v.destroy = &Destroy<Solver>;
  v.solve = [](clothmpc_instance* s, const clothmpc_problem* p, clothmpc_solution* out,
               clothmpc_error* e) noexcept {
    return Guard(e, [&] { Self<Solver>(s).Solve(*p, *out); });
  };
  return v;
}

template <class T>
clothmpc_observer_vtable MakeObserverVtable() {
  clothmpc_observer_vtable v{};
  v.struct_size = sizeof(v);
  v.create = &Create<Observer, T>;
  v.destroy = &Destroy<Observer>;
  v.get_info = [](clothmpc_instance* s, clothmpc_observer_info* info,
                  clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      *info = Self<Observer>(s).Info();
      info->struct_size = sizeof(*info);
    });
  };
  v.reset = [](clothmpc_instance* s, const double* x, uint32_t n, int32_t rows, int32_t cols,
               double t, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      CheckLength(n, 6 * static_cast<size_t>(rows) * cols, "reset");
      Self<Observer>(s).Reset(x, rows, cols, t);
    });
  };
  v.predict = [](clothmpc_instance* s, const clothmpc_grasp* g, double t,
                 clothmpc_error* e) noexcept {
    return Guard(e, [&] { Self<Observer>(s).Predict(*g, t); });
  };
  v.correct = [](clothmpc_instance* s, const clothmpc_measurement* m, double t,
                 clothmpc_measurement* filtered, int32_t* outcome, clothmpc_error* e) noexcept {
    return Guard(e, [&] { *outcome = Self<Observer>(s).Correct(*m, t, filtered); });
  };
  v.get_estimate = [](clothmpc_instance* s, double* x, uint32_t n, clothmpc_error* e) noexcept {
    return Guard(e, [&] { Self<Observer>(s).GetEstimate(x, n); });
  };
  return v;
}

template <class T>
clothmpc_robot_vtable MakeRobotVtable() {
  clothmpc_robot_vtable v{};
  v.struct_size = sizeof(v);
  v.create = &Create<Robot, T>;
  v.destroy = &Destroy<Robot>;
  v.reset = [](clothmpc_instance* s, const clothmpc_robot_command* c,
               clothmpc_error* e) noexcept {
    return Guard(e, [&] { Self<Robot>(s).Reset(*c); });
  };
  v.command = [](clothmpc_instance* s, const clothmpc_robot_command* c,
                 clothmpc_error* e) noexcept {
    return Guard(e, [&] { Self<Robot>(s).Command(*c); });
  };
  v.advance = [](clothmpc_instance* s, double dt, clothmpc_error* e) noexcept {
    return Guard(e, [&] { Self<Robot>(s).Advance(dt); });
  };
  v.get_state = [](clothmpc_instance* s, clothmpc_robot_state* out, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      *out = Self<Robot>(s).State();
      out->struct_size = sizeof(*out);
    });
  };
  return v;
}

template <class T>
clothmpc_sensor_vtable MakeSensorVtable() {
  clothmpc_sensor_vtable v{};
  v.struct_size = sizeof(v);
  v.create = &Create<Sensor, T>;
  v.destroy = &Destroy<Sensor>;
  v.get_info = [](clothmpc_instance* s, clothmpc_sensor_info* info, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      *info = Self<Sensor>(s).Info();
      info->struct_size = sizeof(*info);
    });
  };
  v.sense = [](clothmpc_instance* s, const clothmpc_cloth_view* truth, const clothmpc_pose* X,
               clothmpc_error* e) noexcept {
    return Guard(e, [&] { Self<Sensor>(s).Sense(*truth, X); });
  };
  v.poll = [](clothmpc_instance* s, double t, clothmpc_measurement* out, int32_t* available,
              clothmpc_error* e) noexcept {
    return Guard(e, [&] { *available = Self<Sensor>(s).Poll(t, *out) ? 1 : 0; });
  };
  return v;
}

template <class T>
clothmpc_effect_vtable MakeEffectVtable() {
  clothmpc_effect_vtable v{};
  v.struct_size = sizeof(v);
  v.create = &Create<Effect, T>;
  v.destroy = &Destroy<Effect>;
  v.get_info = [](clothmpc_instance* s, clothmpc_effect_info* info, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      Effect& fx = Self<Effect>(s);
      info->struct_size = sizeof(*info);
      info->hooks = fx.hooks();
      info->num_params = static_cast<int32_t>(fx.ParamNames().size());
    });
  };
  v.force = [](clothmpc_instance* s, const clothmpc_cloth_view* c, double* f, uint32_t n,
               clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      CheckLength(n, 3 * static_cast<size_t>(c->n_rows) * c->n_cols, "force");
      Self<Effect>(s).Force(*c, f);
    });
  };
  v.transform_grasp = [](clothmpc_instance* s, const clothmpc_grasp* in, double t,
                         clothmpc_grasp* out, clothmpc_error* e) noexcept {
    return Guard(e, [&] { Self<Effect>(s).TransformGrasp(*in, t, *out); });
  };
  v.transform_output = [](clothmpc_instance* s, const clothmpc_cloth_view* c, double* obs,
                          uint32_t n, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      CheckLength(n, 6 * static_cast<size_t>(c->n_rows) * c->n_cols, "transform_output");
      Self<Effect>(s).TransformOutput(*c, obs);
    });
  };
  v.get_params = [](clothmpc_instance* s, double* p, uint32_t n, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      const std::vector<double> values = Self<Effect>(s).GetParams();
      CheckLength(n, values.size(), "get_params");
      std::copy(values.begin(), values.end(), p);
    });
  };
  v.set_params = [](clothmpc_instance* s, const double* p, uint32_t n,
                    clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      Effect& fx = Self<Effect>(s);
      CheckLength(n, fx.ParamNames().size(), "set_params");
      fx.SetParams(std::vector<double>(p, p + n));
    });
  };
  v.param_name = [](clothmpc_instance* s, uint32_t i) noexcept -> const char* {
    try {
      Effect& fx = Self<Effect>(s);
      return ParamName(fx.param_name_cache_, fx.ParamNames(), i);
    } catch (...) {
      return nullptr;
    }
  };
  v.reset = [](clothmpc_instance* s, const clothmpc_cloth_view* c, clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      if (c == nullptr || c->state == nullptr || c->n_rows < 2 || c->n_cols < 2) {
        throw Error("reset: expected the initial state of a mesh of at least 2 x 2 nodes");
      }
      Self<Effect>(s).Reset(*c);
    });
  };
  v.node_mass = [](clothmpc_instance* s, int32_t rows, int32_t cols, double* m, uint32_t n,
                   clothmpc_error* e) noexcept {
    return Guard(e, [&] {
      CheckLength(n, static_cast<size_t>(rows) * cols, "node_mass");
      Self<Effect>(s).NodeMass(rows, cols, m);
    });
  };
  return v;
}

}  // namespace detail
}  // namespace clothmpc::sdk

// One macro per kind. SCHEMA is the JSON schema text of the component entry (docs/plugin-guide.md).
#define CLOTHMPC_EXPORT_PLUGIN_(KIND_ENUM, VTABLE_T, MAKER, CLASS, NAME, VERSION, SUMMARY,    \
                                SCHEMA)                                                       \
  extern "C" CLOTHMPC_ABI_EXPORT const clothmpc_plugin_descriptor* clothmpc_plugin_entry(void) { \
    static const VTABLE_T vtable = ::clothmpc::sdk::detail::MAKER<CLASS>();                   \
    static const clothmpc_plugin_descriptor descriptor = {                                    \
        sizeof(clothmpc_plugin_descriptor), CLOTHMPC_ABI_MAJOR, CLOTHMPC_ABI_MINOR, KIND_ENUM, \
        NAME, VERSION, SUMMARY, SCHEMA, &vtable};                                             \
    return &descriptor;                                                                       \
  }

#define CLOTHMPC_EXPORT_MODEL(CLASS, NAME, VERSION, SUMMARY, SCHEMA)                       \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_MODEL, clothmpc_model_vtable, MakeModelVtable, CLASS, \
                          NAME, VERSION, SUMMARY, SCHEMA)
#define CLOTHMPC_EXPORT_SOLVER(CLASS, NAME, VERSION, SUMMARY, SCHEMA)                          \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_SOLVER, clothmpc_solver_vtable, MakeSolverVtable, CLASS, \
                          NAME, VERSION, SUMMARY, SCHEMA)
#define CLOTHMPC_EXPORT_OBSERVER(CLASS, NAME, VERSION, SUMMARY, SCHEMA)                    \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_OBSERVER, clothmpc_observer_vtable,                \
                          MakeObserverVtable, CLASS, NAME, VERSION, SUMMARY, SCHEMA)
#define CLOTHMPC_EXPORT_ROBOT(CLASS, NAME, VERSION, SUMMARY, SCHEMA)                          \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_ROBOT, clothmpc_robot_vtable, MakeRobotVtable, CLASS, \
                          NAME, VERSION, SUMMARY, SCHEMA)
#define CLOTHMPC_EXPORT_SENSOR(CLASS, NAME, VERSION, SUMMARY, SCHEMA)                           \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_SENSOR, clothmpc_sensor_vtable, MakeSensorVtable, CLASS, \
                          NAME, VERSION, SUMMARY, SCHEMA)
#define CLOTHMPC_EXPORT_EFFECT(CLASS, NAME, VERSION, SUMMARY, SCHEMA)                           \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_EFFECT, clothmpc_effect_vtable, MakeEffectVtable, CLASS, \
                          NAME, VERSION, SUMMARY, SCHEMA)

#endif  // CLOTHMPC_SDK_PLUGIN_H_
