// The host's own schema: the fixed paths of the config contract (docs/configuration.md), one
// function per section of the config.
#include "clothmpc/runner/experiment.h"

namespace clothmpc::runner {
namespace {
using nlohmann::json;

// The run as a whole: its description, the plug-in folders, the seed and the clock.
json RunSection() {
  return json::parse(R"json({
    "description": {"type": "string", "default": "", "description": "free text"},
    "plugin_path": {"type": "array", "items": {"type": "string"}, "default": [],
      "description": "extra plug-in folders, searched after the binary's folder and $CLOTHMPC_PLUGIN_PATH"},
    "seed": {"type": "integer", "minimum": 0, "default": 0,
      "description": "seed of every random generator (noise, sensors); components get derived seeds"},
    "clock": {"enum": ["deterministic", "wall"], "default": "deterministic",
      "description": "deterministic: every solve is waited for, runs are reproducible; wall: the optimiser runs on its own thread against the real clock, as on the robot"}
  })json");
}

// /reference: the trajectory and how it is aligned and held (docs/method.md §2.2).
json ReferenceSection() {
  return json::parse(R"json({
    "reference": {"type": "object", "default": {}, "required": ["trajectory"], "properties": {
      "trajectory": {"type": ["integer", "string"],
        "description": "a number N (configs/trajectories/trajN.json or the data pack's ref_N{L,R}.csv) or the path of a clothmpc-trajectory/1 file"},
      "source": {"enum": ["auto", "project", "data_pack"], "default": "auto",
        "description": "where a numbered trajectory is taken from; auto = the project's file first"},
      "alignment": {"enum": ["cpp", "matlab"], "default": "cpp",
        "description": "cpp: y_1 is compared with r_{k+1} (mpc_rt_node); matlab: a one-sample lead, y_1 with r_{k+2} (docs/method.md §2.2)"},
      "extra_hold_s": {"type": "number", "minimum": 0, "default": 0.0, "unit": "s",
        "description": "time to keep running on the last reference row"}
    }}
  })json");
}

// The plug-in entries (each checked against its plug-in's own schema).
json ComponentSection() {
  return json::parse(R"json({
    "com": {"x-component": "model", "description": "the control-oriented model (linear); may carry \"effects\": [effect entries] (force effects enter its matrices; docs/models.md \"Effects\")"},
    "som": {"x-component": "model", "description": "the plant: the simulation-oriented model (or the linear SOM); may carry \"effects\": [effect entries] (docs/models.md \"Effects\")"},
    "bsom": {"x-component": "model", "description": "the backup model of the observer/bsom; may carry \"effects\": [effect entries] (docs/models.md \"Effects\")"},
    "solver": {"x-component": "solver"},
    "observer": {"x-component": "observer", "default": {"plugin": "observer/none"}},
    "robot": {"x-component": "robot", "default": {"plugin": "robot/ideal"}},
    "sensor": {"x-component": "sensor", "default": {"plugin": "sensor/ideal"}}
  })json");
}

// /controller: the MPC of the paper (Sec. III) and the host's timing around it.
json ControllerSection() {
  return json::parse(R"json({
    "controller": {"type": "object", "default": {}, "properties": {
      "ts_s": {"type": "number", "minimum": 0.001, "maximum": 1, "default": 0.02, "unit": "s",
        "description": "sampling time T_s (at least 1 ms: no model of the project steps finer, the paper uses 10 to 25 ms)"},
      "horizon_steps": {"type": "integer", "minimum": 1, "maximum": 500, "default": 25,
        "description": "prediction horizon H_p"},
      "q": {"type": ["number", "array"], "items": {"type": "number", "minimum": 0}, "minItems": 3, "maxItems": 3,
        "minimum": 0, "default": 1.0,
        "description": "output weight: a scalar (qI, structure W1) or per axis [qx, qy, qz] (W2, W3)"},
      "r": {"type": ["number", "array"], "items": {"type": "number", "minimum": 0}, "minItems": 3, "maxItems": 3,
        "minimum": 0, "default": 0.2,
        "description": "input (or slew-rate) weight: a scalar (rI) or per axis [rx, ry, rz]"},
      "kappa": {"type": ["number", "null"], "default": null,
        "description": "structure W3: R = Q 10^kappa (then r is ignored)"},
      "penalty": {"enum": ["du", "u"], "default": "du",
        "description": "penalise the slew rate Δu (eq. objfun_Du) or the input u"},
      "adaptive_q": {"enum": ["off", "joint", "per_corner"], "default": "off",
        "description": "Q_a of eq. (adaptive_Q): one norm over the 6-vector (MATLAB) or one per corner (C++)"},
      "max_step_m": {"type": "number", "exclusiveMinimum": 0, "default": 0.01, "unit": "m",
        "description": "box bound on each corner displacement per step (ubound)"},
      "workspace": {"type": ["object", "null"], "default": null, "required": ["min_m", "max_m"],
        "description": "a world box every commanded corner stays in, whatever the solver returns (the host's guard: the step is shortened at the boundary); null = none",
        "properties": {
          "min_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "unit": "m"},
          "max_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "unit": "m"}
        }},
      "parametrisation": {"enum": ["corners", "tcp_pose"], "default": "corners",
        "description": "corners: the paper's per-step corner displacements (link as an equality); tcp_pose: centre displacement + yaw/pitch turn per step, the link holds by construction (needs rigid_link)"},
      "rigid_link": {"type": "boolean", "default": true,
        "description": "single arm: ||p_UR - p_UL||^2 = L^2 at every predicted step (eq. optprob_onearm); false = two arms"},
      "link_tolerance_m2": {"type": "number", "minimum": 0, "default": 0.0, "unit": "m^2",
        "description": "gbound: the link holds within ±this"},
      "state_bounds": {"type": "object", "default": {}, "properties": {
        "enabled": {"type": "boolean", "default": false, "description": "impose the paper's state set X"},
        "position_min_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
          "default": [-2.0, -2.0, -2.0], "unit": "m", "description": "world box, every COM node"},
        "position_max_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
          "default": [2.0, 2.0, 2.0], "unit": "m"},
        "speed_max_m_per_s": {"type": "number", "minimum": 0, "default": 0.0, "unit": "m/s",
          "description": "bound on each local velocity component; 0 = none"}
      }},
      "warm_start": {"enum": ["shifted", "reference"], "default": "shifted",
        "description": "shifted: the previous solution shifted by one step; reference: the authors' guess (reference increments)"},
      "timeout_s": {"type": "number", "minimum": 0, "default": 0.0, "unit": "s",
        "description": "hard limit of one solve in wall-clock mode; 0 = T_s H_p / 4 as the paper"},
      "time_align_sequences": {"type": "boolean", "default": false,
        "description": "play a late sequence from the element of the current step instead of from its first (the authors play it from the first)"},
      "solve_time_s": {"type": "number", "minimum": 0, "maximum": 10, "default": 0.0, "unit": "s",
        "description": "deterministic clock: the time one solve is taken to last on the robot's computer (its sequence plays from the first step at or after it, the optimiser takes the newest request when free, a solve at or past the hard limit is dropped); 0 = every solve is waited for and played at once"},
      "tcp_offset_m": {"type": "number", "default": 0.09, "unit": "m",
        "description": "Δh of eq. (2_localoffset): the rigid piece between the TCP and the corner line"}
    }}
  })json");
}

// /vision: the host's vision chain (docs/method.md §2.5).
json VisionSection() {
  return json::parse(R"json({
    "vision": {"type": "object", "default": {}, "description": "the host's vision chain (core/vision, docs/method.md §2.5), used when the sensor delivers camera-frame meshes", "properties": {
      "camera_pose": {"type": ["string", "object"], "default": "calibrate",
        "description": "calibrate: estimate T_WC before the run as the authors' calibration node; default: the authors' fallback T_RC; or {position_m, rotation_rows}",
        "properties": {
          "position_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "unit": "m"},
          "rotation_rows": {"type": "array", "minItems": 3, "maxItems": 3, "items": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}}
        }, "required": ["position_m", "rotation_rows"]},
      "calibration": {"type": "object", "default": {}, "properties": {
        "duration_s": {"type": "number", "exclusiveMinimum": 0, "maximum": 120, "default": 2.0, "unit": "s",
          "description": "how long the camera looks at the hanging cloth before the run (the authors: ~20 s at 20 Hz; 2 s at the vision node's 10 Hz = 20 samples)"},
        "gate": {"type": "number", "exclusiveMinimum": 0, "default": 0.025,
          "description": "a sample is averaged in only if (Σ|T - T_i|)/12 < gate (the authors' calibration node)"},
        "orthonormalise": {"type": "boolean", "default": true,
          "description": "project the mean rotation onto the nearest rotation before inverting (false = the authors' T_C^W exactly)"},
        "offset_axis": {"enum": ["camera_y", "cloth_z"], "default": "camera_y",
          "description": "the 9 cm TCP shift along camera y (the authors'; exact for a level camera) or along the cloth's up axis"}
      }}
    }}
  })json");
}

// /disturbances: the paper's Sec. V-E and more (docs/simulation.md "Disturbances").
json DisturbancesSection() {
  return json::parse(R"json({
    "disturbances": {"type": "object", "default": {},
      "description": "the paper's disturbances (Sec. V-E) and more; each is handed to the component that models it (docs/simulation.md \"Disturbances\")",
      "properties": {
        "camera_block": {"type": "array", "default": [],
          "description": "occluders between camera and cloth, appended to /sensor/occluders (needs a sensor that models them: sensor/rgbd_sim)",
          "items": {"type": "object", "additionalProperties": true}},
        "push": {"type": "array", "default": [],
          "description": "pushes on the arm (kind joint) or on the rigid piece (kind tcp), appended to /robot/pushes (needs robot/wam_sim)",
          "items": {"type": "object", "additionalProperties": true}},
        "wind": {"type": "object", "default": {}, "description": "a uniform wind on the cloth in [t_start_s, t_end_s): pressure drag along the cloth normal with the velocity relative to the air, F_i = -½ ρ C_d a_i |v_n| v_n n_i, v_n = (v_i - w)·n_i; handed to the SOM as an effect/wind entry appended to /som/effects",
          "properties": {
            "velocity_m_per_s": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "default": [0.0, 0.0, 0.0], "unit": "m/s", "description": "wind velocity (world)"},
            "t_start_s": {"type": "number", "minimum": 0, "default": 0.0, "unit": "s"},
            "t_end_s": {"type": "number", "minimum": 0, "default": 1e9, "unit": "s"},
            "drag_coefficient": {"type": "number", "minimum": 0, "default": 1.2, "description": "C_d of a flat plate"},
            "air_density_kg_per_m3": {"type": "number", "minimum": 0, "default": 1.2, "unit": "kg/m^3"}
          }},
        "observer_offset_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "default": [0.0, 0.0, 0.0], "unit": "m",
          "description": "initial offset of the observer's estimate (every node), e.g. a B-SOM that does not start where the cloth is"}
      }}
  })json");
}

// /output: where and what a run writes.
json OutputSection() {
  return json::parse(R"json({
    "output": {"type": "object", "default": {}, "properties": {
      "dir": {"type": "string", "default": "", "description": "run folder; --out overrides; default runs/<config name>"},
      "progress": {"enum": ["auto", "on", "off"], "default": "auto",
        "description": "progress line on stderr (auto: when stderr is a terminal)"},
      "rosbag": {"type": "boolean", "default": false,
        "description": "also write run.bag: a ROS 1 bag with the authors' topics (u_TCP, the Cartesian goal, the measured TCP, joint states, the raw camera mesh, state_SOM, the camera pose; docs/ros.md)"},
      "mesh_every_steps": {"type": "integer", "minimum": 0, "default": 0, "unit": "steps",
        "description": "also write mesh_log.json (for clothmpc view): the SOM's nodes and the observer's estimate every this many control steps, and every vision mesh as the observer received it with its capture time; 0 = none (log.csv and kpis.json are the same either way; docs/viewer.md)"}
    }}
  })json");
}

}  // namespace

const json& ExperimentSchema() {
  static const json schema = [] {
    json s = {{"type", "object"}, {"properties", json::object()}, {"required", {"reference", "com", "som", "solver"}}};
    for (const json& section : {RunSection(), ReferenceSection(), ComponentSection(), ControllerSection(), VisionSection(),
                                DisturbancesSection(), OutputSection()}) {
      s["properties"].update(section);
    }
    return s;
  }();
  return schema;
}

}  // namespace clothmpc::runner
