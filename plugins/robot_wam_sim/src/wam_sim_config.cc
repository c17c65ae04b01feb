#include "wam_sim_config.h"

#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace clothmpc::wam {
namespace {

constexpr const char* kSchema = R"json({
  "type": "object",
  "description": "Simulated 7-DoF Barrett WAM: each command (a desired TCP pose) is clipped to the workspace and TCP speed limits, solved by damped-least-squares IK into joint targets, and tracked by second-order joint servos with velocity and acceleration limits; the grasp is the rigid piece of the actual TCP.",
  "additionalProperties": false,
  "properties": {
    "d7_m": {"type": "number", "minimum": 0, "maximum": 0.5, "default": 0.06, "unit": "m",
             "description": "DH d of joint 7: flange distance from the wrist centre (docs/method.md §9; some sources give 0.0609)"},
    "joint_lower_rad": {"type": "array", "items": {"type": "number"}, "minItems": 7, "maxItems": 7,
                        "default": [-2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0], "unit": "rad",
                        "description": "lower joint limits J1..J7 (docs/method.md §9)"},
    "joint_upper_rad": {"type": "array", "items": {"type": "number"}, "minItems": 7, "maxItems": 7,
                        "default": [2.6, 2.0, 2.8, 3.1, 1.24, 1.6, 3.0], "unit": "rad",
                        "description": "upper joint limits J1..J7 (docs/method.md §9); each above its lower limit"},
    "base_position_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
                        "default": [0, 0, 0], "unit": "m",
                        "description": "position of the robot base (DH frame 0, iri_wam_link_base) in world; default: world = robot base (abi.h)"},
    "base_rpy_rad": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
                     "default": [0, 0, 0], "unit": "rad",
                     "description": "orientation of the robot base in world, roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)"},
    "tool_position_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
                        "default": [0, 0, 0], "unit": "m",
                        "description": "TCP position in the flange frame (DH frame 7); identity: the TCP is the flange, whose axes already follow TcpFromCorners (x = local Y, y = local X, z = down) at the start posture"},
    "tool_rpy_rad": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
                     "default": [0, 0, 0], "unit": "rad",
                     "description": "TCP orientation in the flange frame, roll-pitch-yaw as base_rpy_rad"},
    "rest_posture_rad": {"type": "array", "items": {"type": "number"}, "minItems": 7, "maxItems": 7,
                         "default": [-1.5675, 0.1294, 0.0013, 2.0328, -0.0175, 1.0006, 0.0012], "unit": "rad",
                         "description": "null-space posture target of the IK and the IK seed of reset; default the authors' start posture (docs/method.md §2.3, §9); within the joint limits"},
    "tcp_offset_m": {"type": "number", "minimum": 0, "maximum": 1, "default": 0.09, "unit": "m",
                     "description": "the rigid piece: distance from the TCP down to the grasped corner line (eq. 2_localoffset, Δh)"},
    "width_m": {"type": "number", "minimum": 0, "maximum": 5, "default": 0, "unit": "m",
                "description": "distance between the grasped corners on the rigid piece; 0 = the context's cloth_width_m, else the width of the initial grasp"},
    "natural_frequency_rad_s": {"type": ["number", "array"], "items": {"type": "number", "exclusiveMinimum": 0},
                                "minItems": 7, "maxItems": 7, "exclusiveMinimum": 0, "maximum": 10000,
                                "default": 9.0, "unit": "rad/s",
                                "description": "servo natural frequency ωn, one for all joints or 7; calibrated so that the paper's error-analysis trajectory gives the reported desired-vs-actual TCP RMSE (1.7 cm)"},
    "damping_ratio": {"type": ["number", "array"], "items": {"type": "number", "exclusiveMinimum": 0},
                      "minItems": 7, "maxItems": 7, "exclusiveMinimum": 0, "maximum": 100,
                      "default": 1.0, "unit": "1",
                      "description": "servo damping ratio ζ, one for all joints or 7 (1 = critically damped, no overshoot)"},
    "max_joint_velocity_rad_s": {"type": ["number", "array"], "items": {"type": "number", "exclusiveMinimum": 0},
                                 "minItems": 7, "maxItems": 7, "exclusiveMinimum": 0,
                                 "default": [2.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0], "unit": "rad/s",
                                 "description": "joint velocity limits, one for all joints or 7"},
    "max_joint_acceleration_rad_s2": {"type": ["number", "array"], "items": {"type": "number", "exclusiveMinimum": 0},
                                      "minItems": 7, "maxItems": 7, "exclusiveMinimum": 0,
                                      "default": [10.0, 10.0, 10.0, 10.0, 20.0, 20.0, 20.0], "unit": "rad/s^2",
                                      "description": "joint acceleration (torque) limits of the servo, one for all joints or 7; external pushes add on top"},
    "substep_s": {"type": "number", "exclusiveMinimum": 0, "maximum": 0.1, "default": 0.002, "unit": "s",
                  "description": "internal integration step of the joint servos (semi-implicit Euler)"},
    "command_duration_s": {"type": "number", "minimum": 0, "maximum": 10, "default": 0.01, "unit": "s",
                           "description": "the joint target moves linearly to each new IK solution over this time (the authors' CartesianCommand duration); 0 = a step"},
    "max_tcp_speed_m_s": {"type": "number", "exclusiveMinimum": 0, "maximum": 100, "default": 1.0, "unit": "m/s",
                          "description": "largest TCP speed a command may imply relative to the last command sent (1 m/s = 2 cm per 20 ms step; trajectory 15, the fastest shipped, needs 0.63 m/s); faster commands are scaled down and counted"},
    "max_tcp_angular_speed_rad_s": {"type": "number", "exclusiveMinimum": 0, "maximum": 1000, "default": 2.0, "unit": "rad/s",
                                    "description": "largest TCP rotation rate a command may imply relative to the last command sent; faster commands are slerped down and counted"},
    "workspace": {
      "type": "object", "additionalProperties": false, "default": {},
      "description": "where commanded TCP positions may go (world frame); commands outside are projected in and counted",
      "properties": {
        "min_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
                  "default": [-0.6, -0.85, 0.0], "unit": "m", "description": "lower corner of the box (x, y, z)"},
        "max_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
                  "default": [0.6, -0.1, 0.8], "unit": "m", "description": "upper corner of the box; each above min_m"},
        "max_reach_m": {"type": "number", "exclusiveMinimum": 0, "maximum": 2, "default": 0.85, "unit": "m",
                        "description": "largest distance of the TCP from the shoulder (the base origin); the arm stretched is 0.91 m"}
      }
    },
    "ik": {
      "type": "object", "additionalProperties": false, "default": {},
      "description": "damped-least-squares inverse kinematics (position + orientation), joint clamping, null-space posture and limit-avoidance terms",
      "properties": {
        "position_tolerance_m": {"type": "number", "exclusiveMinimum": 0, "maximum": 0.1, "default": 1e-9, "unit": "m",
                                 "description": "converged when the TCP position error is at most this"},
        "orientation_tolerance_rad": {"type": "number", "exclusiveMinimum": 0, "maximum": 1, "default": 1e-9, "unit": "rad",
                                      "description": "... and the rotation error angle at most this"},
        "max_iterations": {"type": "integer", "minimum": 1, "maximum": 100000, "default": 100,
                           "description": "iteration cap; a pose not reached by then keeps the previous joint target (counted in clipped_total)"},
        "damping": {"type": "number", "minimum": 0, "maximum": 10, "default": 0.001, "unit": "1",
                    "description": "base damping λ0 of the damped pseudo-inverse Jᵀ(JJᵀ + λ²I)⁻¹ with λ² = λ0² + |e|²/2 (e the pose error in m and rad: short steps far from the target, Gauss-Newton near it)"},
        "max_step_rad": {"type": "number", "exclusiveMinimum": 0, "maximum": 10, "default": 0.2, "unit": "rad",
                         "description": "largest change of any joint in one iteration"},
        "nullspace_gain": {"type": "number", "minimum": 0, "maximum": 1, "default": 0.1, "unit": "1",
                           "description": "per-iteration pull toward rest_posture_rad, projected on the kernel of J"},
        "limit_margin_fraction": {"type": "number", "minimum": 0, "maximum": 0.5, "default": 0.05, "unit": "1",
                                  "description": "the limit-avoidance term acts within this share of each joint range from its limits"},
        "limit_gain": {"type": "number", "minimum": 0, "maximum": 1, "default": 0.5, "unit": "1",
                       "description": "per-iteration push out of the limit margin, projected on the kernel of J"}
      }
    },
    "pushes": {
      "type": "array", "default": [],
      "description": "scripted disturbances (paper Sec. V-E), each with a raised-cosine profile on [t_start_s, t_start_s + duration_s], peak at the middle",
      "items": {
        "type": "object", "additionalProperties": false,
        "properties": {
          "kind": {"type": "string", "enum": ["joint", "tcp"],
                   "description": "joint: an external joint acceleration the servos must reject (a human moving the elbow); tcp: the rigid piece pressed and released (an offset of the actual TCP position)"},
          "t_start_s": {"type": "number", "minimum": 0, "unit": "s", "description": "start time"},
          "duration_s": {"type": "number", "exclusiveMinimum": 0, "unit": "s", "description": "length of the pulse"},
          "joint_acceleration_rad_s2": {"type": "array", "items": {"type": "number"}, "minItems": 7, "maxItems": 7, "unit": "rad/s^2",
                                        "description": "kind joint: peak external acceleration of J1..J7"},
          "displacement_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "unit": "m",
                             "description": "kind tcp: peak offset of the actual TCP position (world)"}
        },
        "required": ["kind", "t_start_s", "duration_s"]
      }
    }
  }
})json";

std::string Num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.12g", v);
  return buffer;
}

[[noreturn]] void Fail(const std::string& path, const nlohmann::json& value,
                       const std::string& allowed) {
  throw std::invalid_argument(std::string(kPluginName) + ": " + path + " = " + value.dump() +
                              "; " + allowed);
}

// Reads the keys of one JSON object, rejecting unknown ones.
class ObjectReader {
 public:
  ObjectReader(const nlohmann::json& object, std::string path, std::set<std::string> known)
      : object_(object), path_(std::move(path)), known_(std::move(known)) {
    if (!object_.is_object()) Fail(path_.empty() ? "/" : path_, object_, "expected an object");
    for (auto it = object_.begin(); it != object_.end(); ++it) {
      if (known_.count(it.key()) != 0 || (path_.empty() && it.key() == "plugin")) continue;
      std::string list;
      for (const std::string& k : known_) list += (list.empty() ? "" : ", ") + k;
      Fail(Path(it.key()), it.value(), "unknown key; allowed keys: " + list);
    }
  }

  std::string Path(const std::string& key) const { return path_ + "/" + key; }
  const nlohmann::json* Find(const std::string& key) const {
    const auto it = object_.find(key);
    return it == object_.end() ? nullptr : &*it;
  }
  bool Has(const std::string& key) const { return Find(key) != nullptr; }

  // A number in the range; `lo_open`/`hi_open` make the ends exclusive; ±inf for none.
  double Number(const std::string& key, double fallback, double lo, bool lo_open,
                double hi = HUGE_VAL, bool hi_open = false, const std::string& unit = "") const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    return CheckNumber(Path(key), *v, lo, lo_open, hi, hi_open, unit);
  }

  int Integer(const std::string& key, int fallback, int lo, int hi) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    if (!v->is_number_integer() || v->get<long long>() < lo || v->get<long long>() > hi) {
      Fail(Path(key), *v, "expected an integer in [" + std::to_string(lo) + ", " +
                              std::to_string(hi) + "]");
    }
    return static_cast<int>(v->get<long long>());
  }

  template <int N>
  Eigen::Matrix<double, N, 1> Vector(const std::string& key,
                                     const Eigen::Matrix<double, N, 1>& fallback,
                                     const std::string& unit) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    const std::string allowed =
        "expected an array of " + std::to_string(N) + " finite numbers [" + unit + "]";
    if (!v->is_array() || v->size() != static_cast<size_t>(N)) Fail(Path(key), *v, allowed);
    Eigen::Matrix<double, N, 1> out;
    for (int i = 0; i < N; ++i) {
      const nlohmann::json& x = (*v)[i];
      if (!x.is_number() || !std::isfinite(x.get<double>())) {
        Fail(Path(key) + "/" + std::to_string(i), x, allowed);
      }
      out[i] = x.get<double>();
    }
    return out;
  }

  // One positive number for all joints, or 7.
  Vector7d PerJoint(const std::string& key, const Vector7d& fallback, double hi,
                    const std::string& unit) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    const std::string allowed = "expected a number in (0, " + Num(hi) + "] or an array of 7 [" +
                                unit + "]";
    if (v->is_number()) {
      return Vector7d::Constant(CheckNumber(Path(key), *v, 0, true, hi, false, unit));
    }
    if (!v->is_array() || v->size() != 7) Fail(Path(key), *v, allowed);
    Vector7d out;
    for (int i = 0; i < 7; ++i) {
      out[i] = CheckNumber(Path(key) + "/" + std::to_string(i), (*v)[i], 0, true, hi, false, unit);
    }
    return out;
  }

  static double CheckNumber(const std::string& path, const nlohmann::json& v, double lo,
                            bool lo_open, double hi, bool hi_open, const std::string& unit) {
    std::string allowed;
    if (std::isfinite(hi)) {
      allowed = std::string("expected a number in ") + (lo_open ? "(" : "[") + Num(lo) + ", " +
                Num(hi) + (hi_open ? ")" : "]");
    } else {
      allowed = std::string("expected a number ") + (lo_open ? "> " : ">= ") + Num(lo);
    }
    if (!unit.empty()) allowed += " [" + unit + "]";
    if (!v.is_number()) Fail(path, v, allowed);
    const double x = v.get<double>();
    const bool bad = !std::isfinite(x) || (lo_open ? !(x > lo) : !(x >= lo)) ||
                     (hi_open ? !(x < hi) : !(x <= hi));
    if (bad) Fail(path, v, allowed);
    return x;
  }

 private:
  const nlohmann::json& object_;
  std::string path_;
  std::set<std::string> known_;
};

Push ReadPush(const nlohmann::json& entry, size_t index) {
  const std::string path = "/pushes/" + std::to_string(index);
  const ObjectReader r(entry, path, {"kind", "t_start_s", "duration_s",
                                     "joint_acceleration_rad_s2", "displacement_m"});
  Push p;
  const nlohmann::json* kind = r.Find("kind");
  if (kind == nullptr) Fail(r.Path("kind"), nullptr, "required; expected \"joint\" or \"tcp\"");
  if (*kind == "joint") {
    p.kind = Push::Kind::kJoint;
  } else if (*kind == "tcp") {
    p.kind = Push::Kind::kTcp;
  } else {
    Fail(r.Path("kind"), *kind, "expected \"joint\" or \"tcp\"");
  }
  for (const char* key : {"t_start_s", "duration_s"}) {
    if (!r.Has(key)) Fail(r.Path(key), nullptr, "required; expected a number [s]");
  }
  p.t_start_s = r.Number("t_start_s", 0, 0, false, HUGE_VAL, false, "s");
  p.duration_s = r.Number("duration_s", 0, 0, true, HUGE_VAL, false, "s");
  const bool joint = p.kind == Push::Kind::kJoint;
  const std::string needed = joint ? "joint_acceleration_rad_s2" : "displacement_m";
  const std::string other = joint ? "displacement_m" : "joint_acceleration_rad_s2";
  if (!r.Has(needed)) {
    Fail(r.Path(needed), nullptr,
         std::string("required for kind \"") + (joint ? "joint" : "tcp") +
             "\"; expected an array of " + (joint ? "7 numbers [rad/s^2]" : "3 numbers [m]"));
  }
  if (r.Has(other)) {
    Fail(r.Path(other), *r.Find(other),
         std::string("not allowed for kind \"") + (joint ? "joint" : "tcp") + "\"; use " + needed);
  }
  if (joint) {
    p.joint_acceleration_rad_s2 =
        r.Vector<7>("joint_acceleration_rad_s2", Vector7d::Zero(), "rad/s^2");
  } else {
    p.displacement_m = r.Vector<3>("displacement_m", Eigen::Vector3d::Zero(), "m");
  }
  return p;
}

}  // namespace

const char* EntrySchema() { return kSchema; }

EntryOptions ReadEntry(const nlohmann::json& entry) {
  const ObjectReader r(
      entry, "",
      {"d7_m", "joint_lower_rad", "joint_upper_rad", "base_position_m", "base_rpy_rad",
       "tool_position_m", "tool_rpy_rad", "rest_posture_rad", "tcp_offset_m", "width_m",
       "natural_frequency_rad_s", "damping_ratio", "max_joint_velocity_rad_s",
       "max_joint_acceleration_rad_s2", "substep_s", "command_duration_s", "max_tcp_speed_m_s",
       "max_tcp_angular_speed_rad_s", "workspace", "ik", "pushes"});
  EntryOptions out;
  WamSimOptions& o = out.sim;
  const WamSimOptions d;
  WamGeometry& g = o.geometry;
  g.d_m[6] = r.Number("d7_m", d.geometry.d_m[6], 0, false, 0.5, false, "m");
  g.lower_rad = r.Vector<7>("joint_lower_rad", d.geometry.lower_rad, "rad");
  g.upper_rad = r.Vector<7>("joint_upper_rad", d.geometry.upper_rad, "rad");
  for (int j = 0; j < 7; ++j) {
    if (!(g.lower_rad[j] < g.upper_rad[j])) {
      Fail("/joint_upper_rad/" + std::to_string(j), g.upper_rad[j],
           "expected a number above /joint_lower_rad/" + std::to_string(j) + " = " +
               Num(g.lower_rad[j]) + " [rad]");
    }
  }
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  g.X_WB = Eigen::Isometry3d::Identity();
  g.X_WB.translation() = r.Vector<3>("base_position_m", zero, "m");
  g.X_WB.linear() = RotationFromRpy(r.Vector<3>("base_rpy_rad", zero, "rad"));
  g.X_FT = Eigen::Isometry3d::Identity();
  g.X_FT.translation() = r.Vector<3>("tool_position_m", zero, "m");
  g.X_FT.linear() = RotationFromRpy(r.Vector<3>("tool_rpy_rad", zero, "rad"));
  o.rest_rad = r.Vector<7>("rest_posture_rad", d.rest_rad, "rad");
  for (int j = 0; j < 7; ++j) {
    if (o.rest_rad[j] < g.lower_rad[j] || o.rest_rad[j] > g.upper_rad[j]) {
      Fail("/rest_posture_rad/" + std::to_string(j), o.rest_rad[j],
           "expected a number within the joint limits [" + Num(g.lower_rad[j]) + ", " +
               Num(g.upper_rad[j]) + "] [rad]");
    }
  }
  out.tcp_offset_m = r.Number("tcp_offset_m", out.tcp_offset_m, 0, false, 1, false, "m");
  out.width_m = r.Number("width_m", out.width_m, 0, false, 5, false, "m");

  ServoOptions& s = o.servo;
  s.natural_frequency_rad_s =
      r.PerJoint("natural_frequency_rad_s", d.servo.natural_frequency_rad_s, 10000, "rad/s");
  s.damping_ratio = r.PerJoint("damping_ratio", d.servo.damping_ratio, 100, "1");
  s.max_velocity_rad_s =
      r.PerJoint("max_joint_velocity_rad_s", d.servo.max_velocity_rad_s, HUGE_VAL, "rad/s");
  s.max_acceleration_rad_s2 = r.PerJoint("max_joint_acceleration_rad_s2",
                                         d.servo.max_acceleration_rad_s2, HUGE_VAL, "rad/s^2");
  s.substep_s = r.Number("substep_s", d.servo.substep_s, 0, true, 0.1, false, "s");
  s.command_duration_s =
      r.Number("command_duration_s", d.servo.command_duration_s, 0, false, 10, false, "s");

  SafetyOptions& w = o.safety;
  w.max_speed_m_s = r.Number("max_tcp_speed_m_s", d.safety.max_speed_m_s, 0, true, 100, false, "m/s");
  w.max_angular_speed_rad_s = r.Number("max_tcp_angular_speed_rad_s",
                                       d.safety.max_angular_speed_rad_s, 0, true, 1000, false,
                                       "rad/s");
  if (const nlohmann::json* ws = r.Find("workspace")) {
    const ObjectReader rw(*ws, "/workspace", {"min_m", "max_m", "max_reach_m"});
    w.box_min_m = rw.Vector<3>("min_m", d.safety.box_min_m, "m");
    w.box_max_m = rw.Vector<3>("max_m", d.safety.box_max_m, "m");
    for (int a = 0; a < 3; ++a) {
      if (!(w.box_min_m[a] < w.box_max_m[a])) {
        Fail("/workspace/max_m/" + std::to_string(a), w.box_max_m[a],
             "expected a number above /workspace/min_m/" + std::to_string(a) + " = " +
                 Num(w.box_min_m[a]) + " [m]");
      }
    }
    w.max_reach_m = rw.Number("max_reach_m", d.safety.max_reach_m, 0, true, 2, false, "m");
  }
  if (const nlohmann::json* ik = r.Find("ik")) {
    const ObjectReader ri(*ik, "/ik",
                          {"position_tolerance_m", "orientation_tolerance_rad", "max_iterations",
                           "damping", "max_step_rad", "nullspace_gain", "limit_margin_fraction",
                           "limit_gain"});
    IkOptions& k = o.ik;
    k.position_tolerance_m =
        ri.Number("position_tolerance_m", d.ik.position_tolerance_m, 0, true, 0.1, false, "m");
    k.orientation_tolerance_rad = ri.Number("orientation_tolerance_rad",
                                            d.ik.orientation_tolerance_rad, 0, true, 1, false,
                                            "rad");
    k.max_iterations = ri.Integer("max_iterations", d.ik.max_iterations, 1, 100000);
    k.damping = ri.Number("damping", d.ik.damping, 0, false, 10);
    k.max_step_rad = ri.Number("max_step_rad", d.ik.max_step_rad, 0, true, 10, false, "rad");
    k.nullspace_gain = ri.Number("nullspace_gain", d.ik.nullspace_gain, 0, false, 1);
    k.limit_margin_fraction =
        ri.Number("limit_margin_fraction", d.ik.limit_margin_fraction, 0, false, 0.5);
    k.limit_gain = ri.Number("limit_gain", d.ik.limit_gain, 0, false, 1);
  }
  if (const nlohmann::json* pushes = r.Find("pushes")) {
    if (!pushes->is_array()) Fail("/pushes", *pushes, "expected an array of push objects");
    for (size_t i = 0; i < pushes->size(); ++i) o.pushes.push_back(ReadPush((*pushes)[i], i));
  }
  return out;
}

}  // namespace clothmpc::wam
