// Owning handles over components that an observer creates through the host
// (clothmpc_host_api::create_component): the backup model of the B-SOM and its optional
// filter: a model with its linear matrices, and an
// observer handle. Each instance is destroyed through the host that made it. Calls throw
// sdk::Error with the nested component's own message. Not thread-safe.
#ifndef CLOTHMPC_OBSERVERS_NESTED_H_
#define CLOTHMPC_OBSERVERS_NESTED_H_

#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/sdk/abi.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::observers {

/// Error buffer and creation shared by the nested handles.
class NestedComponent {
 public:
  NestedComponent(const NestedComponent&) = delete;
  NestedComponent& operator=(const NestedComponent&) = delete;

  /// The plug-in name of the entry ("model/linear_com").
  const std::string& name() const { return name_; }

 protected:
  /// Creates a component of `kind` from `entry` ({"plugin": ..., ...}).
  /// @throws sdk::Error "<what>: <host or plug-in message>" when the host cannot create it.
  NestedComponent(const clothmpc_host_api* host, int32_t kind, const nlohmann::json& entry,
                  const std::string& what)
      : host_(host), name_(entry.value("plugin", std::string())) {
    if (host_ == nullptr || host_->create_component == nullptr ||
        host_->destroy_component == nullptr) {
      throw sdk::Error(what + ": this host cannot create nested components");
    }
    const std::string text = entry.dump();
    if (host_->create_component(host_->host, kind, text.c_str(), &vtable_, &self_, Err()) !=
        CLOTHMPC_OK) {
      self_ = nullptr;
      throw sdk::Error(what + ": " + (message_[0] != '\0' ? message_ : "no message"));
    }
  }

  ~NestedComponent() {
    if (self_ != nullptr) host_->destroy_component(host_->host, vtable_, self_);
  }

  clothmpc_error* Err() const {
    error_.message = message_;
    error_.capacity = sizeof(message_);
    message_[0] = '\0';
    return &error_;
  }

  void Check(clothmpc_status status, const char* call) const {
    if (status != CLOTHMPC_OK) {
      throw sdk::Error(name_ + ": " + call + ": " +
                       (message_[0] != '\0' ? message_ : "no message"));
    }
  }

  const void* vtable_ = nullptr;
  clothmpc_instance* self_ = nullptr;

 private:
  const clothmpc_host_api* host_;
  std::string name_;
  mutable char message_[1024] = {0};
  mutable clothmpc_error error_{};
};

/// A model created through the host.
class NestedModel final : public NestedComponent {
 public:
  /// The linear model x+ = A x + B u + ts f, y = C x, in the local cloth frame (abi.h).
  struct Linear {
    Eigen::MatrixXd A, B, C;
    Eigen::VectorXd f;
    double ts_s = 0;
  };

  /// @throws sdk::Error when the host cannot create the model or its get_info fails.
  NestedModel(const clothmpc_host_api* host, const nlohmann::json& entry, const std::string& what)
      : NestedComponent(host, CLOTHMPC_KIND_MODEL, entry, what),
        vt_(static_cast<const clothmpc_model_vtable*>(vtable_)) {
    info_.struct_size = sizeof(info_);
    Check(vt_->get_info(self_, &info_, Err()), "get_info");
  }

  const clothmpc_model_info& info() const { return info_; }
  int num_nodes() const { return info_.n_rows * info_.n_cols; }
  bool is_linear() const { return info_.is_linear != 0 && vt_->get_linear != nullptr; }

  /// Sets the full state (6N, world). Linear models also take their rest shape from it.
  void Reset(const Eigen::VectorXd& x) {
    Check(vt_->reset(self_, x.data(), static_cast<uint32_t>(x.size()), Err()), "reset");
  }

  Eigen::VectorXd State() const {
    Eigen::VectorXd x(6 * num_nodes());
    Check(vt_->get_state(self_, x.data(), static_cast<uint32_t>(x.size()), Err()), "get_state");
    return x;
  }

  void Step(const clothmpc_grasp& grasp, double dt_s) {
    Check(vt_->step(self_, &grasp, dt_s, Err()), "step");
  }

  /// @pre is_linear().
  Linear GetLinear() const {
    const Eigen::Index ns = 6 * num_nodes();
    Linear lin;
    lin.A.resize(ns, ns);
    lin.B.resize(ns, 6);
    lin.C.resize(6, ns);
    lin.f.resize(ns);
    clothmpc_linear_model out{};
    out.struct_size = sizeof(out);
    out.A = lin.A.data();
    out.B = lin.B.data();
    out.C = lin.C.data();
    out.f = lin.f.data();
    Check(vt_->get_linear(self_, &out, Err()), "get_linear");
    lin.ts_s = out.ts_s;
    return lin;
  }

 private:
  const clothmpc_model_vtable* vt_;
  clothmpc_model_info info_{};
};

/// An observer created through the host (e.g. a filter in front of an estimator).
class NestedObserver final : public NestedComponent {
 public:
  /// @throws sdk::Error when the host cannot create the observer or its get_info fails.
  NestedObserver(const clothmpc_host_api* host, const nlohmann::json& entry,
                 const std::string& what)
      : NestedComponent(host, CLOTHMPC_KIND_OBSERVER, entry, what),
        vt_(static_cast<const clothmpc_observer_vtable*>(vtable_)) {
    info_.struct_size = sizeof(info_);
    Check(vt_->get_info(self_, &info_, Err()), "get_info");
  }

  const clothmpc_observer_info& info() const { return info_; }

  void Reset(const Eigen::VectorXd& x, int n_rows, int n_cols, double t_s) {
    Check(vt_->reset(self_, x.data(), static_cast<uint32_t>(x.size()), n_rows, n_cols, t_s, Err()),
          "reset");
  }

  void Predict(const clothmpc_grasp& applied, double t_s) {
    Check(vt_->predict(self_, &applied, t_s, Err()), "predict");
  }

  /// Returns the clothmpc_feedback_outcome. `filtered` buffers are the caller's.
  int Correct(const clothmpc_measurement& m, double t_now_s, clothmpc_measurement* filtered) {
    int32_t outcome = CLOTHMPC_FEEDBACK_INVALID;
    Check(vt_->correct(self_, &m, t_now_s, filtered, &outcome, Err()), "correct");
    return outcome;
  }

 private:
  const clothmpc_observer_vtable* vt_;
  clothmpc_observer_info info_{};
};

}  // namespace clothmpc::observers

#endif  // CLOTHMPC_OBSERVERS_NESTED_H_
