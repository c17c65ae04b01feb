// The compatibility rule of ABI major 1, in one place for the host's loader, the SDK's adapters
// and the conformance suites (docs/plugin-guide.md "Compatibility").
//
//  - Vtables. Each kind's vtable is a list of entries, each added by some minor. An entry is
//    *required* when every plug-in of that minor or later must fill it; the host refuses a
//    plug-in whose vtable's struct_size ends before a required entry, and uses an *optional*
//    entry only when struct_size covers it and it is not NULL. Growing a vtable by an optional
//    entry therefore breaks no installed plug-in.
//  - Structs. Every struct starts with struct_size. A struct one side fills for the other
//    (an "out" struct: infos, the robot state, a solution) is offered with struct_size set to
//    the room the caller has; the callee writes at most that many bytes and sets struct_size to
//    what it wrote. A struct one side hands the other (an "in" struct: a problem, a grasp, a
//    measurement) is read only as far as its struct_size covers; what lies beyond is taken as
//    absent. Both sides need at least the size the struct had when it was introduced
//    (MinimumSize): below that it is misuse and refused with both sizes in the message.
#ifndef CLOTHMPC_SDK_COMPAT_H_
#define CLOTHMPC_SDK_COMPAT_H_

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <iterator>

#include "clothmpc/sdk/abi.h"

namespace clothmpc::sdk::compat {

/// The size a struct had when it entered the ABI: what either side may rely on. No struct has
/// grown since 1.0, so it is sizeof today; when one grows, its entry stays at the old end
/// (offsetof the first new field) and the new fields are read through Covers.
template <class Struct>
constexpr size_t MinimumSize() {
  return sizeof(Struct);
}

/// True when a struct of `struct_size` bytes holds all of the field at [offset, offset + size).
constexpr bool Covers(uint32_t struct_size, size_t offset, size_t size) {
  return struct_size >= offset + size;
}

/// Offers the caller's struct of `room` bytes the callee's `mine`: copies what fits (at most
/// sizeof(Struct), at most room) and sets the written size. The caller's struct_size says the room.
template <class Struct>
void CopyOut(const Struct& mine, Struct* theirs) {
  const size_t room = std::min<size_t>(theirs->struct_size, sizeof(Struct));
  std::memcpy(static_cast<void*>(theirs), &mine, room);
  theirs->struct_size = static_cast<uint32_t>(room);
}

/// A vtable entry: its name, where it ends (offset + size), the minor that added it, and
/// whether a plug-in of that minor or later must fill it.
struct VtableEntry {
  const char* name;
  size_t end;
  int since_minor;
  bool required;
};

struct VtableLayout {
  const VtableEntry* entries;
  size_t count;
  /// The bytes a plug-in of this kind must have: up to the end of the last required entry.
  size_t RequiredSize() const {
    size_t end = 0;
    for (size_t i = 0; i < count; ++i) {
      if (entries[i].required) end = std::max(end, entries[i].end);
    }
    return end;
  }
  /// The minor a plug-in of `struct_size` bytes must be rebuilt against: the newest minor
  /// among the required entries it lacks (0 when it lacks none).
  int RebuildMinor(uint32_t struct_size) const {
    int minor = 0;
    for (size_t i = 0; i < count; ++i) {
      if (entries[i].required && struct_size < entries[i].end) minor = std::max(minor, entries[i].since_minor);
    }
    return minor;
  }
};

#define CLOTHMPC_COMPAT_ENTRY_(VT, FIELD, SINCE, REQUIRED) \
  VtableEntry { #FIELD, offsetof(VT, FIELD) + sizeof(VT::FIELD), SINCE, REQUIRED }

/// The entries of each kind's vtable, in order (the header's create/destroy included).
/// @returns an empty layout for an unknown kind.
inline VtableLayout LayoutOf(int kind) {
#define E_(VT, FIELD, SINCE, REQUIRED) CLOTHMPC_COMPAT_ENTRY_(VT, FIELD, SINCE, REQUIRED)
  static const VtableEntry kModel[] = {
      E_(clothmpc_model_vtable, create, 0, true),        E_(clothmpc_model_vtable, destroy, 0, true),
      E_(clothmpc_model_vtable, get_info, 0, true),      E_(clothmpc_model_vtable, reset, 0, true),
      E_(clothmpc_model_vtable, get_state, 0, true),     E_(clothmpc_model_vtable, step, 0, true),
      E_(clothmpc_model_vtable, set_external_force, 0, true),
      E_(clothmpc_model_vtable, get_params, 0, true),    E_(clothmpc_model_vtable, set_params, 0, true),
      E_(clothmpc_model_vtable, param_name, 0, true),
      E_(clothmpc_model_vtable, get_linear, 0, true),  // may be NULL: a nonlinear model
      E_(clothmpc_model_vtable, set_node_mass, 3, false),
      E_(clothmpc_model_vtable, set_state, 4, false)};
  static const VtableEntry kSolver[] = {E_(clothmpc_solver_vtable, create, 0, true),
                                        E_(clothmpc_solver_vtable, destroy, 0, true),
                                        E_(clothmpc_solver_vtable, solve, 0, true)};
  static const VtableEntry kObserver[] = {
      E_(clothmpc_observer_vtable, create, 0, true),  E_(clothmpc_observer_vtable, destroy, 0, true),
      E_(clothmpc_observer_vtable, get_info, 0, true), E_(clothmpc_observer_vtable, reset, 0, true),
      E_(clothmpc_observer_vtable, predict, 0, true),  E_(clothmpc_observer_vtable, correct, 0, true),
      E_(clothmpc_observer_vtable, get_estimate, 0, true)};
  static const VtableEntry kRobot[] = {
      E_(clothmpc_robot_vtable, create, 0, true), E_(clothmpc_robot_vtable, destroy, 0, true),
      E_(clothmpc_robot_vtable, reset, 0, true),  E_(clothmpc_robot_vtable, command, 0, true),
      E_(clothmpc_robot_vtable, advance, 0, true), E_(clothmpc_robot_vtable, get_state, 0, true)};
  static const VtableEntry kSensor[] = {
      E_(clothmpc_sensor_vtable, create, 0, true), E_(clothmpc_sensor_vtable, destroy, 0, true),
      E_(clothmpc_sensor_vtable, get_info, 0, true), E_(clothmpc_sensor_vtable, sense, 0, true),
      E_(clothmpc_sensor_vtable, poll, 0, true)};
  // Effects became usable in 1.2 (the host resets them): an older effect cannot be driven.
  static const VtableEntry kEffect[] = {
      E_(clothmpc_effect_vtable, create, 0, true),     E_(clothmpc_effect_vtable, destroy, 0, true),
      E_(clothmpc_effect_vtable, get_info, 0, true),   E_(clothmpc_effect_vtable, force, 0, true),
      E_(clothmpc_effect_vtable, transform_grasp, 0, true),
      E_(clothmpc_effect_vtable, transform_output, 0, true),
      E_(clothmpc_effect_vtable, get_params, 0, true), E_(clothmpc_effect_vtable, set_params, 0, true),
      E_(clothmpc_effect_vtable, param_name, 0, true), E_(clothmpc_effect_vtable, reset, 2, true),
      E_(clothmpc_effect_vtable, node_mass, 3, false)};  // required with the MASS hook only
#undef E_
  switch (kind) {
    case CLOTHMPC_KIND_MODEL: return {kModel, std::size(kModel)};
    case CLOTHMPC_KIND_SOLVER: return {kSolver, std::size(kSolver)};
    case CLOTHMPC_KIND_OBSERVER: return {kObserver, std::size(kObserver)};
    case CLOTHMPC_KIND_ROBOT: return {kRobot, std::size(kRobot)};
    case CLOTHMPC_KIND_SENSOR: return {kSensor, std::size(kSensor)};
    case CLOTHMPC_KIND_EFFECT: return {kEffect, std::size(kEffect)};
    default: return {nullptr, 0};
  }
}

}  // namespace clothmpc::sdk::compat

/// The host's question for an optional vtable entry: does the plug-in's vtable (of type TYPE)
/// reach over FIELD, and is it set? FIELD is not read when struct_size does not cover it.
#define CLOTHMPC_HAS_ENTRY(VT_PTR, TYPE, FIELD)                                           \
  (::clothmpc::sdk::compat::Covers((VT_PTR)->struct_size, offsetof(TYPE, FIELD),          \
                                   sizeof(TYPE::FIELD)) &&                                \
   (VT_PTR)->FIELD != nullptr)

#endif  // CLOTHMPC_SDK_COMPAT_H_
