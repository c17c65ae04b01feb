// The adapters from the C ABI (abi.h) to the base classes of plugin.h: the non-virtual entries
// every plug-in's vtable is made of. Each entry validates what the host handed over (buffer
// lengths, struct sizes), calls the author's override, and checks what the override returned
// (finite values, statuses and enums in range, sizes within the host's buffers), so that no
// plug-in can forget a check and every plug-in reports a violation with the same message
// (docs/plugin-guide.md "What the adapter checks"). Included by plugin.h; never included alone.
#ifndef CLOTHMPC_SDK_ADAPTERS_H_
#define CLOTHMPC_SDK_ADAPTERS_H_

#include <cmath>
#include <memory>
#include <type_traits>

#include "clothmpc/sdk/compat.h"

namespace clothmpc::sdk {

namespace detail {
inline bool AllFinite(const double* v, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}
}  // namespace detail

inline void Solver::Solve(const clothmpc_problem& problem, clothmpc_solution& solution, const std::string& who) {
  const ProblemView view(problem);
  view.CheckUsable(solution, who, NeedsHessian());
  DoSolve(problem, solution);
  if (solution.status < CLOTHMPC_SOLVE_OPTIMAL || solution.status > CLOTHMPC_SOLVE_FAILED) {
    throw Error(who + "returned status " + std::to_string(solution.status) + "; expected 0..7 (clothmpc_solve_status).");
  }
  if (solution.iterations < 0) {
    throw Error(who + "returned " + std::to_string(solution.iterations) + " iterations; expected >= 0.");
  }
  // A point the host may apply (converged, or the best so far at a limit) must be finite: a NaN
  // reported as a success is a numerical failure, which the host handles as one.
  const bool usable = solution.status == CLOTHMPC_SOLVE_OPTIMAL || solution.status == CLOTHMPC_SOLVE_ACCEPTABLE ||
                      solution.status == CLOTHMPC_SOLVE_MAX_ITER || solution.status == CLOTHMPC_SOLVE_TIME_LIMIT;
  if (usable && (!detail::AllFinite(solution.w, static_cast<size_t>(view.num_vars())) || !std::isfinite(solution.objective))) {
    solution.status = CLOTHMPC_SOLVE_NUMERICAL;
  }
}

}  // namespace clothmpc::sdk

namespace clothmpc::sdk::detail {

/// What the instance handle points at: the author's object and the adapter's own bookkeeping,
/// so that the author's class carries none.
template <class Base>
struct Instance {
  std::unique_ptr<Base> object;
  /// What param_name returned pointers into: valid until the next param_name call on the
  /// instance, or its destruction (abi.h "Lifetimes").
  std::vector<std::string> param_names;
};

template <class Base>
Instance<Base>& InstanceOf(clothmpc_instance* self) {
  if (self == nullptr) throw Error("null instance");
  return *reinterpret_cast<Instance<Base>*>(self);
}

template <class Base>
Base& Self(clothmpc_instance* self) {
  return *InstanceOf<Base>(self).object;
}

/// Runs `body(object)` for the instance behind `self` with every exception turned into a status.
template <class Base, class Body>
clothmpc_status Call(clothmpc_instance* self, clothmpc_error* error, Body&& body) noexcept {
  return Guard(error, [&] { body(Self<Base>(self)); });
}

template <class Base, class T>
clothmpc_instance* Create(const char* config_json, const char* context_json,
                          const clothmpc_host_api* host, clothmpc_error* error) noexcept {
  Instance<Base>* made = nullptr;
  Guard(error, [&] {
    const nlohmann::json config = nlohmann::json::parse(config_json ? config_json : "{}");
    auto instance = std::make_unique<Instance<Base>>();
    instance->object = std::make_unique<T>(config, Context::Parse(context_json, host));
    made = instance.release();
  });
  return reinterpret_cast<clothmpc_instance*>(made);
}

template <class Base>
void Destroy(clothmpc_instance* self) noexcept {
  delete reinterpret_cast<Instance<Base>*>(self);
}

template <class Base>
const char* ParamName(clothmpc_instance* self, uint32_t index) noexcept {
  try {
    Instance<Base>& instance = InstanceOf<Base>(self);
    instance.param_names = instance.object->ParamNames();
    return index < instance.param_names.size() ? instance.param_names[index].c_str() : nullptr;
  } catch (...) {
    return nullptr;
  }
}

/// The plug-in's name for messages that must say who speaks ("solver/ipopt: ..."); set by the
/// export macro before the host sees the descriptor.
template <class T>
const char*& PluginNameOf() {
  static const char* name = "";
  return name;
}

// --- checks ------------------------------------------------------------------------------------

inline std::string Number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Post-condition: the override wrote only finite values into what it returns.
inline void ExpectFinite(const double* v, size_t n, const char* call, const char* what) {
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) {
      throw Error(std::string(call) + ": the plug-in returned " + what + "[" + std::to_string(i) +
                  "] = " + Number(v[i]) + "; expected a finite number");
    }
  }
}

inline bool FiniteGrasp(const clothmpc_grasp& g) { return AllFinite(g.left_W, 3) && AllFinite(g.right_W, 3); }

inline bool FiniteView(const clothmpc_cloth_view& c) {
  return c.state != nullptr && AllFinite(c.state, 6 * static_cast<size_t>(c.n_rows) * c.n_cols);
}

/// Pre-condition on an out struct: the caller's room (its struct_size) holds at least the
/// fields the struct has had since it entered the ABI.
template <class Struct>
void ExpectRoom(const Struct* out, const char* call, const char* what) {
  if (out == nullptr) throw Error(std::string(call) + ": " + what + " is NULL");
  if (out->struct_size < compat::MinimumSize<Struct>()) {
    throw Error(std::string(call) + ": " + what + " of " + std::to_string(out->struct_size) +
                " bytes, expected at least " + std::to_string(compat::MinimumSize<Struct>()) +
                " (set struct_size to the struct's size)");
  }
}

/// Fills the caller's out struct from the override's value, as far as the caller has room.
template <class Struct>
void Hand(Struct mine, Struct* theirs, const char* call, const char* what) {
  ExpectRoom(theirs, call, what);
  mine.struct_size = sizeof(Struct);
  compat::CopyOut(mine, theirs);
}

/// Pre-condition on a grasp the host hands over: the struct as it has been since 1.0, finite.
inline void ExpectGrasp(const clothmpc_grasp* g, const char* call) {
  if (g == nullptr) throw Error(std::string(call) + ": the grasp is NULL");
  if (g->struct_size < compat::MinimumSize<clothmpc_grasp>()) {
    throw Error(std::string(call) + ": grasp struct_size = " + std::to_string(g->struct_size) + ", expected >= " +
                std::to_string(compat::MinimumSize<clothmpc_grasp>()));
  }
  if (!FiniteGrasp(*g)) throw Error(std::string(call) + ": the grasp is not finite");
}

inline void ExpectGrid(int n_rows, int n_cols, const char* call) {
  if (n_rows < 2 || n_cols < 2) {
    throw Error(std::string(call) + ": the plug-in reported a mesh of " + std::to_string(n_rows) +
                " x " + std::to_string(n_cols) + " nodes; expected at least 2 x 2");
  }
}

/// A kind's vtable with its size and the entries every kind has (create, destroy).
template <class Vtable, class Base, class T>
Vtable NewVtable() {
  Vtable v{};
  v.struct_size = sizeof(v);
  v.create = &Create<Base, T>;
  v.destroy = &Destroy<Base>;
  return v;
}

// The parameter entries, the same for every kind that has parameters (models, effects).
template <class Base>
clothmpc_status GetParams(clothmpc_instance* s, double* p, uint32_t n, clothmpc_error* e) noexcept {
  return Call<Base>(s, e, [&](Base& object) {
    const std::vector<double> values = object.GetParams();
    CheckLength(n, values.size(), "get_params");
    ExpectFinite(values.data(), values.size(), "get_params", "values");
    std::copy(values.begin(), values.end(), p);
  });
}
template <class Base>
clothmpc_status SetParams(clothmpc_instance* s, const double* p, uint32_t n,
                          clothmpc_error* e) noexcept {
  return Call<Base>(s, e, [&](Base& object) {
    CheckLength(n, object.ParamNames().size(), "set_params");
    object.SetParams(std::vector<double>(p, p + n));
  });
}

// An override of a base-class hook is what turns an optional entry on: when T does not declare
// its own, &T::Hook still names the base's member function, of the base's type.
template <class T>
constexpr bool kTakesNodeMass = !std::is_same_v<decltype(&T::SetNodeMass), void (Model::*)(const double*)>;
template <class T>
constexpr bool kSetsState = !std::is_same_v<decltype(&T::SetState), void (Model::*)(const double*)>;

// --- model -------------------------------------------------------------------------------------

template <class T>
clothmpc_model_vtable MakeModelVtable() {
  auto v = NewVtable<clothmpc_model_vtable, Model, T>();
  v.get_info = [](clothmpc_instance* s, clothmpc_model_info* info, clothmpc_error* e) noexcept {
    return Call<Model>(s, e, [&](Model& m) {
      clothmpc_model_info mine{};
      mine.n_rows = m.n_rows();
      mine.n_cols = m.n_cols();
      mine.is_linear = m.is_linear() ? 1 : 0;
      mine.num_params = static_cast<int32_t>(m.ParamNames().size());
      mine.ts_s = m.ts_s();
      ExpectGrid(mine.n_rows, mine.n_cols, "get_info");
      ExpectFinite(&mine.ts_s, 1, "get_info", "ts_s");
      Hand(mine, info, "get_info", "the info struct");
    });
  };
  v.reset = [](clothmpc_instance* s, const double* x, uint32_t n, clothmpc_error* e) noexcept {
    return Call<Model>(s, e, [&](Model& m) {
      CheckLength(n, 6 * static_cast<size_t>(m.num_nodes()), "reset");
      m.Reset(x);
    });
  };
  // A state that turns non-finite is reported as it is: a diverged simulation is a result the
  // host handles (it rejects the measurement, holds the command), not a broken plug-in.
  v.get_state = [](clothmpc_instance* s, double* x, uint32_t n, clothmpc_error* e) noexcept {
    return Call<Model>(s, e, [&](Model& m) {
      CheckLength(n, 6 * static_cast<size_t>(m.num_nodes()), "get_state");
      m.GetState(x);
    });
  };
  v.step = [](clothmpc_instance* s, const clothmpc_grasp* g, double dt, clothmpc_error* e) noexcept {
    return Call<Model>(s, e, [&](Model& m) {
      ExpectGrasp(g, "step");
      if (!(dt > 0.0) || !std::isfinite(dt)) throw Error("step: dt_s = " + Number(dt) + " s; expected a finite number > 0");
      m.Step(*g, dt);
    });
  };
  v.set_external_force = [](clothmpc_instance* s, const double* f, uint32_t n, clothmpc_error* e) noexcept {
    return Call<Model>(s, e, [&](Model& m) {
      CheckLength(n, 3 * static_cast<size_t>(m.num_nodes()), "set_external_force");
      m.SetExternalForce(f);
    });
  };
  v.get_params = &GetParams<Model>;
  v.set_params = &SetParams<Model>;
  v.param_name = &ParamName<Model>;
  v.get_linear = [](clothmpc_instance* s, clothmpc_linear_model* out, clothmpc_error* e) noexcept {
    return Call<Model>(s, e, [&](Model& m) {
      ExpectRoom(out, "get_linear", "the linear model struct");
      m.GetLinear(*out);
      const size_t ns = 6 * static_cast<size_t>(m.num_nodes());
      ExpectFinite(out->A, ns * ns, "get_linear", "A");
      ExpectFinite(out->B, ns * 6, "get_linear", "B");
      ExpectFinite(out->f, ns, "get_linear", "f");
      ExpectFinite(out->C, 6 * ns, "get_linear", "C");
    });
  };
  if constexpr (kTakesNodeMass<T>) {
    v.set_node_mass = [](clothmpc_instance* s, const double* kg, uint32_t n, clothmpc_error* e) noexcept {
      return Call<Model>(s, e, [&](Model& m) {
        CheckLength(n, static_cast<size_t>(m.num_nodes()), "set_node_mass");
        m.SetNodeMass(kg);
      });
    };
  }
  if constexpr (kSetsState<T>) {
    v.set_state = [](clothmpc_instance* s, const double* x, uint32_t n, clothmpc_error* e) noexcept {
      return Call<Model>(s, e, [&](Model& m) {
        CheckLength(n, 6 * static_cast<size_t>(m.num_nodes()), "set_state");
        m.SetState(x);
      });
    };
  }
  return v;
}

// --- solver ------------------------------------------------------------------------------------

template <class T>
clothmpc_solver_vtable MakeSolverVtable() {
  auto v = NewVtable<clothmpc_solver_vtable, Solver, T>();
  v.solve = [](clothmpc_instance* s, const clothmpc_problem* p, clothmpc_solution* out,
               clothmpc_error* e) noexcept {
    return Call<Solver>(s, e, [&](Solver& solver) {
      if (p == nullptr || out == nullptr) throw Error(std::string(PluginNameOf<T>()) + ": solve: NULL problem or solution.");
      solver.Solve(*p, *out, std::string(PluginNameOf<T>()) + ": ");
    });
  };
  return v;
}

// --- observer ----------------------------------------------------------------------------------

template <class T>
clothmpc_observer_vtable MakeObserverVtable() {
  auto v = NewVtable<clothmpc_observer_vtable, Observer, T>();
  v.get_info = [](clothmpc_instance* s, clothmpc_observer_info* info, clothmpc_error* e) noexcept {
    return Call<Observer>(s, e, [&](Observer& o) {
      const clothmpc_observer_info mine = o.Info();
      if (mine.role != CLOTHMPC_OBSERVER_FILTER && mine.role != CLOTHMPC_OBSERVER_ESTIMATOR) {
        throw Error("get_info: the plug-in reported role " + std::to_string(mine.role) +
                    "; expected 1 (filter) or 2 (estimator)");
      }
      Hand(mine, info, "get_info", "the info struct");
    });
  };
  v.reset = [](clothmpc_instance* s, const double* x, uint32_t n, int32_t rows, int32_t cols,
               double t, clothmpc_error* e) noexcept {
    return Call<Observer>(s, e, [&](Observer& o) {
      CheckLength(n, 6 * static_cast<size_t>(rows) * cols, "reset");
      o.Reset(x, rows, cols, t);
    });
  };
  v.predict = [](clothmpc_instance* s, const clothmpc_grasp* g, double t, clothmpc_error* e) noexcept {
    return Call<Observer>(s, e, [&](Observer& o) {
      ExpectGrasp(g, "predict");
      o.Predict(*g, t);
    });
  };
  v.correct = [](clothmpc_instance* s, const clothmpc_measurement* m, double t,
                 clothmpc_measurement* filtered, int32_t* outcome, clothmpc_error* e) noexcept {
    return Call<Observer>(s, e, [&](Observer& o) {
      const int result = o.Correct(*m, t, filtered);
      if (result < CLOTHMPC_FEEDBACK_PASSED || result > CLOTHMPC_FEEDBACK_INVALID) {
        throw Error("correct: the plug-in returned outcome " + std::to_string(result) +
                    "; expected 0..4 (clothmpc_feedback_outcome)");
      }
      *outcome = result;
    });
  };
  // An estimate may turn non-finite (a diverged backup model): the host counts and skips it.
  v.get_estimate = [](clothmpc_instance* s, double* x, uint32_t n, clothmpc_error* e) noexcept {
    return Call<Observer>(s, e, [&](Observer& o) { o.GetEstimate(x, n); });
  };
  return v;
}

// --- robot -------------------------------------------------------------------------------------

template <class T>
clothmpc_robot_vtable MakeRobotVtable() {
  auto v = NewVtable<clothmpc_robot_vtable, Robot, T>();
  v.reset = [](clothmpc_instance* s, const clothmpc_robot_command* c, clothmpc_error* e) noexcept {
    return Call<Robot>(s, e, [&](Robot& r) { r.Reset(*c); });
  };
  v.command = [](clothmpc_instance* s, const clothmpc_robot_command* c, clothmpc_error* e) noexcept {
    return Call<Robot>(s, e, [&](Robot& r) { r.Command(*c); });
  };
  v.advance = [](clothmpc_instance* s, double dt, clothmpc_error* e) noexcept {
    return Call<Robot>(s, e, [&](Robot& r) { r.Advance(dt); });
  };
  v.get_state = [](clothmpc_instance* s, clothmpc_robot_state* out, clothmpc_error* e) noexcept {
    return Call<Robot>(s, e, [&](Robot& r) {
      const clothmpc_robot_state mine = r.State();
      ExpectFinite(mine.X_WT.p_W, 3, "get_state", "X_WT.p_W");
      ExpectFinite(mine.X_WT.q_xyzw, 4, "get_state", "X_WT.q_xyzw");
      if (!FiniteGrasp(mine.grasp)) throw Error("get_state: the plug-in returned a grasp that is not finite");
      Hand(mine, out, "get_state", "the robot state struct");
    });
  };
  return v;
}

// --- sensor ------------------------------------------------------------------------------------

template <class T>
clothmpc_sensor_vtable MakeSensorVtable() {
  auto v = NewVtable<clothmpc_sensor_vtable, Sensor, T>();
  v.get_info = [](clothmpc_instance* s, clothmpc_sensor_info* info, clothmpc_error* e) noexcept {
    return Call<Sensor>(s, e, [&](Sensor& sensor) { Hand(sensor.Info(), info, "get_info", "the info struct"); });
  };
  v.sense = [](clothmpc_instance* s, const clothmpc_cloth_view* truth, const clothmpc_pose* X,
               clothmpc_error* e) noexcept {
    return Call<Sensor>(s, e, [&](Sensor& sensor) { sensor.Sense(*truth, X); });
  };
  // A delivered mesh may hold NaN (a missing depth, a corrupt frame): the host's vision chain and
  // observer judge it. What the adapter checks is that it fits the host's buffers and says what it is.
  v.poll = [](clothmpc_instance* s, double t, clothmpc_measurement* out, int32_t* available,
              clothmpc_error* e) noexcept {
    return Call<Sensor>(s, e, [&](Sensor& sensor) {
      const bool got = sensor.Poll(t, *out);
      if (got) {
        const long long nodes = static_cast<long long>(out->n_rows) * out->n_cols;
        // 0 x 0 is a frame in which the camera saw no cloth (blocked): the host counts it.
        if (out->n_rows < 0 || out->n_cols < 0 || nodes > out->capacity_nodes) {
          throw Error("poll: the plug-in delivered a mesh of " + std::to_string(out->n_rows) + " x " +
                      std::to_string(out->n_cols) + " nodes into buffers of " +
                      std::to_string(out->capacity_nodes) + " nodes");
        }
        if (out->frame < CLOTHMPC_FRAME_WORLD || out->frame > CLOTHMPC_FRAME_CAMERA_RAW) {
          throw Error("poll: the plug-in delivered frame " + std::to_string(out->frame) +
                      "; expected 0..2 (clothmpc_frame)");
        }
        ExpectFinite(&out->capture_time_s, 1, "poll", "capture_time_s");
        ExpectFinite(&out->delivery_time_s, 1, "poll", "delivery_time_s");
      }
      *available = got ? 1 : 0;
    });
  };
  return v;
}

// --- effect ------------------------------------------------------------------------------------

template <class T>
clothmpc_effect_vtable MakeEffectVtable() {
  auto v = NewVtable<clothmpc_effect_vtable, Effect, T>();
  v.get_info = [](clothmpc_instance* s, clothmpc_effect_info* info, clothmpc_error* e) noexcept {
    return Call<Effect>(s, e, [&](Effect& fx) {
      clothmpc_effect_info mine{};
      mine.hooks = fx.hooks();
      mine.num_params = static_cast<int32_t>(fx.ParamNames().size());
      Hand(mine, info, "get_info", "the info struct");
    });
  };
  // The effects' outputs are pure functions of finite inputs: a non-finite output from a finite
  // input is the plug-in's fault and is named; a non-finite input passes through as it came.
  v.force = [](clothmpc_instance* s, const clothmpc_cloth_view* c, double* f, uint32_t n,
               clothmpc_error* e) noexcept {
    return Call<Effect>(s, e, [&](Effect& fx) {
      CheckLength(n, 3 * static_cast<size_t>(c->n_rows) * c->n_cols, "force");
      const bool finite_in = FiniteView(*c) && AllFinite(f, n);
      fx.Force(*c, f);
      if (finite_in) ExpectFinite(f, n, "force", "force_N");
    });
  };
  v.transform_grasp = [](clothmpc_instance* s, const clothmpc_grasp* in, double t, clothmpc_grasp* out,
                         clothmpc_error* e) noexcept {
    return Call<Effect>(s, e, [&](Effect& fx) {
      fx.TransformGrasp(*in, t, *out);
      if (FiniteGrasp(*in) && !FiniteGrasp(*out)) {
        throw Error("transform_grasp: the plug-in returned a grasp that is not finite for a finite command");
      }
    });
  };
  v.transform_output = [](clothmpc_instance* s, const clothmpc_cloth_view* c, double* obs, uint32_t n,
                          clothmpc_error* e) noexcept {
    return Call<Effect>(s, e, [&](Effect& fx) {
      CheckLength(n, 6 * static_cast<size_t>(c->n_rows) * c->n_cols, "transform_output");
      fx.TransformOutput(*c, obs);
      if (FiniteView(*c)) ExpectFinite(obs, n, "transform_output", "observed");
    });
  };
  v.get_params = &GetParams<Effect>;
  v.set_params = &SetParams<Effect>;
  v.param_name = &ParamName<Effect>;
  v.reset = [](clothmpc_instance* s, const clothmpc_cloth_view* c, clothmpc_error* e) noexcept {
    return Call<Effect>(s, e, [&](Effect& fx) {
      if (c == nullptr || c->state == nullptr || c->n_rows < 2 || c->n_cols < 2) {
        throw Error("reset: expected the initial state of a mesh of at least 2 x 2 nodes");
      }
      fx.Reset(*c);
    });
  };
  v.node_mass = [](clothmpc_instance* s, int32_t rows, int32_t cols, double* kg, uint32_t n,
                   clothmpc_error* e) noexcept {
    return Call<Effect>(s, e, [&](Effect& fx) {
      CheckLength(n, static_cast<size_t>(rows) * cols, "node_mass");
      fx.NodeMass(rows, cols, kg);
      ExpectFinite(kg, n, "node_mass", "extra_kg");
    });
  };
  return v;
}

}  // namespace clothmpc::sdk::detail

// One macro per kind. SCHEMA is the JSON schema text of the component entry (docs/plugin-guide.md).
#define CLOTHMPC_EXPORT_PLUGIN_(KIND_ENUM, VTABLE_T, MAKER, CLASS, NAME, VERSION, SUMMARY, SCHEMA)    \
  extern "C" CLOTHMPC_ABI_EXPORT const clothmpc_plugin_descriptor* clothmpc_plugin_entry(void) {    \
    ::clothmpc::sdk::detail::PluginNameOf<CLASS>() = NAME;                                         \
    static const VTABLE_T vtable = ::clothmpc::sdk::detail::MAKER<CLASS>();                        \
    static const clothmpc_plugin_descriptor descriptor = {                                         \
        sizeof(clothmpc_plugin_descriptor), CLOTHMPC_ABI_MAJOR, CLOTHMPC_ABI_MINOR, KIND_ENUM,      \
        NAME, VERSION, SUMMARY, SCHEMA, &vtable};                                                  \
    return &descriptor;                                                                            \
  }

#define CLOTHMPC_EXPORT_MODEL(CLASS, NAME, VERSION, SUMMARY, SCHEMA) \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_MODEL, clothmpc_model_vtable, MakeModelVtable, CLASS, NAME, VERSION, SUMMARY, SCHEMA)
#define CLOTHMPC_EXPORT_SOLVER(CLASS, NAME, VERSION, SUMMARY, SCHEMA) \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_SOLVER, clothmpc_solver_vtable, MakeSolverVtable, CLASS, NAME, VERSION, SUMMARY, SCHEMA)
#define CLOTHMPC_EXPORT_OBSERVER(CLASS, NAME, VERSION, SUMMARY, SCHEMA) \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_OBSERVER, clothmpc_observer_vtable, MakeObserverVtable, CLASS, NAME, VERSION, SUMMARY, SCHEMA)
#define CLOTHMPC_EXPORT_ROBOT(CLASS, NAME, VERSION, SUMMARY, SCHEMA) \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_ROBOT, clothmpc_robot_vtable, MakeRobotVtable, CLASS, NAME, VERSION, SUMMARY, SCHEMA)
#define CLOTHMPC_EXPORT_SENSOR(CLASS, NAME, VERSION, SUMMARY, SCHEMA) \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_SENSOR, clothmpc_sensor_vtable, MakeSensorVtable, CLASS, NAME, VERSION, SUMMARY, SCHEMA)
#define CLOTHMPC_EXPORT_EFFECT(CLASS, NAME, VERSION, SUMMARY, SCHEMA) \
  CLOTHMPC_EXPORT_PLUGIN_(CLOTHMPC_KIND_EFFECT, clothmpc_effect_vtable, MakeEffectVtable, CLASS, NAME, VERSION, SUMMARY, SCHEMA)

#endif  // CLOTHMPC_SDK_ADAPTERS_H_
