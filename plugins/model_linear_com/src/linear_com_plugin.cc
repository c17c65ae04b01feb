// model/linear_com: the linear control-oriented model (COM) of the paper, Sec. III-A, as an
// SDK model plug-in. Parses and checks the component entry, resolves θ (explicit values over
// the authors' LUT, docs/method.md §1.8) and forwards to LinearClothModel.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"
#include "linear_cloth_model.h"

namespace clothmpc::linear_com {
namespace {

constexpr const char* kName = "model/linear_com";

// The options of the component entry (the host strips "plugin" before validating it).
const sdk::OptionTable& Table() {
  // Both gains multiply the positive-semidefinite graph Laplacian, so they are <= 0.
  static const std::string kGains =
      "an array of 3 numbers, each <= 0 (they multiply the positive-semidefinite graph "
      "Laplacian, docs/method.md §1.4)";
  static const sdk::OptionTable table =
      sdk::OptionTable(kName,
                       "Linear mass-spring-damper COM (paper Sec. III-A; docs/method.md §1). "
                       "Explicit stiffness, damping and delta_l0z override the authors' LUT row "
                       "of (n_rows, Ts).")
          .Closed()
          .Integer("n_rows", 4, "nodes per column of the mesh (n in the paper for a square mesh)")
          .Min(2)
          .Integer("n_cols", 0, "nodes per row; 0 = n_rows (square mesh); else >= 2")
          .Min(2).OrZero("= n_rows")
          .Numbers("stiffness_n_per_m", sdk::kNoDefault, "N/m",
                   "[kx, ky, kz] in the local cloth frame, <= 0 (they multiply the graph "
                   "Laplacian); overrides the LUT")
          .Items(3, 3).Max(0).Expect(kGains, "a number <= 0 (" + kGains + ")")
          .Numbers("damping_n_s_per_m", sdk::kNoDefault, "N s/m",
                   "[bx, by, bz] in the local cloth frame, <= 0; overrides the LUT")
          .Items(3, 3).Max(0).Expect(kGains, "a number <= 0 (" + kGains + ")")
          .Number("delta_l0z_m", sdk::kNoDefault, "m",
                  "Δl0z (z_sum): lift of every non-top row of the rest shape; overrides the LUT")
          .Min(0)
          .String("lut_file", "",
                  "parameter LUT (n, Ts, kx, ky, kz, bx, by, bz, dl0z; no header); relative "
                  "paths resolve against the config folder; \"\" = "
                  "<data_dir>/model/ThetaMdl_LUT.csv")
          .Number("ts_tolerance_s", 1e-06, "s",
                  "tolerance when matching Ts to the LUT and dt to Ts")
          .Above(0)
          .Number("mass_kg", 0.1, "kg", "mass of every node (the same for every n)").Above(0)
          .Number("gravity_m_per_s2", 9.8, "m/s^2", "gravity, along local -z").Min(0)
          .Boolean("local_frame", true,
                   "true: step in the local cloth frame of the upper corners (docs/method.md "
                   "§1.6); false: world frame, as the open-loop learning rollouts");
  return table;
}

constexpr const char* kSummary =
    "linear mass-spring-damper COM (Luque et al. Sec. III-A); parameters from the authors' LUT "
    "or explicit";

// A mesh size: A is dense 6N x 6N (n = 1000 already needs ~288 TB), so a larger value is a
// typo; reported after the table's own check, as "an integer <= 1000".
int MeshSize(const sdk::Entry& read, const std::string& key) {
  if (read.Has(key) && read.Raw(key).is_number_integer() &&
      read.Raw(key).get<long long>() > 1000) {
    read.Fail(key, "an integer <= 1000");
  }
  return read.Integer(key);
}

LinearClothModel BuildModel(const nlohmann::json& entry, const sdk::Context& context) {
  const sdk::Entry read(Table(), entry);
  mesh::Grid grid;
  grid.n_rows = MeshSize(read, "n_rows");
  grid.n_cols = MeshSize(read, "n_cols");
  if (grid.n_cols == 0) grid.n_cols = grid.n_rows;  // 0 = square mesh
  if (!(context.ts_s > 0.0) || !std::isfinite(context.ts_s)) {
    throw sdk::Error(std::string(kName) + ": context ts_s = " + sdk::NumberText(context.ts_s) +
                     " s (the host's /controller/ts_s); expected a number > 0: the model is "
                     "discrete at Ts");
  }
  Physics physics;
  physics.ts_s = context.ts_s;
  physics.mass_kg = read.Number("mass_kg");
  physics.gravity_m_per_s2 = read.Number("gravity_m_per_s2");
  LinearClothModel::Options options;
  options.ts_tolerance_s = read.Number("ts_tolerance_s");
  options.local_frame = read.Boolean("local_frame");

  ExplicitParams given;
  const auto gains = [&](const std::string& key) -> std::optional<Eigen::Vector3d> {
    if (!read.Has(key)) return std::nullopt;
    const std::vector<double> v = read.Numbers(key);
    return Eigen::Vector3d(v[0], v[1], v[2]);
  };
  given.stiffness_n_per_m = gains("stiffness_n_per_m");
  given.damping_n_s_per_m = gains("damping_n_s_per_m");
  given.delta_l0z_m = read.OptionalNumber("delta_l0z_m");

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
  // Before any reset the rest shape is the flat square of the reference width (docs/method.md
  // §1.1, create_lin_mesh with yaw 0); without a width, step/get_linear ask for a reset.
  if (context.cloth_width_m > 0.0) model.ResetFlat(context.cloth_width_m);
  return model;
}

/// The COM behind the SDK model interface. World-frame state in, world-frame state out; the
/// linear matrices are those of the local cloth frame (docs/method.md §1.6).
class LinearComModel final : public sdk::Model {
 public:
  /// Reads the component entry (see Table()) and the context (ts_s, data_dir, config_dir,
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

  void SetState(const double* state) override {
    model_.SetState(Eigen::Map<const Eigen::VectorXd>(state, 6 * model_.num_nodes()));
  }

  void GetState(double* state) const override {
    const Eigen::VectorXd& x = model_.state();
    std::copy(x.data(), x.data() + x.size(), state);
  }

  void Step(const clothmpc_grasp& grasp, double dt_s) override {
    model_.Step({Eigen::Vector3d(grasp.left_W), Eigen::Vector3d(grasp.right_W)}, dt_s);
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
                      clothmpc::linear_com::kSummary,
                      clothmpc::linear_com::Table().schema_text())
