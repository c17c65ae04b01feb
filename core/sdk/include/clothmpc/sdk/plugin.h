// Header-only C++ adapter over the C ABI in abi.h: write a plug-in as a C++ class, export it
// with one macro. Everything here is inline and compiled into the plug-in, so no C++ symbol
// crosses the boundary (plug-ins build with -fvisibility=hidden).
#ifndef CLOTHMPC_SDK_PLUGIN_H_
#define CLOTHMPC_SDK_PLUGIN_H_

#include <algorithm>
#include <cstring>
#include <sstream>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/abi.h"
#include "clothmpc/sdk/error.h"

namespace clothmpc::sdk {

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
  /// that takes them overrides this: the adapter then fills set_node_mass (otherwise it stays
  /// NULL and the host refuses a mass effect on the model with a clear message).
  virtual void SetNodeMass(const double* /*extra_kg*/) {
    throw Error("this model cannot take extra node masses");
  }
  /// Sets positions and velocities (6N, world) and keeps the rest geometry of the last Reset
  /// (ABI 1.4): a state estimate, not a new cloth. A model that can overrides this: the adapter
  /// then fills set_state (otherwise it stays NULL and the host falls back to, or refuses in
  /// favour of, reset with a message).
  virtual void SetState(const double* /*state*/) {
    throw Error("this model cannot set its state without a reset");
  }
};

/// Solves the condensed MPC problem (see clothmpc_problem). Override DoSolve; the entry is
/// Solve, which checks what the host handed over before and what DoSolve wrote after.
class Solver {
 public:
  virtual ~Solver() = default;
  /// Checks the problem and the solution buffers (ProblemView::CheckUsable; eval_hess_lag only
  /// when NeedsHessian()), runs DoSolve, then checks its result: a status in range and a
  /// non-negative iteration count (otherwise Error), and finite w and objective for a status
  /// that claims a usable point (otherwise the status becomes CLOTHMPC_SOLVE_NUMERICAL).
  /// `who` prefixes every message ("solver/ipopt: ").
  void Solve(const clothmpc_problem& problem, clothmpc_solution& solution, const std::string& who = "");
  /// Whether DoSolve evaluates the Lagrangian Hessian (then the host must provide it).
  virtual bool NeedsHessian() const { return true; }

 protected:
  /// The solve itself, on a problem Solve has checked.
  virtual void DoSolve(const clothmpc_problem& problem, clothmpc_solution& solution) = 0;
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
};

}  // namespace clothmpc::sdk

#include "clothmpc/sdk/problem_view.h"
#include "clothmpc/sdk/adapters.h"

#endif  // CLOTHMPC_SDK_PLUGIN_H_
