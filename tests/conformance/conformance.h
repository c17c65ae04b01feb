// The conformance kit: finds the plug-ins to check, loads them as the host does (dlopen, the
// entry symbol, the C vtable and nothing else), and gives each suite a ready instance.
//
// Which plug-ins: $CLOTHMPC_CONFORMANCE_PLUGINS (files or folders, ':'-separated), else the
// plug-in folder of the installation the binary belongs to (<bin>/../lib/clothmpc/plugins),
// else the build's. Every libclothmpc_*.so found is checked against its kind's suite, so a
// third party runs `clothmpc_conformance` on their own plug-in with
//   CLOTHMPC_CONFORMANCE_PLUGINS=build/libclothmpc_model_mine.so clothmpc_conformance
// (docs/plugin-guide.md, "Conformance").
//
// Which entry: the defaults of the plug-in's schema, overlaid with the plug-in's record in
// entries.json (the shipped one, then $CLOTHMPC_CONFORMANCE_ENTRIES): an entry for plug-ins
// whose defaults need something outside (a data pack, a nested model) and the environment a
// plug-in needs ("ros_master": a ROS 1 master on loopback is started for it).
#ifndef CLOTHMPC_TESTS_CONFORMANCE_CONFORMANCE_H_
#define CLOTHMPC_TESTS_CONFORMANCE_CONFORMANCE_H_

#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/abi.h"

namespace clothmpc::conformance {

/// One plug-in library found on the conformance path.
struct Plugin {
  std::string path;
  std::string name;  ///< "kind/name" from the descriptor
  int kind = 0;      ///< clothmpc_kind
  const clothmpc_plugin_descriptor* descriptor = nullptr;
};

/// Every plug-in found (loaded once, never closed), sorted by name. A library that does not
/// load or has no entry symbol is reported by the Discovery suite, not skipped.
const std::vector<Plugin>& Discovered();
/// Files that matched libclothmpc_*.so but did not load, with the reason.
const std::vector<std::string>& LoadFailures();
std::vector<Plugin> OfKind(int kind);
/// For INSTANTIATE_TEST_SUITE_P names: "model/linear_com" -> "model_linear_com".
std::string TestName(const Plugin& p);
const char* KindName(int kind);

/// The entry the suites create the plug-in with (JSON text with "plugin").
nlohmann::json Entry(const Plugin& p);
/// The context the host would give it for `role`; effects get the model's mesh and the cloth.
nlohmann::json Context(const Plugin& p, const std::string& role, uint64_t seed = 7);
/// Services for nested components (the B-SOM's backup model), among the discovered plug-ins.
const clothmpc_host_api* HostApi();
/// Starts what the plug-in needs (a ROS master) before it is created; "" or what failed.
std::string PrepareEnvironment(const Plugin& p);
/// A bound of a suite for this plug-in: its record's "limits" entry, else `fallback`. A limit
/// wider than the suite's carries its reason in the record ("why"), so the deviation is stated.
double Limit(const Plugin& p, const std::string& key, double fallback);
/// The plug-in's record in entries.json ({} when it has none), for what a suite reads of its
/// own (the solver suite's "variants": other settings of the same plug-in to run).
nlohmann::json Record(const Plugin& p);
/// The process the plug-in talks to (a robot driver, a camera node), absent in the suites;
/// "" when it needs none.
std::string Partner(const Plugin& p);

/// The kind's vtable of a plug-in.
template <class Vtable>
const Vtable& VtableOf(const Plugin& p) {
  return *static_cast<const Vtable*>(p.descriptor->vtable);
}

/// One instance, destroyed by its library; the last error message of a failing call.
class Instance {
 public:
  Instance(const Plugin& p, const nlohmann::json& entry, const nlohmann::json& context);
  ~Instance();
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  bool ok() const { return self_ != nullptr; }
  clothmpc_instance* get() const { return self_; }
  /// A fresh error buffer for the next call.
  clothmpc_error* error() {
    message_[0] = '\0';
    error_ = {message_, sizeof(message_)};
    return &error_;
  }
  std::string message() const { return message_; }

 private:
  const Plugin& plugin_;
  clothmpc_instance* self_ = nullptr;
  char message_[2048] = {};
  clothmpc_error error_{message_, sizeof(message_)};
};

/// A flat cloth hanging in the xz plane at y = -0.4 m (the authors' workspace), width 0.3 m,
/// upper corners at z = 0.35 m, at rest: 6N doubles in the canonical order.
std::vector<double> FlatHangingState(int n_rows, int n_cols, double width_m = 0.3);
/// The grasp that holds the upper corners of a state where they are.
clothmpc_grasp GraspOf(const std::vector<double>& state, int n_rows, int n_cols);

}  // namespace clothmpc::conformance

// gtest prints parameters with this.
namespace clothmpc::conformance {
inline void PrintTo(const Plugin& p, std::ostream* os) { *os << p.name << " (" << p.path << ")"; }
}  // namespace clothmpc::conformance

#endif  // CLOTHMPC_TESTS_CONFORMANCE_CONFORMANCE_H_
