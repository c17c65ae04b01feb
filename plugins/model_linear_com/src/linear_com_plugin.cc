// model/linear_com: the linear control-oriented model (COM) of the paper, Sec. III-A, as an
// SDK model plug-in. Parses and checks the component entry, resolves θ (explicit values over
// the authors' LUT, method-notes §1.8) and forwards to LinearClothModel.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/sdk/plugin.h"
#include "linear_cloth_model.h"

namespace clothmpc::linear_com {
namespace {

constexpr const char* kName = "model/linear_com";

// The JSON schema of the component entry (the host strips "plugin" before validating it).
constexpr const char* kSchema = R"json({
  "type": "object",
  "description": "Linear mass-spring-damper COM (paper Sec. III-A; method-notes §1). Explicit stiffness, damping and delta_l0z override the authors' LUT row of (n_rows, Ts).",
  "additionalProperties": false,
  "properties": {
    "n_rows": {"type": "integer", "minimum": 2, "default": 4,
               "description": "nodes per column of the mesh (n in the paper for a square mesh)"},
    "n_cols": {"type": "integer", "minimum": 0, "default": 0,
               "description": "nodes per row; 0 = n_rows (square mesh); else >= 2"},
    "stiffness_n_per_m": {"type": "array", "minItems": 3, "maxItems": 3,
                          "items": {"type": "number", "maximum": 0},
                          "unit": "N/m",
                          "description": "[kx, ky, kz] in the local cloth frame, <= 0 (they multiply the graph Laplacian); overrides the LUT"},
    "damping_n_s_per_m": {"type": "array", "minItems": 3, "maxItems": 3,
                          "items": {"type": "number", "maximum": 0},
                          "unit": "N s/m",
                          "description": "[bx, by, bz] in the local cloth frame, <= 0; overrides the LUT"},
    "delta_l0z_m": {"type": "number", "minimum": 0, "unit": "m",
                    "description": "Δl0z (z_sum): lift of every non-top row of the rest shape; overrides the LUT"},
    "lut_file": {"type": "string", "default": "",
                 "description": "parameter LUT (n, Ts, kx, ky, kz, bx, by, bz, dl0z; no header); relative paths resolve against the config folder; \"\" = <data_dir>/model/ThetaMdl_LUT.csv"},
    "ts_tolerance_s": {"type": "number", "exclusiveMinimum": 0, "default": 1e-6, "unit": "s",
                       "description": "tolerance when matching Ts to the LUT and dt to Ts"},
    "mass_kg": {"type": "number", "exclusiveMinimum": 0, "default": 0.1, "unit": "kg",
                "description": "mass of every node (the same for every n)"},
    "gravity_m_per_s2": {"type": "number", "minimum": 0, "default": 9.8, "unit": "m/s^2",
                         "description": "gravity, along local -z"},
    "local_frame": {"type": "boolean", "default": true,
                    "description": "true: step in the local cloth frame of the upper corners (method-notes §1.6); false: world frame, as the open-loop learning rollouts"}
  }
})json";

constexpr const char* kSummary =
    "linear mass-spring-damper COM (Luque et al. Sec. III-A); parameters from the authors' LUT "
    "or explicit";

std::string Num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.12g", v);
  return buffer;
}

[[noreturn]] void ConfigFail(const std::string& key, const nlohmann::json& value,
                             const std::string& allowed) {
  throw sdk::Error(std::string(kName) + ": /" + key + " = " + value.dump() + "; expected " +
                   allowed);
}

// Defensive checks of the entry: the host validates it against kSchema, but the plug-in must
// not trust that (it may be created by a test or another host).
struct EntryReader {
  const nlohmann::json& entry;

  const nlohmann::json* Find(const std::string& key) const {
    const auto it = entry.find(key);
    return it == entry.end() ? nullptr : &*it;
  }

  int Integer(const std::string& key, int fallback, int minimum) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    if (!v->is_number_integer() || v->get<long long>() < minimum) {
      ConfigFail(key, *v, "an integer >= " + std::to_string(minimum));
    }
    // A is dense 6N x 6N (n = 1000 already needs ~288 TB): a larger value is a typo.
    if (v->get<long long>() > 1000) ConfigFail(key, *v, "an integer <= 1000");
    return v->get<int>();
  }

  double Number(const std::string& key, double fallback, double minimum, bool exclusive) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    const std::string allowed = std::string("a number ") + (exclusive ? "> " : ">= ") +
                                Num(minimum);
    if (!v->is_number()) ConfigFail(key, *v, allowed);
    const double x = v->get<double>();
    if (!std::isfinite(x) || (exclusive ? !(x > minimum) : !(x >= minimum))) {
      ConfigFail(key, *v, allowed);
    }
    return x;
  }

  std::optional<double> OptionalNumber(const std::string& key, double minimum) const {
    if (Find(key) == nullptr) return std::nullopt;
    return Number(key, 0.0, minimum, false);
  }

  std::optional<Eigen::Vector3d> OptionalNonPositive3(const std::string& key) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return std::nullopt;
    const char* allowed = "an array of 3 numbers, each <= 0 (they multiply the "
                          "positive-semidefinite graph Laplacian, method-notes §1.4)";
    if (!v->is_array() || v->size() != 3) ConfigFail(key, *v, allowed);
    Eigen::Vector3d out;
    for (int a = 0; a < 3; ++a) {
      const nlohmann::json& e = (*v)[a];
      if (!e.is_number() || !std::isfinite(e.get<double>()) || e.get<double>() > 0.0) {
        ConfigFail(key + "/" + std::to_string(a), e, "a number <= 0 (" + std::string(allowed) +
                                                         ")");
      }
      out[a] = e.get<double>();
    }
    return out;
  }

  bool Boolean(const std::string& key, bool fallback) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    if (!v->is_boolean()) ConfigFail(key, *v, "true or false");
    return v->get<bool>();
  }

  std::string String(const std::string& key) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return "";
    if (!v->is_string()) ConfigFail(key, *v, "a string");
    return v->get<std::string>();
  }
};

LinearClothModel BuildModel(const nlohmann::json& entry, const sdk::Context& context) {
  if (!entry.is_object()) {
    throw sdk::Error(std::string(kName) + ": the component entry is " + entry.dump() +
                     "; expected a JSON object");
  }
  static const std::set<std::string> kKnown = {
      "plugin",       "n_rows",         "n_cols",  "stiffness_n_per_m", "damping_n_s_per_m",
      "delta_l0z_m",  "lut_file",       "ts_tolerance_s", "mass_kg", "gravity_m_per_s2",
      "local_frame"};
  for (auto it = entry.begin(); it != entry.end(); ++it) {
    if (kKnown.count(it.key()) == 0) {
      std::string known;
      for (const std::string& k : kKnown) {
        if (k == "plugin") continue;
        known += (known.empty() ? "" : ", ") + k;
      }
      throw sdk::Error(std::string(kName) + ": /" + it.key() + " is not a known key; known: " +
                       known);
    }
  }
  const EntryReader read{entry};
  mesh::Grid grid;
  grid.n_rows = read.Integer("n_rows", 4, 2);
  grid.n_cols = read.Integer("n_cols", 0, 0);
  if (grid.n_cols == 0) {
    grid.n_cols = grid.n_rows;  // 0 = square mesh
  } else if (grid.n_cols < 2) {
    ConfigFail("n_cols", entry.at("n_cols"), "0 (= n_rows) or an integer >= 2");
  }
  if (!(context.ts_s > 0.0) || !std::isfinite(context.ts_s)) {
    throw sdk::Error(std::string(kName) + ": context ts_s = " + Num(context.ts_s) +
                     " s (the host's /controller/ts_s); expected a number > 0: the model is "
                     "discrete at Ts");
  }
  Physics physics;
  physics.ts_s = context.ts_s;
  physics.mass_kg = read.Number("mass_kg", 0.1, 0.0, true);
  physics.gravity_m_per_s2 = read.Number("gravity_m_per_s2", 9.8, 0.0, false);
  LinearClothModel::Options options;
  options.ts_tolerance_s = read.Number("ts_tolerance_s", 1e-6, 0.0, true);
  options.local_frame = read.Boolean("local_frame", true);

  ExplicitParams given;
  given.stiffness_n_per_m = read.OptionalNonPositive3("stiffness_n_per_m");
  given.damping_n_s_per_m = read.OptionalNonPositive3("damping_n_s_per_m");
  given.delta_l0z_m = read.OptionalNumber("delta_l0z_m", 0.0);

  // Default LUT: <data_dir>/model/ThetaMdl_LUT.csv; lut_file overrides, relative to the
  // folder of the top-level config.
  std::filesystem::path lut;
  const std::string lut_file = read.String("lut_file");
  if (!lut_file.empty()) {
    lut = lut_file;
    if (lut.is_relative() && !context.config_dir.empty()) lut = std::filesystem::path(context.config_dir) / lut;
  } else if (!context.data_dir.empty()) {
    lut = std::filesystem::path(context.data_dir) / "model" / "ThetaMdl_LUT.csv";
  }
  lut = lut.lexically_normal();
  const Params params =
      ResolveParams(given, grid, physics.ts_s, options.ts_tolerance_s, lut);

  LinearClothModel model(grid, physics, params, options);
  // Before any reset the rest shape is the flat square of the reference width (method-notes
  // §1.1, create_lin_mesh with yaw 0); without a width, step/get_linear ask for a reset.
  if (context.cloth_width_m > 0.0) model.ResetFlat(context.cloth_width_m);
  return model;
}

/// The COM behind the SDK model interface. World-frame state in, world-frame state out; the
/// linear matrices are those of the local cloth frame (method-notes §1.6).
class LinearComModel final : public sdk::Model {
 public:
  /// Reads the component entry (see kSchema) and the context (ts_s, data_dir, config_dir,
  /// cloth_width_m). @throws sdk::Error naming the key and the value, or the LUT problem.
  LinearComModel(const nlohmann::json& config, const sdk::Context& context)
      : model_(BuildModel(config, context)) {}

  int n_rows() const override { return model_.grid().n_rows; }
  int n_cols() const override { return model_.grid().n_cols; }
  double ts_s() const override { return model_.physics().ts_s; }
  bool is_linear() const override { return true; }

  void Reset(const double* state) override {
    const int n = model_.num_nodes();
    model_.Reset(Eigen::Map<const Eigen::VectorXd>(state, 6 * n));
  }

  static constexpr bool kSetsState = true;  // the MPC's x_0 without a new rest shape
  void SetState(const double* state) override {
    model_.SetState(Eigen::Map<const Eigen::VectorXd>(state, 6 * model_.num_nodes()));
  }

  void GetState(double* state) const override {
    const Eigen::VectorXd& x = model_.state();
    std::copy(x.data(), x.data() + x.size(), state);
  }

  void Step(const clothmpc_grasp& grasp, double dt_s) override {
    if (grasp.struct_size < sizeof(clothmpc_grasp)) {
      throw sdk::Error(std::string(kName) + ": step: grasp struct_size = " +
                       std::to_string(grasp.struct_size) + ", expected >= " +
                       std::to_string(sizeof(clothmpc_grasp)));
    }
    mesh::CornerPair corners;
    corners.left_W = Eigen::Map<const Eigen::Vector3d>(grasp.left_W);
    corners.right_W = Eigen::Map<const Eigen::Vector3d>(grasp.right_W);
    model_.Step(corners, dt_s);
  }

  void SetExternalForce(const double* force_N) override {
    const int n = model_.num_nodes();
    model_.SetExternalForce(Eigen::Map<const Eigen::VectorXd>(force_N, 3 * n));
  }

  std::vector<std::string> ParamNames() const override { return linear_com::ParamNames(); }
  std::vector<double> GetParams() const override { return ToVector(model_.params()); }
  void SetParams(const std::vector<double>& values) override {
    model_.SetParams(FromVector(values));
  }

  void GetLinear(clothmpc_linear_model& out) const override {
    if (out.struct_size < sizeof(clothmpc_linear_model)) {
      throw sdk::Error(std::string(kName) + ": get_linear: struct_size = " +
                       std::to_string(out.struct_size) + ", expected >= " +
                       std::to_string(sizeof(clothmpc_linear_model)));
    }
    if (out.A == nullptr || out.B == nullptr || out.f == nullptr || out.C == nullptr) {
      throw sdk::Error(std::string(kName) +
                       ": get_linear: A, B, f and C must all point at host buffers");
    }
    const LinearMatrices& m = model_.matrices();
    // Eigen's default storage is column-major, as the ABI asks.
    Eigen::Map<Eigen::MatrixXd>(out.A, m.A.rows(), m.A.cols()) = m.A;
    Eigen::Map<Eigen::MatrixXd>(out.B, m.B.rows(), m.B.cols()) = m.B;
    Eigen::Map<Eigen::VectorXd>(out.f, m.f.size()) = m.f;
    Eigen::Map<Eigen::MatrixXd>(out.C, m.C.rows(), m.C.cols()) = m.C;
    out.ts_s = model_.physics().ts_s;
  }

 private:
  LinearClothModel model_;
};

}  // namespace
}  // namespace clothmpc::linear_com

CLOTHMPC_EXPORT_MODEL(clothmpc::linear_com::LinearComModel, "model/linear_com", "0.1.0",
                      clothmpc::linear_com::kSummary, clothmpc::linear_com::kSchema)
