// The experiment as typed sections: what the host reads of a validated config, in SI units.
//
// One design rule (docs/architecture.md, "The typed experiment"): the schema
// (experiment_schema.cc) is the one place of every default and every range. The validator fills
// the defaults into the document; ParseExperimentSpec then reads the filled document and writes
// no default and no range of its own: a key the schema should have filled and did not is an
// internal error, not a value made up here. Nothing else in the host reads the document; the
// resolved document is only written out (the run folder's config.resolved.json).
#ifndef CLOTHMPC_RUNNER_EXPERIMENT_SPEC_H_
#define CLOTHMPC_RUNNER_EXPERIMENT_SPEC_H_

#include <cstdint>
#include <filesystem>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/config/config.h"
#include "clothmpc/mpc/controller.h"

namespace clothmpc::runner {

/// /reference: the trajectory and how it is aligned and held.
struct ReferenceSpec {
  enum class Trajectory { kNone, kNumbered, kFile };  ///< kNone: a replay's relaxed config
  Trajectory kind = Trajectory::kNone;
  int number = 0;                ///< kNumbered: trajN
  std::filesystem::path file;    ///< kFile: resolved against the folder of the file that set it
  nlohmann::json trajectory_as_given;  ///< N or the path as written (null: none), for messages and records
  std::string source;            ///< "auto", "project" or "data_pack" (a numbered trajectory)
  int lead_steps = 0;            ///< /reference/alignment: matlab = 1 (docs/method.md §2.2), cpp = 0
  double extra_hold_s = 0;
};

/// /controller/state_bounds: the paper's state set X.
struct StateBoundsSpec {
  bool enabled = false;
  Eigen::Vector3d position_min_m = Eigen::Vector3d::Zero(), position_max_m = Eigen::Vector3d::Zero();
  double speed_max_m_per_s = 0;  ///< 0 = none
};

/// /controller/workspace: the host guard's box (null = none; min below max is checked here).
struct WorkspaceSpec {
  bool enabled = false;
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero(), max_m = Eigen::Vector3d::Zero();
  std::string text;  ///< the value as written, for messages
};

/// /controller: the MPC of the paper (Sec. III) and the host's timing around it.
struct ControllerSpec {
  double ts_s = 0;               ///< T_s; the host owns it (host_step.h)
  bool ts_s_stated = false;      ///< the config (not the schema's default) gives /controller/ts_s
  int horizon_steps = 0;         ///< H_p
  mpc::Vec6 q = mpc::Vec6::Zero();  ///< per corner axis [xL xR yL yR zL zR] (a scalar on all six)
  mpc::Vec6 r = mpc::Vec6::Zero();  ///< R: Q 10^kappa when /controller/kappa is set (structure W3)
  bool kappa_set = false;
  mpc::Penalty penalty = mpc::Penalty::kDeltaU;
  mpc::AdaptiveQ adaptive_q = mpc::AdaptiveQ::kOff;
  double max_step_m = 0;
  WorkspaceSpec workspace;
  mpc::Parametrisation parametrisation = mpc::Parametrisation::kCorners;
  bool rigid_link = true;
  double link_tolerance_m2 = 0;
  StateBoundsSpec state_bounds;
  mpc::WarmStart warm_start = mpc::WarmStart::kShifted;
  double timeout_s = 0;          ///< 0 = T_s H_p / 4 (the paper)
  bool time_align_sequences = false;
  double solve_time_s = 0;       ///< deterministic clock: the modelled solve time (0 = waited for)
  double tcp_offset_m = 0;       ///< Δh of eq. (2_localoffset)
};

/// /vision: the host's vision chain (docs/method.md §2.5).
struct VisionSpec {
  enum class CameraPose { kCalibrate, kDefault, kGiven };
  CameraPose camera_pose = CameraPose::kCalibrate;
  Eigen::Matrix4d T_WC_given = Eigen::Matrix4d::Identity();  ///< kGiven
  nlohmann::json camera_pose_as_given;  ///< echoed into kpis.json's vision record
  double calibration_duration_s = 0;
  double calibration_gate = 0;
  bool calibration_orthonormalise = true;
  bool offset_along_cloth_z = false;  ///< the 9 cm TCP shift along the cloth's up axis, not camera y
};

/// /disturbances/wind: a uniform wind on the cloth. It acts as the SOM's effect/wind entry,
/// appended to /som/effects before validation (LoadAndValidate); here as given, for the
/// commands that read a run's windows (`clothmpc report`).
struct WindSpec {
  Eigen::Vector3d velocity_m_per_s = Eigen::Vector3d::Zero();
  double t_start_s = 0, t_end_s = 0;
  double drag_coefficient = 0;
  double air_density_kg_per_m3 = 0;
};

/// /disturbances (paper Sec. V-E). Camera blocks, pushes and the wind are handed to the sensor,
/// the robot and the SOM entries before validation (LoadAndValidate), whose schemas check them: here the lists
/// as given (arrays), for the commands that read a run's windows (`clothmpc report`).
struct DisturbancesSpec {
  nlohmann::json camera_block = nlohmann::json::array(), push = nlohmann::json::array();
  WindSpec wind;
  Eigen::Vector3d observer_offset_m = Eigen::Vector3d::Zero();
};

/// /output: where and what a run writes.
struct OutputSpec {
  enum class Progress { kAuto, kOn, kOff };
  std::string dir;  ///< "" = runs/<config name> (or --out)
  Progress progress = Progress::kAuto;
  bool rosbag = false;
  int mesh_every_steps = 0;  ///< mesh_log.json every this many steps; 0 = none (docs/viewer.md)
};

/// The plug-in entries, as the plug-ins take them (their own schemas validated them; the ABI
/// hands an entry to its plug-in as JSON). Null where the config has none.
struct ComponentsSpec {
  nlohmann::json com, som, bsom, solver, observer, robot, sensor;
  /// The entry at "/com", "/som", "/bsom", "/solver", "/observer", "/robot" or "/sensor".
  /// @throws InputError for any other pointer.
  const nlohmann::json& At(const std::string& pointer) const;
};

/// Everything the host reads of an experiment config.
struct ExperimentSpec {
  std::filesystem::path config_path;  ///< the file the config was loaded from
  std::string description;
  uint64_t seed = 0;
  bool wall_clock = false;  ///< /clock = "wall"
  ReferenceSpec reference;
  ControllerSpec controller;
  VisionSpec vision;
  DisturbancesSpec disturbances;
  OutputSpec output;
  ComponentsSpec components;
};

/// The one parse of a validated, defaults-filled config document (LoadAndValidate's).
/// @throws InputError for a combination the schema cannot state (a tcp_pose controller without
///         the rigid link, a workspace whose min is not below its max, ...), naming the pointer.
/// @throws RuntimeError when a key the schema fills is missing (the document was not validated).
ExperimentSpec ParseExperimentSpec(const config::Document& doc);

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_EXPERIMENT_SPEC_H_
