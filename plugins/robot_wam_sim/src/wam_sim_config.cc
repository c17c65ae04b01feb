#include "wam_sim_config.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "clothmpc/sdk/options.h"

namespace clothmpc::wam {
namespace {

std::string Num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.12g", v);
  return buffer;
}

// The entry's table and its nested ones (push, workspace, ik): closed to unknown keys, and
// their messages give the unit: "/substep_s = 0; expected a number in (0, 0.1] [s]".
sdk::OptionTable WamOptions(std::string description = "") {
  return sdk::OptionTable(kPluginName, std::move(description))
      .Style({"", true, false})
      .Closed();
}

template <class Vector>
nlohmann::json Array(const Vector& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

// A servo quantity: one number for all joints, or 7 (the table cannot state "or").
nlohmann::json PerJointSchema(double hi, const char* unit) {
  nlohmann::json item = {{"type", "number"}, {"exclusiveMinimum", 0}};
  nlohmann::json s = {{"type", {"number", "array"}}, {"items", item}, {"minItems", 7}, {"maxItems", 7},
                      {"exclusiveMinimum", 0}, {"unit", unit}};
  if (std::isfinite(hi)) s["maximum"] = hi, s["items"]["maximum"] = hi;
  return s;
}

const sdk::OptionTable& PushTable() {
  static const sdk::OptionTable table =
      WamOptions()
          .Keywords({{"required", {"kind", "t_start_s", "duration_s"}}})
          .Enum("kind", sdk::kNoDefault, {"joint", "tcp"},
                "joint: an external joint acceleration the servos must reject (a human moving the elbow); "
                "tcp: the rigid piece pressed and released (an offset of the actual TCP position)")
          .Number("t_start_s", sdk::kNoDefault, "s", "start time").Min(0)
          .Number("duration_s", sdk::kNoDefault, "s", "length of the pulse").Above(0)
          .Numbers("joint_acceleration_rad_s2", sdk::kNoDefault, "rad/s^2",
                   "kind joint: peak external acceleration of J1..J7").Items(7, 7)
          .Numbers("displacement_m", sdk::kNoDefault, "m", "kind tcp: peak offset of the actual TCP position (world)")
          .Items(3, 3);
  return table;
}

const sdk::OptionTable& WorkspaceTable() {
  static const SafetyOptions d;
  static const sdk::OptionTable table =
      WamOptions()
          .Numbers("min_m", Array(d.box_min_m), "m", "lower corner of the box (x, y, z)").Items(3, 3)
          .Numbers("max_m", Array(d.box_max_m), "m", "upper corner of the box; each above min_m").Items(3, 3)
          .Number("max_reach_m", d.max_reach_m, "m",
                  "largest distance of the TCP from the shoulder (the base origin); the arm stretched is 0.91 m")
          .Above(0).Max(2);
  return table;
}

const sdk::OptionTable& IkTable() {
  static const IkOptions d;
  static const sdk::OptionTable table =
      WamOptions()
          .Number("position_tolerance_m", d.position_tolerance_m, "m", "converged when the TCP position error is at most this")
          .Above(0).Max(0.1)
          .Number("orientation_tolerance_rad", d.orientation_tolerance_rad, "rad", "... and the rotation error angle at most this")
          .Above(0).Max(1)
          .Integer("max_iterations", d.max_iterations,
                   "iteration cap; a pose not reached by then keeps the previous joint target (counted in clipped_total)")
          .Range(1, 100000)
          .Number("damping", d.damping, "1",
                  "base damping λ0 of the damped pseudo-inverse Jᵀ(JJᵀ + λ²I)⁻¹ with λ² = λ0² + |e|²/2 (e the pose error in m "
                  "and rad: short steps far from the target, Gauss-Newton near it)")
          .Range(0, 10)
          .Number("max_step_rad", d.max_step_rad, "rad", "largest change of any joint in one iteration").Above(0).Max(10)
          .Number("nullspace_gain", d.nullspace_gain, "1", "per-iteration pull toward rest_posture_rad, projected on the kernel of J")
          .Range(0, 1)
          .Number("limit_margin_fraction", d.limit_margin_fraction, "1",
                  "the limit-avoidance term acts within this share of each joint range from its limits")
          .Range(0, 0.5)
          .Number("limit_gain", d.limit_gain, "1", "per-iteration push out of the limit margin, projected on the kernel of J")
          .Range(0, 1);
  return table;
}

// The entry's options. Every default is the simulator's own (WamSimOptions{}, EntryOptions{}).
const sdk::OptionTable& Table() {
  static const WamSimOptions d;
  static const EntryOptions e;
  static const sdk::OptionTable table =
      WamOptions("Simulated 7-DoF Barrett WAM: each command (a desired TCP pose) is clipped to the workspace and TCP "
                 "speed limits, solved by damped-least-squares IK into joint targets, and tracked by second-order "
                 "joint servos with velocity and acceleration limits; the grasp is the rigid piece of the actual TCP.")
          .Number("d7_m", d.geometry.d_m[6], "m",
                  "DH d of joint 7: flange distance from the wrist centre (docs/method.md §9; some sources give 0.0609)")
          .Range(0, 0.5)
          .Numbers("joint_lower_rad", Array(d.geometry.lower_rad), "rad", "lower joint limits J1..J7 (docs/method.md §9)")
          .Items(7, 7)
          .Numbers("joint_upper_rad", Array(d.geometry.upper_rad), "rad",
                   "upper joint limits J1..J7 (docs/method.md §9); each above its lower limit")
          .Items(7, 7)
          .Numbers("base_position_m", nlohmann::json::array({0, 0, 0}), "m",
                   "position of the robot base (DH frame 0, iri_wam_link_base) in world; default: world = robot base (abi.h)")
          .Items(3, 3)
          .Numbers("base_rpy_rad", nlohmann::json::array({0, 0, 0}), "rad",
                   "orientation of the robot base in world, roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)")
          .Items(3, 3)
          .Numbers("tool_position_m", nlohmann::json::array({0, 0, 0}), "m",
                   "TCP position in the flange frame (DH frame 7); identity: the TCP is the flange, whose axes already "
                   "follow TcpFromCorners (x = local Y, y = local X, z = down) at the start posture")
          .Items(3, 3)
          .Numbers("tool_rpy_rad", nlohmann::json::array({0, 0, 0}), "rad", "TCP orientation in the flange frame, roll-pitch-yaw as base_rpy_rad")
          .Items(3, 3)
          .Numbers("rest_posture_rad", Array(d.rest_rad), "rad",
                   "null-space posture target of the IK and the IK seed of reset; default the authors' start posture "
                   "(docs/method.md §2.3, §9); within the joint limits")
          .Items(7, 7)
          .Number("tcp_offset_m", e.tcp_offset_m, "m",
                  "the rigid piece: distance from the TCP down to the grasped corner line (eq. 2_localoffset, Δh)")
          .Range(0, 1)
          .Number("width_m", e.width_m, "m",
                  "distance between the grasped corners on the rigid piece; 0 = the context's cloth_width_m, else the width of the initial grasp")
          .Range(0, 5)
          .Custom("natural_frequency_rad_s", d.servo.natural_frequency_rad_s[0],
                  "servo natural frequency ωn, one for all joints or 7; calibrated so that the paper's error-analysis "
                  "trajectory gives the reported desired-vs-actual TCP RMSE (1.7 cm)")
          .Schema(PerJointSchema(10000, "rad/s"))
          .Custom("damping_ratio", d.servo.damping_ratio[0],
                  "servo damping ratio ζ, one for all joints or 7 (1 = critically damped, no overshoot)")
          .Schema(PerJointSchema(100, "1"))
          .Custom("max_joint_velocity_rad_s", Array(d.servo.max_velocity_rad_s), "joint velocity limits, one for all joints or 7")
          .Schema(PerJointSchema(HUGE_VAL, "rad/s"))
          .Custom("max_joint_acceleration_rad_s2", Array(d.servo.max_acceleration_rad_s2),
                  "joint acceleration (torque) limits of the servo, one for all joints or 7; external pushes add on top")
          .Schema(PerJointSchema(HUGE_VAL, "rad/s^2"))
          .Number("substep_s", d.servo.substep_s, "s", "internal integration step of the joint servos (semi-implicit Euler)")
          .Above(0).Max(0.1)
          .Number("command_duration_s", d.servo.command_duration_s, "s",
                  "the joint target moves linearly to each new IK solution over this time (the authors' CartesianCommand duration); 0 = a step")
          .Range(0, 10)
          .Number("max_tcp_speed_m_s", d.safety.max_speed_m_s, "m/s",
                  "largest TCP speed a command may imply relative to the last command sent (1 m/s = 2 cm per 20 ms step; "
                  "trajectory 15, the fastest shipped, needs 0.63 m/s); faster commands are scaled down and counted")
          .Above(0).Max(100)
          .Number("max_tcp_angular_speed_rad_s", d.safety.max_angular_speed_rad_s, "rad/s",
                  "largest TCP rotation rate a command may imply relative to the last command sent; faster commands are slerped down and counted")
          .Above(0).Max(1000)
          .Object("workspace", WorkspaceTable(), nlohmann::json::object(),
                  "where commanded TCP positions may go (world frame); commands outside are projected in and counted")
          .Object("ik", IkTable(), nlohmann::json::object(),
                  "damped-least-squares inverse kinematics (position + orientation), joint clamping, null-space posture and "
                  "limit-avoidance terms")
          .List("pushes", PushTable(), nlohmann::json::array(),
                "scripted disturbances (paper Sec. V-E), each with a raised-cosine profile on [t_start_s, t_start_s + "
                "duration_s], peak at the middle");
  return table;
}

template <int N>
Eigen::Matrix<double, N, 1> Vector(const sdk::Entry& entry, const std::string& key) {
  const std::vector<double> v = entry.Numbers(key);
  return Eigen::Map<const Eigen::Matrix<double, N, 1>>(v.data());
}

// One positive number for all joints, or 7 (the option's own check: the table has no "or").
Vector7d PerJoint(const sdk::Entry& entry, const std::string& key, double hi, const std::string& unit) {
  const nlohmann::json& v = entry.Has(key) ? entry.Raw(key) : entry.table().At(key).fallback;
  const std::string range = "a number in (0, " + Num(hi) + "]";
  auto check = [&](const std::string& pointer, const nlohmann::json& x, const std::string& allowed) {
    if (!x.is_number() || !(x.get<double>() > 0) || !(x.get<double>() <= hi)) entry.Fail(pointer, x, allowed);
    return x.get<double>();
  };
  if (v.is_number()) return Vector7d::Constant(check(key, v, range + " [" + unit + "]"));
  if (!v.is_array() || v.size() != 7) entry.Fail(key, v, range + " or an array of 7 [" + unit + "]");
  Vector7d out;
  for (int i = 0; i < 7; ++i) out[i] = check(key + "/" + std::to_string(i), v[i], range + " [" + unit + "]");
  return out;
}

Push ReadPush(const sdk::Entry& r) {
  Push p;
  if (!r.Has("kind")) r.Fail("kind", nullptr, "\"joint\" or \"tcp\" (required)");
  for (const char* key : {"t_start_s", "duration_s"}) {
    if (!r.Has(key)) r.Fail(key, nullptr, "a number [s] (required)");
  }
  const bool joint = r.String("kind") == "joint";
  p.kind = joint ? Push::Kind::kJoint : Push::Kind::kTcp;
  p.t_start_s = r.Number("t_start_s");
  p.duration_s = r.Number("duration_s");
  const std::string needed = joint ? "joint_acceleration_rad_s2" : "displacement_m";
  const std::string other = joint ? "displacement_m" : "joint_acceleration_rad_s2";
  if (!r.Has(needed)) {
    r.Fail(needed, nullptr,
           std::string("an array of ") + (joint ? "7 numbers [rad/s^2]" : "3 numbers [m]") + " (required for kind \"" +
               (joint ? "joint" : "tcp") + "\")");
  }
  if (r.Has(other)) r.Fail(other, r.Raw(other), "nothing: not allowed for kind \"" + std::string(joint ? "joint" : "tcp") + "\"; use " + needed);
  if (joint) {
    p.joint_acceleration_rad_s2 = Vector<7>(r, "joint_acceleration_rad_s2");
  } else {
    p.displacement_m = Vector<3>(r, "displacement_m");
  }
  return p;
}

// The cross-checks the table cannot state: limits ordered, the rest posture within them.
void CheckGeometry(const sdk::Entry& r, const WamGeometry& g, const Vector7d& rest) {
  for (int j = 0; j < 7; ++j) {
    if (!(g.lower_rad[j] < g.upper_rad[j])) {
      r.Fail("joint_upper_rad/" + std::to_string(j), g.upper_rad[j],
             "a number above /joint_lower_rad/" + std::to_string(j) + " = " + Num(g.lower_rad[j]) + " [rad]");
    }
    if (rest[j] < g.lower_rad[j] || rest[j] > g.upper_rad[j]) {
      r.Fail("rest_posture_rad/" + std::to_string(j), rest[j],
             "a number within the joint limits [" + Num(g.lower_rad[j]) + ", " + Num(g.upper_rad[j]) + "] [rad]");
    }
  }
}

}  // namespace

const char* EntrySchema() { return Table().schema_text(); }

EntryOptions ReadEntry(const nlohmann::json& entry_json) {
  const sdk::Entry r(Table(), entry_json);
  EntryOptions out;
  WamSimOptions& o = out.sim;
  WamGeometry& g = o.geometry;
  g.d_m[6] = r.Number("d7_m");
  g.lower_rad = Vector<7>(r, "joint_lower_rad");
  g.upper_rad = Vector<7>(r, "joint_upper_rad");
  g.X_WB = Eigen::Isometry3d::Identity();
  g.X_WB.translation() = Vector<3>(r, "base_position_m");
  g.X_WB.linear() = RotationFromRpy(Vector<3>(r, "base_rpy_rad"));
  g.X_FT = Eigen::Isometry3d::Identity();
  g.X_FT.translation() = Vector<3>(r, "tool_position_m");
  g.X_FT.linear() = RotationFromRpy(Vector<3>(r, "tool_rpy_rad"));
  o.rest_rad = Vector<7>(r, "rest_posture_rad");
  CheckGeometry(r, g, o.rest_rad);
  out.tcp_offset_m = r.Number("tcp_offset_m");
  out.width_m = r.Number("width_m");

  ServoOptions& s = o.servo;
  s.natural_frequency_rad_s = PerJoint(r, "natural_frequency_rad_s", 10000, "rad/s");
  s.damping_ratio = PerJoint(r, "damping_ratio", 100, "1");
  s.max_velocity_rad_s = PerJoint(r, "max_joint_velocity_rad_s", HUGE_VAL, "rad/s");
  s.max_acceleration_rad_s2 = PerJoint(r, "max_joint_acceleration_rad_s2", HUGE_VAL, "rad/s^2");
  s.substep_s = r.Number("substep_s");
  s.command_duration_s = r.Number("command_duration_s");

  SafetyOptions& w = o.safety;
  w.max_speed_m_s = r.Number("max_tcp_speed_m_s");
  w.max_angular_speed_rad_s = r.Number("max_tcp_angular_speed_rad_s");
  const sdk::Entry ws = r.Nested("workspace");
  w.box_min_m = Vector<3>(ws, "min_m");
  w.box_max_m = Vector<3>(ws, "max_m");
  for (int a = 0; a < 3; ++a) {
    if (!(w.box_min_m[a] < w.box_max_m[a])) {
      ws.Fail("max_m/" + std::to_string(a), w.box_max_m[a],
              "a number above /workspace/min_m/" + std::to_string(a) + " = " + Num(w.box_min_m[a]) + " [m]");
    }
  }
  w.max_reach_m = ws.Number("max_reach_m");

  const sdk::Entry ik = r.Nested("ik");
  IkOptions& k = o.ik;
  k.position_tolerance_m = ik.Number("position_tolerance_m");
  k.orientation_tolerance_rad = ik.Number("orientation_tolerance_rad");
  k.max_iterations = ik.Integer("max_iterations");
  k.damping = ik.Number("damping");
  k.max_step_rad = ik.Number("max_step_rad");
  k.nullspace_gain = ik.Number("nullspace_gain");
  k.limit_margin_fraction = ik.Number("limit_margin_fraction");
  k.limit_gain = ik.Number("limit_gain");
  for (const sdk::Entry& push : r.List("pushes")) o.pushes.push_back(ReadPush(push));
  return out;
}

}  // namespace clothmpc::wam
