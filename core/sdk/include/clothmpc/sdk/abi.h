/* clothmpc plug-in ABI, version 1.
 *
 * This is the only thing that crosses the boundary between the clothmpc host and a plug-in
 * shared library. It is plain C: fixed-width integers, double, borrowed UTF-8 strings,
 * pointer + length arrays, opaque handles and plain structs that start with their size.
 * No C++ type, exception or JSON object ever crosses. Configuration crosses as JSON text.
 *
 * Rules (see the docs/plugin-guide.md):
 *  - A plug-in exports exactly one symbol, `clothmpc_plugin_entry`, returning a pointer to a
 *    constant descriptor that lives as long as the library.
 *  - Within ABI major 1, structs and vtables only grow at their end; every struct starts with
 *    `struct_size` so that either side can tell what the other knows. The rule for what each
 *    side may assume (required and optional vtable entries, the room of out structs) is in
 *    compat.h.
 *  - Lifetimes: the descriptor and its strings live as long as the library is loaded; the string
 *    param_name returns lives until the next param_name call on the same instance or its
 *    destruction; error messages are written into the host's buffer.
 *  - Every function that can fail returns a clothmpc_status and, on failure, writes a one-line
 *    message into the host-owned clothmpc_error buffer. Functions never throw.
 *  - Each object is destroyed by the library that created it (vtable->destroy).
 *
 * Conventions for all arrays (see docs/architecture.md "Frames and units"):
 *  - SI units: metres, seconds, newtons, kilograms.
 *  - World frame W = robot base, z up, right-handed.
 *  - A cloth state of an n_rows x n_cols mesh (N nodes) is 6N doubles
 *    [px(0..N-1); py(..); pz(..); vx(..); vy(..); vz(..)], node k = r*n_cols + c,
 *    r counted from the bottom edge, c from the left. Lower corners: 0 and n_cols-1;
 *    grasped upper corners: N-n_cols (left) and N-1 (right).
 *  - Dense matrices are column-major unless a field says otherwise.
 */
#ifndef CLOTHMPC_SDK_ABI_H_
#define CLOTHMPC_SDK_ABI_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CLOTHMPC_ABI_MAJOR 1
/* Minor versions: 1.1 added CLOTHMPC_FRAME_CAMERA_RAW; 1.2 made the effect kind usable
 * (clothmpc_effect_vtable grew `reset`, `force` adds into the host's sum); 1.3 added extra
 * node mass with its inertia (clothmpc_model_vtable grew the optional `set_node_mass`,
 * clothmpc_effect_vtable `node_mass` for the CLOTHMPC_EFFECT_MASS hook); 1.4 added the optional
 * model `set_state` (a state estimate without a new rest shape). A 1.2 plug-in still loads: the
 * host uses a later entry only when the vtable's struct_size covers it and it is not NULL. */
#define CLOTHMPC_ABI_MINOR 4

/** The symbol every plug-in exports. */
#define CLOTHMPC_ENTRY_SYMBOL "clothmpc_plugin_entry"

#if defined(__GNUC__)
#define CLOTHMPC_ABI_EXPORT __attribute__((visibility("default")))
#else
#define CLOTHMPC_ABI_EXPORT
#endif

typedef int32_t clothmpc_status;
#define CLOTHMPC_OK 0
#define CLOTHMPC_ERROR 1

/** Plug-in kinds. The numeric values are part of the ABI. */
typedef enum clothmpc_kind {
  CLOTHMPC_KIND_MODEL = 1,    /**< a cloth model: COM, B-SOM or SOM */
  CLOTHMPC_KIND_SOLVER = 2,   /**< solves the MPC open-loop problem */
  CLOTHMPC_KIND_OBSERVER = 3, /**< measurement filters and state estimators */
  CLOTHMPC_KIND_ROBOT = 4,    /**< takes TCP commands, reports the actual TCP and grasp */
  CLOTHMPC_KIND_SENSOR = 5,   /**< turns the cloth into timestamped measurements */
  CLOTHMPC_KIND_EFFECT = 6    /**< a physical effect that augments a model */
} clothmpc_kind;

/** Host-owned buffer that receives a one-line, NUL-terminated error message. */
typedef struct clothmpc_error {
  char* message;
  uint32_t capacity;
} clothmpc_error;

/** Opaque instance handle; only the library that created it knows its type. */
typedef struct clothmpc_instance clothmpc_instance;

/* ---------------------------------------------------------------------------------------------
 * Plain value types shared by several kinds.
 * ------------------------------------------------------------------------------------------- */

/** Positions of the two grasped (upper) corners in world frame [m]. */
typedef struct clothmpc_grasp {
  uint32_t struct_size;
  double left_W[3];
  double right_W[3];
} clothmpc_grasp;

/** A rigid pose in world frame: position [m] and unit quaternion (x, y, z, w; ROS order). */
typedef struct clothmpc_pose {
  uint32_t struct_size;
  double p_W[3];
  double q_xyzw[4];
} clothmpc_pose;

/** A borrowed view of a full cloth state (6N doubles, world frame, canonical order). */
typedef struct clothmpc_cloth_view {
  uint32_t struct_size;
  int32_t n_rows;
  int32_t n_cols;
  const double* state; /**< 6N entries */
  double t_s;          /**< simulation or wall time of the state */
} clothmpc_cloth_view;

typedef enum clothmpc_frame {
  CLOTHMPC_FRAME_WORLD = 0,
  CLOTHMPC_FRAME_CAMERA = 1, /**< optical: x right, y down, z depth; canonical node order */
  /** What a vision node publishes (docs/method.md §2.5): camera optical frame, the node's own
   *  order (column-major over the image, see docs/simulation.md), NaN where depth is missing, no
   *  velocities. The host's vision chain reorders, fills, calibrates and changes the base. */
  CLOTHMPC_FRAME_CAMERA_RAW = 2
} clothmpc_frame;

/** A measured mesh. Buffers are owned by whoever fills the struct (documented per call). */
typedef struct clothmpc_measurement {
  uint32_t struct_size;
  double capture_time_s;  /**< when the cloth looked like this (image acquisition) */
  double delivery_time_s; /**< when the measurement reached the host */
  int32_t n_rows;
  int32_t n_cols;
  int32_t frame;         /**< clothmpc_frame */
  int32_t has_velocity;  /**< 1 if velocities is filled */
  double* positions;     /**< 3N: [x..; y..; z..], canonical order */
  double* velocities;    /**< 3N or unused */
  uint32_t capacity_nodes; /**< how many nodes the buffers hold (set by the buffer owner) */
} clothmpc_measurement;

/** Services the host offers a plug-in during create (for example to build a nested model). */
typedef struct clothmpc_host_api {
  uint32_t struct_size;
  void* host;
  /** Creates an instance of another plug-in from a component entry (JSON text with "plugin").
   *  On success *vtable points at the plug-in's vtable of the requested kind. */
  clothmpc_status (*create_component)(void* host, int32_t kind, const char* entry_json,
                                      const void** vtable, clothmpc_instance** instance,
                                      clothmpc_error* error);
  /** Destroys an instance created by create_component. */
  void (*destroy_component)(void* host, const void* vtable, clothmpc_instance* instance);
} clothmpc_host_api;

/** Every vtable starts with this header. */
#define CLOTHMPC_VTABLE_HEADER                                                                \
  uint32_t struct_size;                                                                       \
  /** Creates an instance. config_json: the component entry with every default filled;     \
   *  context_json: {"ts_s", "seed", "role", "data_dir", "config_dir", ...}. NULL on error. */ \
  clothmpc_instance* (*create)(const char* config_json, const char* context_json,             \
                               const clothmpc_host_api* host, clothmpc_error* error);         \
  void (*destroy)(clothmpc_instance * self)

typedef struct clothmpc_vtable_header {
  CLOTHMPC_VTABLE_HEADER;
} clothmpc_vtable_header;

/* ---------------------------------------------------------------------------------------------
 * model: a cloth model (linear COM / B-SOM, nonlinear SOM).
 * ------------------------------------------------------------------------------------------- */

typedef struct clothmpc_model_info {
  uint32_t struct_size;
  int32_t n_rows;
  int32_t n_cols;
  int32_t is_linear;  /**< 1: get_linear is available */
  int32_t num_params; /**< length of the learnable parameter vector */
  double ts_s;        /**< the step the model was configured for */
} clothmpc_model_info;

/** Host-owned buffers for a linear model x+ = A x + B u + ts_s * f, y = C x, in the local
 *  cloth frame (paper Sec. III-A; docs/method.md §1.4). u is the displacement of the two upper
 *  corners during one step, ordered [xL, xR, yL, yR, zL, zR]; y = [xL, xR, yL, yR, zL, zR] of
 *  the lower corners. Sizes: A 6N x 6N, B 6N x 6, f 6N, C 6 x 6N (column-major). */
typedef struct clothmpc_linear_model {
  uint32_t struct_size;
  double* A;
  double* B;
  double* f;
  double* C;
  double ts_s;
} clothmpc_linear_model;

typedef struct clothmpc_model_vtable {
  CLOTHMPC_VTABLE_HEADER;
  clothmpc_status (*get_info)(clothmpc_instance* self, clothmpc_model_info* info,
                              clothmpc_error* error);
  /** Sets the full state (6N, world). Linear models also take their rest shape from it. */
  clothmpc_status (*reset)(clothmpc_instance* self, const double* state, uint32_t length,
                           clothmpc_error* error);
  clothmpc_status (*get_state)(clothmpc_instance* self, double* state, uint32_t length,
                               clothmpc_error* error);
  /** Advances dt_s with the grasped corners moving to `grasp` (absolute, world) by the end. */
  clothmpc_status (*step)(clothmpc_instance* self, const clothmpc_grasp* grasp, double dt_s,
                          clothmpc_error* error);
  /** External nodal forces [N] (3N, world) held constant over the next step; effects use it. */
  clothmpc_status (*set_external_force)(clothmpc_instance* self, const double* force_N,
                                        uint32_t length, clothmpc_error* error);
  clothmpc_status (*get_params)(clothmpc_instance* self, double* values, uint32_t length,
                                clothmpc_error* error);
  clothmpc_status (*set_params)(clothmpc_instance* self, const double* values, uint32_t length,
                                clothmpc_error* error);
  /** Name of learnable parameter `index` (with unit suffix); NULL when out of range. */
  const char* (*param_name)(clothmpc_instance* self, uint32_t index);
  /** Fills the linear matrices; NULL for nonlinear models. */
  clothmpc_status (*get_linear)(clothmpc_instance* self, clothmpc_linear_model* out,
                                clothmpc_error* error);
  /* --- ABI 1.3 (optional: NULL, or beyond struct_size, when the model cannot) --- */
  /** Extra point masses [kg] (N, canonical order) on top of the model's own, with their weight
   *  and their inertia (a hem, a sewn-in weight): they stay until set again, across reset. */
  clothmpc_status (*set_node_mass)(clothmpc_instance* self, const double* extra_kg,
                                   uint32_t length, clothmpc_error* error);
  /* --- ABI 1.4 (optional: NULL, or beyond struct_size, when the model cannot) --- */
  /** Sets positions and velocities (6N, world, canonical order) and keeps everything `reset`
   *  derived from its state: rest lengths, rest shape, node areas. A state estimate (the MPC's
   *  x_{k|k} of the paper's OOP, a vision frame) is not a new cloth; `reset` would make the estimate's
   *  shape the cloth's rest shape. Clears a pending external force. */
  clothmpc_status (*set_state)(clothmpc_instance* self, const double* state, uint32_t length,
                               clothmpc_error* error);
} clothmpc_model_vtable;

/* ---------------------------------------------------------------------------------------------
 * solver: the MPC open-loop problem, condensed (only the inputs are variables).
 *   min f(w)  s.t.  var_lb <= w <= var_ub,  con_lb <= g(w) <= con_ub
 * The host evaluates everything through callbacks with exact derivatives.
 * ------------------------------------------------------------------------------------------- */

typedef enum clothmpc_solve_status {
  CLOTHMPC_SOLVE_OPTIMAL = 0,
  CLOTHMPC_SOLVE_ACCEPTABLE = 1, /**< converged to a looser tolerance */
  CLOTHMPC_SOLVE_MAX_ITER = 2,
  CLOTHMPC_SOLVE_TIME_LIMIT = 3,
  CLOTHMPC_SOLVE_INFEASIBLE = 4,
  CLOTHMPC_SOLVE_NUMERICAL = 5,
  CLOTHMPC_SOLVE_CANCELLED = 6,
  CLOTHMPC_SOLVE_FAILED = 7
} clothmpc_solve_status;

/** Problem structure flags (hints a structure-exploiting solver may use). */
#define CLOTHMPC_PROBLEM_HESSIAN_CONSTANT 0x1u /**< objective Hessian does not depend on w */
#define CLOTHMPC_PROBLEM_GROUP_SEPARABLE 0x2u  /**< Lagrangian Hessian is block-diagonal by group */
#define CLOTHMPC_PROBLEM_CONSTRAINTS_QUADRATIC 0x4u /**< each g_i is quadratic in w */

typedef struct clothmpc_problem {
  uint32_t struct_size;
  int32_t num_vars;
  int32_t num_constraints;
  const double* var_lb; /**< num_vars; -HUGE_VAL for none */
  const double* var_ub;
  const double* con_lb; /**< num_constraints */
  const double* con_ub;
  const double* initial_guess;       /**< num_vars (the warm start) */
  const double* initial_multipliers; /**< num_constraints or NULL */
  /** Group (e.g. Cartesian axis) of each variable, num_vars entries, or NULL. */
  const int32_t* var_group;
  int32_t num_groups;
  uint32_t flags;
  double time_limit_s; /**< <= 0: none */
  void* user;
  /** All callbacks return 0 on success. */
  int32_t (*eval_f)(void* user, const double* w, double* f);
  int32_t (*eval_grad_f)(void* user, const double* w, double* grad);
  int32_t (*eval_g)(void* user, const double* w, double* g);
  /** Dense Jacobian, row-major num_constraints x num_vars. */
  int32_t (*eval_jac_g)(void* user, const double* w, double* jac);
  /** Dense Hessian of obj_factor*f + sum lambda_i g_i, full symmetric, column-major. */
  int32_t (*eval_hess_lag)(void* user, const double* w, double obj_factor, const double* lambda,
                           double* hess);
  /** Returns nonzero when the host wants the solve abandoned (hard time limit). */
  int32_t (*should_stop)(void* user);
} clothmpc_problem;

typedef struct clothmpc_solution {
  uint32_t struct_size;
  double* w;          /**< host-owned, num_vars */
  double* multipliers; /**< host-owned, num_constraints (may be NULL) */
  int32_t status;     /**< clothmpc_solve_status */
  int32_t iterations;
  double objective;
  double max_constraint_violation;
  double solve_time_s; /**< wall time inside the solver */
} clothmpc_solution;

typedef struct clothmpc_solver_vtable {
  CLOTHMPC_VTABLE_HEADER;
  /** Solves `problem`; returns CLOTHMPC_ERROR only for misuse or internal failure (a
   *  non-converged solve is a status, not an error). Called from one thread at a time. */
  clothmpc_status (*solve)(clothmpc_instance* self, const clothmpc_problem* problem,
                           clothmpc_solution* solution, clothmpc_error* error);
} clothmpc_solver_vtable;

/* ---------------------------------------------------------------------------------------------
 * observer: filters (measurement -> filtered measurement) and estimators (B-SOM).
 * ------------------------------------------------------------------------------------------- */

typedef enum clothmpc_observer_role {
  CLOTHMPC_OBSERVER_FILTER = 1,   /**< correct() writes a filtered measurement */
  CLOTHMPC_OBSERVER_ESTIMATOR = 2 /**< holds a state estimate */
} clothmpc_observer_role;

typedef enum clothmpc_feedback_outcome {
  CLOTHMPC_FEEDBACK_PASSED = 0,   /**< filters: passed on (filtered) */
  CLOTHMPC_FEEDBACK_ACCEPTED = 1, /**< estimators: blended into the state */
  CLOTHMPC_FEEDBACK_LATE = 2,     /**< discarded: older than the delay limit */
  CLOTHMPC_FEEDBACK_FAR = 3,      /**< discarded: too far from the estimate */
  CLOTHMPC_FEEDBACK_INVALID = 4   /**< discarded: NaN, wrong size, ... */
} clothmpc_feedback_outcome;

typedef struct clothmpc_observer_info {
  uint32_t struct_size;
  int32_t role;   /**< clothmpc_observer_role */
  int32_t n_rows; /**< size of the estimate (estimators); 0 = same as the input */
  int32_t n_cols;
} clothmpc_observer_info;

typedef struct clothmpc_observer_vtable {
  CLOTHMPC_VTABLE_HEADER;
  clothmpc_status (*get_info)(clothmpc_instance* self, clothmpc_observer_info* info,
                              clothmpc_error* error);
  /** Initial state estimate (6N, world) at time t_s. */
  clothmpc_status (*reset)(clothmpc_instance* self, const double* state, uint32_t length,
                           int32_t n_rows, int32_t n_cols, double t_s, clothmpc_error* error);
  /** One control step passed; `applied` is the grasp commanded for it (absolute, world). */
  clothmpc_status (*predict)(clothmpc_instance* self, const clothmpc_grasp* applied, double t_s,
                             clothmpc_error* error);
  /** Feeds one measurement at host time t_now_s. Filters write `filtered` (host buffers). */
  clothmpc_status (*correct)(clothmpc_instance* self, const clothmpc_measurement* measurement,
                             double t_now_s, clothmpc_measurement* filtered, int32_t* outcome,
                             clothmpc_error* error);
  /** Writes the current estimate (6N at the estimate's size). */
  clothmpc_status (*get_estimate)(clothmpc_instance* self, double* state, uint32_t length,
                                  clothmpc_error* error);
} clothmpc_observer_vtable;

/* ---------------------------------------------------------------------------------------------
 * robot: takes the desired TCP pose (and the corner command it came from), reports the actual.
 * ------------------------------------------------------------------------------------------- */

typedef struct clothmpc_robot_command {
  uint32_t struct_size;
  clothmpc_pose X_WT;     /**< desired TCP pose (eq. 2_localoffset) */
  clothmpc_grasp grasp;   /**< the corner command the pose encodes */
  double t_s;
} clothmpc_robot_command;

typedef struct clothmpc_robot_state {
  uint32_t struct_size;
  clothmpc_pose X_WT;   /**< actual TCP pose */
  clothmpc_grasp grasp; /**< actual positions of the grasped corners */
  double joints_rad[7];
  int32_t num_joints;
  int32_t stale;        /**< 1 when the backend's feedback is older than its timeout */
  int32_t clipped_total; /**< commands clipped so far (workspace / velocity) */
  double t_s;
} clothmpc_robot_state;

typedef struct clothmpc_robot_vtable {
  CLOTHMPC_VTABLE_HEADER;
  clothmpc_status (*reset)(clothmpc_instance* self, const clothmpc_robot_command* initial,
                           clothmpc_error* error);
  clothmpc_status (*command)(clothmpc_instance* self, const clothmpc_robot_command* command,
                             clothmpc_error* error);
  /** Lets dt_s pass (simulated dynamics, or wait/poll on a real robot). */
  clothmpc_status (*advance)(clothmpc_instance* self, double dt_s, clothmpc_error* error);
  clothmpc_status (*get_state)(clothmpc_instance* self, clothmpc_robot_state* state,
                               clothmpc_error* error);
} clothmpc_robot_vtable;

/* ---------------------------------------------------------------------------------------------
 * sensor: sees the true cloth (in simulation) and delivers measurements later.
 * ------------------------------------------------------------------------------------------- */

typedef struct clothmpc_sensor_info {
  uint32_t struct_size;
  int32_t n_rows; /**< size of the delivered meshes; 0 = same as the cloth */
  int32_t n_cols;
  int32_t frame;  /**< clothmpc_frame of the delivered positions */
} clothmpc_sensor_info;

typedef struct clothmpc_sensor_vtable {
  CLOTHMPC_VTABLE_HEADER;
  clothmpc_status (*get_info)(clothmpc_instance* self, clothmpc_sensor_info* info,
                              clothmpc_error* error);
  /** The cloth (and TCP) at time truth->t_s; the sensor decides whether it captures. */
  clothmpc_status (*sense)(clothmpc_instance* self, const clothmpc_cloth_view* truth,
                           const clothmpc_pose* X_WT, clothmpc_error* error);
  /** Moves the next measurement with delivery_time_s <= t_now_s into `out` (host buffers);
   *  *available = 0 when there is none. */
  clothmpc_status (*poll)(clothmpc_instance* self, double t_now_s, clothmpc_measurement* out,
                          int32_t* available, clothmpc_error* error);
} clothmpc_sensor_vtable;

/* ---------------------------------------------------------------------------------------------
 * effect: a physical effect that augments any model (the discrepancy workflow, docs/models.md
 * "Effects"). The host wraps a model entry that carries "effects": [...] so that every step
 *   u' = transform_grasp of the effects in order (actuation: delay, gripper compliance),
 *   F  = the host's own external force + the sum of the effects' force (drag, bending, ...),
 *   the model steps with u' and F (through its set_external_force),
 *   x' = transform_output of the effects in order (sensing: latency)
 * and the wrapped model's parameters are the model's followed by each effect's.
 * create() gets the model's context plus "n_rows", "n_cols" (the model's mesh), "ts_s" (the
 * model's step), "cloth_width_m" and "cloth_mass_kg" (0 when the host does not know them).
 * The host calls only the hooks named in clothmpc_effect_info.hooks. All times are the
 * wrapped model's: 0 at reset, + dt_s per step.
 * ------------------------------------------------------------------------------------------- */

#define CLOTHMPC_EFFECT_FORCE 0x1u  /**< adds nodal forces */
#define CLOTHMPC_EFFECT_GRASP 0x2u  /**< transforms the commanded grasp (actuation) */
#define CLOTHMPC_EFFECT_OUTPUT 0x4u /**< transforms the observed state (sensing) */
#define CLOTHMPC_EFFECT_MASS 0x8u   /**< adds point masses with inertia (ABI 1.3; the model must
                                         have set_node_mass) */

typedef struct clothmpc_effect_info {
  uint32_t struct_size;
  uint32_t hooks; /**< CLOTHMPC_EFFECT_* bits */
  int32_t num_params;
} clothmpc_effect_info;

typedef struct clothmpc_effect_vtable {
  CLOTHMPC_VTABLE_HEADER;
  clothmpc_status (*get_info)(clothmpc_instance* self, clothmpc_effect_info* info,
                              clothmpc_error* error);
  /** Adds the effect's nodal forces [N] (3N, world) for the true state `cloth` (at the start
   *  of the step, time cloth->t_s) into force_N, which holds the sum so far. A pure function
   *  of the state: the host may also evaluate it elsewhere (to linearise it for a linear
   *  model's matrices). */
  clothmpc_status (*force)(clothmpc_instance* self, const clothmpc_cloth_view* cloth,
                           double* force_N, uint32_t length, clothmpc_error* error);
  /** Writes the grasp the model gets for the commanded grasp whose corners are to be reached
   *  at time t_s (the end of the step). Called once per step. */
  clothmpc_status (*transform_grasp)(clothmpc_instance* self, const clothmpc_grasp* commanded,
                                     double t_s, clothmpc_grasp* applied, clothmpc_error* error);
  /** Writes the state the model reports (6N) for the state `cloth` at time cloth->t_s (after
   *  reset and after each step, once). */
  clothmpc_status (*transform_output)(clothmpc_instance* self, const clothmpc_cloth_view* cloth,
                                      double* observed, uint32_t length, clothmpc_error* error);
  clothmpc_status (*get_params)(clothmpc_instance* self, double* values, uint32_t length,
                                clothmpc_error* error);
  clothmpc_status (*set_params)(clothmpc_instance* self, const double* values, uint32_t length,
                                clothmpc_error* error);
  /** Name of parameter `index` with its unit suffix (e.g. "delay_s"); NULL when out of range. */
  const char* (*param_name)(clothmpc_instance* self, uint32_t index);
  /* --- ABI 1.2 --- */
  /** Starts over from the model's initial state `initial` (6N, world, canonical order, t_s 0):
   *  the effect takes its rest geometry from it and forgets every history. */
  clothmpc_status (*reset)(clothmpc_instance* self, const clothmpc_cloth_view* initial,
                           clothmpc_error* error);
  /* --- ABI 1.3 (required only with the CLOTHMPC_EFFECT_MASS hook) --- */
  /** Adds the effect's extra point masses [kg] (N, canonical order, for its current
   *  parameters) into extra_kg, which holds the sum so far. */
  clothmpc_status (*node_mass)(clothmpc_instance* self, int32_t n_rows, int32_t n_cols,
                               double* extra_kg, uint32_t length, clothmpc_error* error);
} clothmpc_effect_vtable;

/* ---------------------------------------------------------------------------------------------
 * The descriptor.
 * ------------------------------------------------------------------------------------------- */

typedef struct clothmpc_plugin_descriptor {
  uint32_t struct_size;
  uint16_t abi_major;
  uint16_t abi_minor;
  int32_t kind;          /**< clothmpc_kind */
  const char* name;      /**< "kind/name", e.g. "solver/ipopt" */
  const char* version;   /**< semantic version of the plug-in */
  const char* summary;   /**< one line for `clothmpc plugins` */
  const char* params_schema_json; /**< JSON schema of the component entry (docs/plugin-guide.md) */
  const void* vtable;    /**< the kind's vtable; starts with clothmpc_vtable_header */
} clothmpc_plugin_descriptor;

typedef const clothmpc_plugin_descriptor* (*clothmpc_plugin_entry_fn)(void);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* CLOTHMPC_SDK_ABI_H_ */
