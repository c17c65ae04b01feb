// The SDK's adapters and the compatibility rule (compat.h): what every plug-in's vtable checks
// before and after the author's code, the out-struct rule in both directions, the optional
// entries an override turns on, and the lifetime of param_name's strings.
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "clothmpc/sdk/plugin.h"

namespace clothmpc::sdk {
namespace {

using ::testing::HasSubstr;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Errors {
  char text[512] = {0};
  clothmpc_error error{text, sizeof(text)};
  clothmpc_error* get() {
    text[0] = '\0';
    return &error;
  }
};

template <class Vtable>
clothmpc_instance* Make(const Vtable& v, const char* config = "{}") {
  Errors e;
  clothmpc_instance* self = v.create(config, R"({"ts_s": 0.01})", nullptr, e.get());
  EXPECT_NE(self, nullptr) << e.text;
  return self;
}

// The message of the get_info the adapter refuses on an instance of `config`: the info is
// offered with the room of `Info`.
template <class Info, class Vtable>
std::string RefusedInfo(const Vtable& v, const char* config) {
  clothmpc_instance* self = Make(v, config);
  Errors e;
  Info info{};
  info.struct_size = sizeof(info);
  EXPECT_EQ(v.get_info(self, &info, e.get()), CLOTHMPC_ERROR);
  v.destroy(self);
  return e.text;
}

// --- models ----------------------------------------------------------------------------------

class TinyModel : public Model {
 public:
  TinyModel(const nlohmann::json& config, const Context& context)
      : rows_(config.value("n_rows", 2)),
        params_{config.value("infinite_param", false) ? std::numeric_limits<double>::infinity() : 1.0},
        ts_(context.ts_s) {}
  int n_rows() const override { return rows_; }
  int n_cols() const override { return 2; }
  double ts_s() const override { return ts_; }
  void Reset(const double*) override {}
  void GetState(double* x) const override { std::fill(x, x + 6 * num_nodes(), 0.0); }
  void Step(const clothmpc_grasp&, double) override {}
  std::vector<std::string> ParamNames() const override { return {"k_N_per_m"}; }
  std::vector<double> GetParams() const override { return params_; }

 private:
  int rows_;
  std::vector<double> params_;
  double ts_;
};

class MassModel final : public TinyModel {
 public:
  using TinyModel::TinyModel;
  void SetNodeMass(const double*) override {}
};

TEST(Adapters, AnOverrideIsWhatTurnsAnOptionalEntryOn) {
  const clothmpc_model_vtable plain = detail::MakeModelVtable<TinyModel>();
  const clothmpc_model_vtable mass = detail::MakeModelVtable<MassModel>();
  EXPECT_EQ(plain.set_node_mass, nullptr);
  EXPECT_EQ(plain.set_state, nullptr);
  EXPECT_NE(mass.set_node_mass, nullptr);
  EXPECT_EQ(mass.set_state, nullptr);
  EXPECT_TRUE(CLOTHMPC_HAS_ENTRY(&mass, clothmpc_model_vtable, set_node_mass));
  // A vtable that ends before the entry does not have it, whatever the memory beyond holds.
  clothmpc_model_vtable short_one = mass;
  short_one.struct_size = offsetof(clothmpc_model_vtable, set_node_mass);
  EXPECT_FALSE(CLOTHMPC_HAS_ENTRY(&short_one, clothmpc_model_vtable, set_node_mass));
}

TEST(Adapters, OutStructsAreFilledAsFarAsTheCallerHasRoom) {
  const clothmpc_model_vtable v = detail::MakeModelVtable<TinyModel>();
  clothmpc_instance* self = Make(v);
  Errors e;
  // A newer host with a larger info struct: the plug-in writes its own size and says so; the
  // bytes past it stay as the host left them.
  struct Larger {
    clothmpc_model_info info;
    double later_field;
  } larger;
  std::memset(&larger, 0, sizeof larger);
  larger.info.struct_size = sizeof larger;
  larger.later_field = 42.0;
  ASSERT_EQ(v.get_info(self, &larger.info, e.get()), CLOTHMPC_OK) << e.text;
  EXPECT_EQ(larger.info.struct_size, sizeof(clothmpc_model_info));
  EXPECT_EQ(larger.info.n_rows, 2);
  EXPECT_EQ(larger.info.num_params, 1);
  EXPECT_EQ(larger.later_field, 42.0);
  // A caller with less room than the struct has had since 1.0 misuses the ABI.
  clothmpc_model_info small{};
  small.struct_size = sizeof(small) - 8;
  EXPECT_EQ(v.get_info(self, &small, e.get()), CLOTHMPC_ERROR);
  EXPECT_EQ(std::string(e.text), "get_info: the info struct of " + std::to_string(sizeof(small) - 8) +
                                     " bytes, expected at least " + std::to_string(sizeof(small)) +
                                     " (set struct_size to the struct's size)");
  v.destroy(self);
}

TEST(Adapters, AModelsReportsAreChecked) {
  const clothmpc_model_vtable v = detail::MakeModelVtable<TinyModel>();
  EXPECT_EQ(RefusedInfo<clothmpc_model_info>(v, R"({"n_rows": 1})"),
            "get_info: the plug-in reported a mesh of 1 x 2 nodes; expected at least 2 x 2");

  Errors e;
  clothmpc_instance* self = Make(v, R"({"infinite_param": true})");
  double p = 0;
  EXPECT_EQ(v.get_params(self, &p, 1, e.get()), CLOTHMPC_ERROR);
  EXPECT_STREQ(e.text, "get_params: the plug-in returned values[0] = inf; expected a finite number");
  const clothmpc_grasp nan_grasp{sizeof(clothmpc_grasp), {kNaN, 0, 0}, {0, 0, 0}};
  EXPECT_EQ(v.step(self, &nan_grasp, 0.01, e.get()), CLOTHMPC_ERROR);
  EXPECT_STREQ(e.text, "step: the grasp is not finite");
  const clothmpc_grasp unsized{0, {0, 0, 0}, {0.3, 0, 0}};
  EXPECT_EQ(v.step(self, &unsized, 0.01, e.get()), CLOTHMPC_ERROR);
  EXPECT_EQ(std::string(e.text), "step: grasp struct_size = 0, expected >= " + std::to_string(sizeof(clothmpc_grasp)));
  const clothmpc_grasp grasp{sizeof(clothmpc_grasp), {0, 0, 0}, {0.3, 0, 0}};
  EXPECT_EQ(v.step(self, &grasp, 0.0, e.get()), CLOTHMPC_ERROR);
  EXPECT_STREQ(e.text, "step: dt_s = 0 s; expected a finite number > 0");
  double x[24];
  EXPECT_EQ(v.get_state(self, x, 23, e.get()), CLOTHMPC_ERROR);
  EXPECT_STREQ(e.text, "get_state: buffer of 23 doubles, expected 24");
  v.destroy(self);
}

TEST(Adapters, ParamNamesLiveUntilTheNextCall) {
  const clothmpc_model_vtable v = detail::MakeModelVtable<TinyModel>();
  clothmpc_instance* self = Make(v);
  const char* name = v.param_name(self, 0);
  ASSERT_NE(name, nullptr);
  EXPECT_STREQ(name, "k_N_per_m");
  EXPECT_EQ(v.param_name(self, 1), nullptr);
  EXPECT_EQ(v.param_name(nullptr, 0), nullptr);
  v.destroy(self);
}

// --- solvers ---------------------------------------------------------------------------------

class ScriptedSolver final : public Solver {
 public:
  ScriptedSolver(const nlohmann::json& config, const Context&)
      : status_(config.value("status", 0)), iterations_(config.value("iterations", 1)),
        nan_(config.value("nan", false)) {}
  bool NeedsHessian() const override { return false; }

 protected:
  void DoSolve(const clothmpc_problem& p, clothmpc_solution& s) override {
    for (int i = 0; i < p.num_vars; ++i) s.w[i] = nan_ ? kNaN : 0.0;
    s.status = status_;
    s.iterations = iterations_;
    s.objective = 0.0;
  }

 private:
  int status_, iterations_;
  bool nan_;
};

struct OneVariable {
  double lb = -1, ub = 1, guess = 0, w = 0;
  clothmpc_problem problem{};
  clothmpc_solution solution{};
  OneVariable() {
    problem.struct_size = sizeof(problem);
    problem.num_vars = 1;
    problem.var_lb = &lb;
    problem.var_ub = &ub;
    problem.initial_guess = &guess;
    problem.eval_f = [](void*, const double* w, double* f) -> int32_t {
      *f = w[0] * w[0];
      return 0;
    };
    problem.eval_grad_f = [](void*, const double* w, double* g) -> int32_t {
      g[0] = 2 * w[0];
      return 0;
    };
    solution.struct_size = sizeof(solution);
    solution.w = &w;
  }
};

struct Solved {
  clothmpc_status rc;
  int32_t status;
  std::string message;
};

Solved SolveWith(const char* config, OneVariable q = {}) {
  detail::PluginNameOf<ScriptedSolver>() = "solver/scripted";
  const clothmpc_solver_vtable v = detail::MakeSolverVtable<ScriptedSolver>();
  clothmpc_instance* self = Make(v, config);
  Errors e;
  const clothmpc_status rc = v.solve(self, &q.problem, &q.solution, e.get());
  v.destroy(self);
  return {rc, q.solution.status, e.text};
}

TEST(Adapters, ASolversResultIsChecked) {
  EXPECT_EQ(SolveWith("{}").rc, CLOTHMPC_OK);
  const Solved out_of_range = SolveWith(R"({"status": 9})");
  EXPECT_EQ(out_of_range.rc, CLOTHMPC_ERROR);
  EXPECT_EQ(out_of_range.message, "solver/scripted: returned status 9; expected 0..7 (clothmpc_solve_status).");
  EXPECT_EQ(SolveWith(R"({"iterations": -1})").message, "solver/scripted: returned -1 iterations; expected >= 0.");
  // A NaN claimed as a success is a numerical failure (a status the host handles), not an error.
  const Solved nan = SolveWith(R"({"nan": true})");
  EXPECT_EQ(nan.rc, CLOTHMPC_OK);
  EXPECT_EQ(nan.status, CLOTHMPC_SOLVE_NUMERICAL);
  // A failure status keeps its NaN: nothing claims the point is usable.
  EXPECT_EQ(SolveWith(R"({"nan": true, "status": 4})").status, CLOTHMPC_SOLVE_INFEASIBLE);
}

TEST(Adapters, TheHostsProblemIsCheckedBeforeTheSolverRuns) {
  OneVariable crossed;
  crossed.lb = 2;
  const Solved out = SolveWith("{}", crossed);
  EXPECT_EQ(out.rc, CLOTHMPC_ERROR);
  EXPECT_EQ(out.message, "solver/scripted: var_lb[0] = 2 > var_ub[0] = 1.");
}

// --- observers, robots, sensors, effects -----------------------------------------------------

class BadObserver final : public Observer {
 public:
  BadObserver(const nlohmann::json& config, const Context&) : role_(config.value("role", 1)) {}
  clothmpc_observer_info Info() const override { return {sizeof(clothmpc_observer_info), role_, 0, 0}; }
  void Reset(const double*, int, int, double) override {}
  int Correct(const clothmpc_measurement&, double, clothmpc_measurement*) override { return 7; }
  void GetEstimate(double*, size_t) const override {}

 private:
  int role_;
};

TEST(Adapters, AnObserversOutcomeAndRoleAreInRange) {
  const clothmpc_observer_vtable v = detail::MakeObserverVtable<BadObserver>();
  EXPECT_EQ(RefusedInfo<clothmpc_observer_info>(v, R"({"role": 3})"),
            "get_info: the plug-in reported role 3; expected 1 (filter) or 2 (estimator)");
  Errors e;
  clothmpc_instance* self = Make(v);  // role 1: the outcome is checked on its own
  clothmpc_measurement m{};
  int32_t outcome = -1;
  EXPECT_EQ(v.correct(self, &m, 0.0, nullptr, &outcome, e.get()), CLOTHMPC_ERROR);
  EXPECT_STREQ(e.text, "correct: the plug-in returned outcome 7; expected 0..4 (clothmpc_feedback_outcome)");
  EXPECT_EQ(outcome, -1) << "nothing written on a violation";
  v.destroy(self);
}

class NanRobot final : public Robot {
 public:
  NanRobot(const nlohmann::json&, const Context&) {}
  void Reset(const clothmpc_robot_command&) override {}
  void Command(const clothmpc_robot_command&) override {}
  void Advance(double) override {}
  clothmpc_robot_state State() const override {
    clothmpc_robot_state s{};
    s.X_WT.q_xyzw[3] = 1;
    s.X_WT.p_W[2] = kNaN;
    return s;
  }
};

TEST(Adapters, ARobotReportsAFiniteState) {
  const clothmpc_robot_vtable v = detail::MakeRobotVtable<NanRobot>();
  Errors e;
  clothmpc_instance* self = Make(v);
  clothmpc_robot_state s{};
  s.struct_size = sizeof(s);
  EXPECT_EQ(v.get_state(self, &s, e.get()), CLOTHMPC_ERROR);
  EXPECT_STREQ(e.text, "get_state: the plug-in returned X_WT.p_W[2] = nan; expected a finite number");
  v.destroy(self);
}

// Delivers a mesh of n x n nodes (config "n"), whatever the host's buffers hold.
class ScriptedSensor final : public Sensor {
 public:
  ScriptedSensor(const nlohmann::json& config, const Context&) : n_(config.value("n", 5)) {}
  clothmpc_sensor_info Info() const override { return {sizeof(clothmpc_sensor_info), 0, 0, 0}; }
  void Sense(const clothmpc_cloth_view&, const clothmpc_pose*) override {}
  bool Poll(double, clothmpc_measurement& out) override {
    out.n_rows = n_;
    out.n_cols = n_;
    return true;
  }

 private:
  int n_;
};

struct Polled {
  clothmpc_status rc;
  int32_t available;
  std::string message;
};

Polled PollOnce(const char* config) {
  const clothmpc_sensor_vtable v = detail::MakeSensorVtable<ScriptedSensor>();
  Errors e;
  clothmpc_instance* self = Make(v, config);
  clothmpc_measurement m{};
  m.struct_size = sizeof(m);
  m.capacity_nodes = 16;
  int32_t available = 0;
  const clothmpc_status rc = v.poll(self, 0.0, &m, &available, e.get());
  v.destroy(self);
  return {rc, available, e.text};
}

TEST(Adapters, ASensorsMeshFitsTheHostsBuffers) {
  const Polled too_big = PollOnce(R"({"n": 5})");
  EXPECT_EQ(too_big.rc, CLOTHMPC_ERROR);
  EXPECT_EQ(too_big.message, "poll: the plug-in delivered a mesh of 5 x 5 nodes into buffers of 16 nodes");
  EXPECT_EQ(too_big.available, 0);
  // A camera that saw no cloth (blocked) delivers a 0 x 0 frame: a measurement, not misuse.
  const Polled blind = PollOnce(R"({"n": 0})");
  EXPECT_EQ(blind.rc, CLOTHMPC_OK) << blind.message;
  EXPECT_EQ(blind.available, 1);
}

class NanForce final : public Effect {
 public:
  NanForce(const nlohmann::json&, const Context&) {}
  uint32_t hooks() const override { return CLOTHMPC_EFFECT_FORCE; }
  void Force(const clothmpc_cloth_view&, double* f) override { f[1] = kNaN; }
};

TEST(Adapters, AnEffectsForceIsFiniteForAFiniteState) {
  const clothmpc_effect_vtable v = detail::MakeEffectVtable<NanForce>();
  Errors e;
  clothmpc_instance* self = Make(v);
  std::vector<double> state(24, 0.0), force(12, 0.0);
  const clothmpc_cloth_view cloth{sizeof(clothmpc_cloth_view), 2, 2, state.data(), 0.0};
  EXPECT_EQ(v.force(self, &cloth, force.data(), 12, e.get()), CLOTHMPC_ERROR);
  EXPECT_STREQ(e.text, "force: the plug-in returned force_N[1] = nan; expected a finite number");
  // A state that is already NaN (a diverged model) passes through: the host judges it.
  state[0] = kNaN;
  std::fill(force.begin(), force.end(), 0.0);
  EXPECT_EQ(v.force(self, &cloth, force.data(), 12, e.get()), CLOTHMPC_OK) << e.text;
  v.destroy(self);
}

// --- the rule ----------------------------------------------------------------------------------

TEST(Compat, RequiredSizesAndTheMinorToRebuildAgainst) {
  const compat::VtableLayout effect = compat::LayoutOf(CLOTHMPC_KIND_EFFECT);
  EXPECT_EQ(effect.RequiredSize(), offsetof(clothmpc_effect_vtable, node_mass)) << "node_mass is optional";
  EXPECT_EQ(effect.RebuildMinor(offsetof(clothmpc_effect_vtable, reset)), 2);
  EXPECT_EQ(effect.RebuildMinor(effect.RequiredSize()), 0);
  const compat::VtableLayout model = compat::LayoutOf(CLOTHMPC_KIND_MODEL);
  EXPECT_EQ(model.RequiredSize(), offsetof(clothmpc_model_vtable, set_node_mass));
  EXPECT_EQ(compat::LayoutOf(CLOTHMPC_KIND_SOLVER).RequiredSize(), sizeof(clothmpc_solver_vtable));
  EXPECT_EQ(compat::LayoutOf(99).count, 0u);
  // Every entry of every kind is listed, in order, ending where the vtable ends.
  const size_t sizes[] = {0, sizeof(clothmpc_model_vtable), sizeof(clothmpc_solver_vtable),
                          sizeof(clothmpc_observer_vtable), sizeof(clothmpc_robot_vtable),
                          sizeof(clothmpc_sensor_vtable), sizeof(clothmpc_effect_vtable)};
  for (int kind = CLOTHMPC_KIND_MODEL; kind <= CLOTHMPC_KIND_EFFECT; ++kind) {
    const compat::VtableLayout l = compat::LayoutOf(kind);
    ASSERT_GT(l.count, 2u) << kind;
    EXPECT_EQ(l.entries[0].end, offsetof(clothmpc_vtable_header, create) + sizeof(void*)) << kind;
    for (size_t i = 1; i < l.count; ++i) EXPECT_EQ(l.entries[i].end, l.entries[i - 1].end + sizeof(void*)) << kind;
    EXPECT_EQ(l.entries[l.count - 1].end, sizes[kind]) << kind << ": an entry added to abi.h is missing from compat.h";
  }
}

}  // namespace
}  // namespace clothmpc::sdk
