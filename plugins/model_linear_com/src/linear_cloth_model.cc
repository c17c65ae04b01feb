#include "linear_cloth_model.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::linear_com {
namespace {

constexpr const char* kPrefix = "model/linear_com: ";

// How to give θ without the LUT; appended to every lookup error.
constexpr const char* kHowToGiveExplicitly =
    "give stiffness_n_per_m [kx, ky, kz] (N/m, <= 0), damping_n_s_per_m [bx, by, bz] "
    "(N s/m, <= 0) and delta_l0z_m (m, >= 0) in the model entry";

std::string Num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.12g", v);
  return buffer;
}

[[noreturn]] void Fail(const std::string& message) { throw sdk::Error(kPrefix + message); }

// Refuses what `call` was given, `per_node` values a node of the n-node mesh, when its length
// differs or a value is not finite: "reset: state of 95 values, expected 96 (6 x 16 nodes)",
// "set_external_force: force[3] = nan N; expected a finite number" (`of` and `unit` word it).
void CheckNodeValues(const Eigen::VectorXd& v, int per_node, int n, const std::string& call,
                     const std::string& of, const std::string& name, const std::string& unit) {
  if (v.size() != per_node * n) {
    Fail(call + ": " + of + std::to_string(v.size()) + " values, expected " +
         std::to_string(per_node * n) + " (" + std::to_string(per_node) + " x " +
         std::to_string(n) + " nodes)");
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      Fail(call + ": " + name + "[" + std::to_string(i) + "] = " + Num(v[i]) + unit +
           "; expected a finite number");
    }
  }
}

// The up-to-4 structural neighbours of node k (docs/method.md §1.3: "2-4 structural neighbours").
template <class Visit>
void ForEachNeighbour(const mesh::Grid& grid, int k, Visit&& visit) {
  const int r = k / grid.n_cols;
  const int c = k % grid.n_cols;
  if (c > 0) visit(k - 1);
  if (c + 1 < grid.n_cols) visit(k + 1);
  if (r > 0) visit(k - grid.n_cols);
  if (r + 1 < grid.n_rows) visit(k + grid.n_cols);
}

void CheckGridOrThrow(const mesh::Grid& grid) {
  if (grid.n_rows < 2 || grid.n_cols < 2) {
    Fail("mesh " + std::to_string(grid.n_rows) + "x" + std::to_string(grid.n_cols) +
         " (n_rows x n_cols) is too small; expected at least 2x2 nodes");
  }
}

}  // namespace

const std::vector<std::string>& ParamNames() {
  static const std::vector<std::string> names = {
      "kx_n_per_m",   "ky_n_per_m",   "kz_n_per_m", "bx_n_s_per_m",
      "by_n_s_per_m", "bz_n_s_per_m", "delta_l0z_m"};
  return names;
}

std::vector<double> ToVector(const Params& p) {
  return {p.stiffness_n_per_m.x(), p.stiffness_n_per_m.y(), p.stiffness_n_per_m.z(),
          p.damping_n_s_per_m.x(), p.damping_n_s_per_m.y(), p.damping_n_s_per_m.z(),
          p.delta_l0z_m};
}

Params FromVector(const std::vector<double>& v) {
  if (v.size() != static_cast<size_t>(kNumParams)) {
    Fail("parameter vector of " + std::to_string(v.size()) + " values, expected " +
         std::to_string(kNumParams) + " (" + "kx, ky, kz, bx, by, bz, delta_l0z)");
  }
  Params p;
  p.stiffness_n_per_m = {v[0], v[1], v[2]};
  p.damping_n_s_per_m = {v[3], v[4], v[5]};
  p.delta_l0z_m = v[6];
  return p;
}

void CheckParams(const Params& p) {
  // docs/method.md §1.4: k, b multiply the PSD Laplacian, so they must be <= 0; learning
  // rejects k or b > 0 and z_sum < 0 for the same reason.
  for (int a = 0; a < 3; ++a) {
    const double k = p.stiffness_n_per_m[a];
    if (!std::isfinite(k) || k > 0.0) {
      Fail("stiffness_n_per_m[" + std::to_string(a) + "] (" + ParamNames()[a] + ") = " + Num(k) +
           "; expected a finite number <= 0 (k multiplies the positive-semidefinite graph "
           "Laplacian, docs/method.md §1.4)");
    }
  }
  for (int a = 0; a < 3; ++a) {
    const double b = p.damping_n_s_per_m[a];
    if (!std::isfinite(b) || b > 0.0) {
      Fail("damping_n_s_per_m[" + std::to_string(a) + "] (" + ParamNames()[3 + a] + ") = " +
           Num(b) +
           "; expected a finite number <= 0 (b multiplies the positive-semidefinite graph "
           "Laplacian, docs/method.md §1.4)");
    }
  }
  if (!std::isfinite(p.delta_l0z_m) || p.delta_l0z_m < 0.0) {
    Fail("delta_l0z_m = " + Num(p.delta_l0z_m) + "; expected a finite number >= 0");
  }
}

Eigen::MatrixXd GridLaplacian(const mesh::Grid& grid) {
  CheckGridOrThrow(grid);
  const int n = grid.num_nodes();
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k < n; ++k) {
    ForEachNeighbour(grid, k, [&](int j) {
      L(k, k) += 1.0;
      L(k, j) -= 1.0;
    });
  }
  return L;
}

std::array<int, 6> ControlledCoordinates(const mesh::Grid& grid) {
  const int n = grid.num_nodes();
  const int ul = grid.upper_left();
  const int ur = grid.upper_right();
  return {ul, ur, n + ul, n + ur, 2 * n + ul, 2 * n + ur};
}

std::array<int, 6> OutputCoordinates(const mesh::Grid& grid) {
  const int n = grid.num_nodes();
  const int ll = grid.lower_left();
  const int lr = grid.lower_right();
  return {ll, lr, n + ll, n + lr, 2 * n + ll, 2 * n + lr};
}

Eigen::VectorXd LiftRestShape(const mesh::Grid& grid, const Eigen::VectorXd& positions,
                              double delta_l0z_m) {
  const int n = grid.num_nodes();
  Eigen::VectorXd lifted = positions;
  // docs/method.md §1.3 / §7 item 3: every row except the top one is lifted, so only the
  // vertical links between the top row and the row below get shorter.
  for (int k = 0; k < n - grid.n_cols; ++k) lifted[2 * n + k] += delta_l0z_m;
  return lifted;
}

Eigen::VectorXd BuildConstantTerm(const mesh::Grid& grid, const Physics& physics,
                                  const Params& params, const Eigen::VectorXd& rest_positions) {
  CheckGridOrThrow(grid);
  const int n = grid.num_nodes();
  const int n3 = 3 * n;
  const double m = physics.mass_kg;
  // s = L p̄ with the FULL Laplacian (not L~) and the lifted rest shape (docs/method.md §1.3):
  // f[3N + aN + k] = -(k_a/m) s_k[a] - g [a == z] (§1.4).
  const Eigen::VectorXd rest = LiftRestShape(grid, rest_positions, params.delta_l0z_m);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(2 * n3);
  for (int a = 0; a < 3; ++a) {
    const double k_over_m = params.stiffness_n_per_m[a] / m;
    for (int k = 0; k < n; ++k) {
      double s = 0.0;
      ForEachNeighbour(grid, k, [&](int j) { s += rest[a * n + k] - rest[a * n + j]; });
      f[n3 + a * n + k] = -k_over_m * s - (a == 2 ? physics.gravity_m_per_s2 : 0.0);
    }
  }
  // The controlled velocities stay 0 (docs/method.md §1.4).
  for (int c : ControlledCoordinates(grid)) f[n3 + c] = 0.0;
  return f;
}

LinearMatrices BuildLinearMatrices(const mesh::Grid& grid, const Physics& physics,
                                   const Params& params, const Eigen::VectorXd& rest_positions) {
  CheckGridOrThrow(grid);
  const int n = grid.num_nodes();
  const int n3 = 3 * n;
  const double ts = physics.ts_s;
  const double m = physics.mass_kg;
  const std::array<int, 6> cc = ControlledCoordinates(grid);
  const int ul = grid.upper_left();
  const int ur = grid.upper_right();
  const auto is_controlled = [&](int k) { return k == ul || k == ur; };

  LinearMatrices out;
  // A = [[I, Ts I], [(Ts/m) blkdiag(k)⊗L~, I + (Ts/m) blkdiag(b)⊗L~]] (docs/method.md §1.4),
  // written entry by entry from the neighbour lists instead of forming Kronecker products.
  out.A = Eigen::MatrixXd::Zero(2 * n3, 2 * n3);
  for (int i = 0; i < n3; ++i) {
    out.A(i, i) = 1.0;
    out.A(i, n3 + i) = ts;
    out.A(n3 + i, n3 + i) = 1.0;
  }
  for (int a = 0; a < 3; ++a) {
    const double ks = ts / m * params.stiffness_n_per_m[a];
    const double bs = ts / m * params.damping_n_s_per_m[a];
    for (int k = 0; k < n; ++k) {
      // L~ = L with the rows of the two upper corners zeroed: controlled nodes feel no force,
      // but their columns stay, so free nodes are pulled by them.
      if (is_controlled(k)) continue;
      const int row = n3 + a * n + k;
      ForEachNeighbour(grid, k, [&](int j) {
        out.A(row, a * n + k) += ks;
        out.A(row, a * n + j) -= ks;
        out.A(row, n3 + a * n + k) += bs;
        out.A(row, n3 + a * n + j) -= bs;
      });
    }
  }
  out.B = Eigen::MatrixXd::Zero(2 * n3, 6);
  for (int i = 0; i < 6; ++i) {
    const int c = cc[i];
    // docs/method.md §1.4: a controlled position keeps its identity and moves by u only ...
    out.A.row(c).segment(n3, n3).setZero();
    // ... and its velocity is always 0.
    out.A.row(n3 + c).setZero();
    out.B(c, i) = 1.0;
  }

  out.f = BuildConstantTerm(grid, physics, params, rest_positions);

  out.C = Eigen::MatrixXd::Zero(6, 2 * n3);
  const std::array<int, 6> lc = OutputCoordinates(grid);
  for (int i = 0; i < 6; ++i) out.C(i, lc[i]) = 1.0;
  return out;
}

// ---------------------------------------------------------------------------------------------
// LinearClothModel
// ---------------------------------------------------------------------------------------------

LinearClothModel::LinearClothModel(const mesh::Grid& grid, const Physics& physics,
                                   const Params& params, const Options& options)
    : grid_(grid), physics_(physics), params_(params), options_(options) {
  CheckGridOrThrow(grid_);
  if (!(physics_.ts_s > 0.0) || !std::isfinite(physics_.ts_s)) {
    Fail("Ts = " + Num(physics_.ts_s) + " s; expected a finite number > 0");
  }
  if (!(physics_.mass_kg > 0.0) || !std::isfinite(physics_.mass_kg)) {
    Fail("mass_kg = " + Num(physics_.mass_kg) + "; expected a finite number > 0");
  }
  if (!std::isfinite(physics_.gravity_m_per_s2)) {
    Fail("gravity_m_per_s2 = " + Num(physics_.gravity_m_per_s2) + "; expected a finite number");
  }
  if (!(options_.ts_tolerance_s > 0.0) || !std::isfinite(options_.ts_tolerance_s)) {
    Fail("ts_tolerance_s = " + Num(options_.ts_tolerance_s) + "; expected a finite number > 0");
  }
  CheckParams(params_);
  const int n = num_nodes();
  cc_ = ControlledCoordinates(grid_);
  is_controlled_node_.assign(n, false);
  is_controlled_node_[grid_.upper_left()] = true;
  is_controlled_node_[grid_.upper_right()] = true;
  work_x_L_.resize(6 * n);
  work_next_L_.resize(6 * n);
  work_force_L_.resize(3 * n);
}

void LinearClothModel::RequireReset(const char* what) const {
  if (!is_reset_) {
    Fail(std::string(what) +
         ": reset the model first (no rest shape: the host gave no cloth_width_m and reset "
         "was not called)");
  }
}

void LinearClothModel::RebuildA() {
  // A, B, C do not depend on the rest shape; f does. Build all once, keep the sparse copy that
  // Step() uses: model_linear_com_benchmark (Release, this 2-core machine) measured the sparse
  // update at 0.43 / 1.7 / 5.3 us for n = 4 / 7 / 13 against 1.9 / 19 / 269 us for the dense
  // 6N x 6N product (A has at most 10 non-zeros per row).
  matrices_ = BuildLinearMatrices(grid_, physics_, params_, rest_positions_L_);
  A_sparse_ = matrices_.A.sparseView();
  A_sparse_.makeCompressed();
  ts_f_ = physics_.ts_s * matrices_.f;
}

void LinearClothModel::RebuildF() {
  // Only f depends on p̄; rebuilding just f keeps Reset() O(N) instead of O(N^2).
  matrices_.f = BuildConstantTerm(grid_, physics_, params_, rest_positions_L_);
  ts_f_ = physics_.ts_s * matrices_.f;
}

void LinearClothModel::ResetFlat(double width_m) {
  if (!(width_m > 0.0) || !std::isfinite(width_m)) {
    Fail("cloth width = " + Num(width_m) + " m; expected a finite number > 0");
  }
  // docs/method.md §1.1 create_lin_mesh with yaw 0 (centre at the origin): already in the local
  // frame, since its corner line is along world x.
  const Eigen::VectorXd flat =
      mesh::FlatMesh(grid_, width_m, width_m, Eigen::Vector3d::Zero(), 0.0);
  Reset(flat);
}

void LinearClothModel::Reset(const Eigen::VectorXd& state_W) {
  const int n = num_nodes();
  CheckNodeValues(state_W, 6, n, "reset", "state of ", "state", "");
  // docs/method.md §1.3: the rest shape is the reset mesh expressed in the local frame (cloth in
  // the XZ plane); with local_frame false the world positions are used directly (§1.3, open-
  // loop learning). Absolute positions are rotated: the model is translation invariant.
  const Eigen::Matrix3d R_WL = FrameOf(state_W);
  Eigen::VectorXd rest(3 * n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d p_L = R_WL.transpose() * mesh::NodePosition(state_W, n, k);
    rest[k] = p_L.x();
    rest[n + k] = p_L.y();
    rest[2 * n + k] = p_L.z();
  }
  const bool first = !is_reset_;
  rest_positions_L_ = rest;
  state_W_ = state_W;
  pending_force_W_.reset();
  if (first) {
    RebuildA();
  } else {
    RebuildF();
  }
  is_reset_ = true;
}

void LinearClothModel::SetState(const Eigen::VectorXd& state_W) {
  RequireReset("set_state");
  CheckNodeValues(state_W, 6, num_nodes(), "set_state", "state of ", "state", "");
  state_W_ = state_W;
  pending_force_W_.reset();
}

const Eigen::VectorXd& LinearClothModel::state() const {
  RequireReset("get_state");
  return state_W_;
}

void LinearClothModel::SetParams(const Params& params) {
  CheckParams(params);
  params_ = params;
  if (is_reset_) RebuildA();
}

void LinearClothModel::SetExternalForce(const Eigen::VectorXd& force_W) {
  CheckNodeValues(force_W, 3, num_nodes(), "set_external_force", "", "force", " N");
  pending_force_W_ = force_W;
}

const LinearMatrices& LinearClothModel::matrices() const {
  RequireReset("get_linear");
  return matrices_;
}

Eigen::Matrix3d LinearClothModel::FrameOf(const Eigen::VectorXd& state_W) const {
  if (!options_.local_frame) return Eigen::Matrix3d::Identity();
  const int n = num_nodes();
  mesh::CornerPair upper;
  upper.left_W = mesh::NodePosition(state_W, n, grid_.upper_left());
  upper.right_W = mesh::NodePosition(state_W, n, grid_.upper_right());
  try {
    return mesh::LocalFrame(upper);  // docs/method.md §1.6: R_cl = [X Y Z]
  } catch (const std::exception& e) {
    Fail(e.what());
  }
}

void LinearClothModel::AdvanceLocal(const Eigen::VectorXd& x_L, const Vector6d& u_L,
                                    const Eigen::VectorXd* force_L,
                                    Eigen::VectorXd& next_L) const {
  const int n = num_nodes();
  // x+ = A x + B u + Ts f: Ts multiplies f (docs/method.md §1.4, §7 item 5).
  next_L.noalias() = A_sparse_ * x_L;
  next_L += ts_f_;
  for (int i = 0; i < 6; ++i) next_L[cc_[i]] += u_L[i];  // B u: B[cc[i], i] = 1
  if (force_L != nullptr) {
    const double scale = physics_.ts_s / physics_.mass_kg;
    for (int a = 0; a < 3; ++a) {
      for (int k = 0; k < n; ++k) {
        // Controlled nodes feel no force: their velocity stays 0 (docs/method.md §1.4).
        if (!is_controlled_node_[k]) next_L[3 * n + a * n + k] += scale * (*force_L)[a * n + k];
      }
    }
  }
}

void LinearClothModel::Step(const mesh::CornerPair& grasp_W, double dt_s) {
  RequireReset("step");
  if (!std::isfinite(dt_s) || std::abs(dt_s - physics_.ts_s) > options_.ts_tolerance_s) {
    Fail("step dt_s = " + Num(dt_s) + " s, but the model is discrete at Ts = " +
         Num(physics_.ts_s) + " s (allowed |dt_s - Ts| <= " + Num(options_.ts_tolerance_s) +
         " s)");
  }
  if (!grasp_W.left_W.allFinite() || !grasp_W.right_W.allFinite()) {
    Fail("step: the grasp holds a non-finite coordinate");
  }
  const int n = num_nodes();
  // docs/method.md §1.6: A, B, f are never rotated; the state is rotated into the local frame
  // of the CURRENT upper corners, stepped, and rotated back.
  const Eigen::Matrix3d R_WL = FrameOf(state_W_);
  const Eigen::Matrix3d R_LW = R_WL.transpose();
  const Eigen::Vector3d left_W = mesh::NodePosition(state_W_, n, grid_.upper_left());
  const Eigen::Vector3d right_W = mesh::NodePosition(state_W_, n, grid_.upper_right());
  // u = per-step displacement of the upper corners, in the local frame (docs/method.md §1.2).
  const Eigen::Vector3d du_left_L = R_LW * (grasp_W.left_W - left_W);
  const Eigen::Vector3d du_right_L = R_LW * (grasp_W.right_W - right_W);
  Vector6d u_L;
  u_L << du_left_L.x(), du_right_L.x(), du_left_L.y(), du_right_L.y(), du_left_L.z(),
      du_right_L.z();

  work_x_L_ = state_W_;
  mesh::RotateState(work_x_L_, n, R_LW);
  const Eigen::VectorXd* force_L = nullptr;
  if (pending_force_W_.has_value()) {
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d F_W((*pending_force_W_)[k], (*pending_force_W_)[n + k],
                                (*pending_force_W_)[2 * n + k]);
      const Eigen::Vector3d F_L = R_LW * F_W;
      work_force_L_[k] = F_L.x();
      work_force_L_[n + k] = F_L.y();
      work_force_L_[2 * n + k] = F_L.z();
    }
    force_L = &work_force_L_;
  }
  AdvanceLocal(work_x_L_, u_L, force_L, work_next_L_);
  mesh::RotateState(work_next_L_, n, R_WL);
  state_W_.swap(work_next_L_);
  pending_force_W_.reset();  // held for one step only
}

// ---------------------------------------------------------------------------------------------
// The LUT (docs/method.md §1.8)
// ---------------------------------------------------------------------------------------------

std::vector<LutRow> ReadParamsLut(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    Fail("parameter LUT \"" + path.string() + "\" does not exist or is not a file");
  }
  // The mpc_node copy has no header; the tfm_matlab copy starts with `MdlSz,Ts,...`.
  bool has_header = false;
  {
    std::ifstream in(path);
    std::string first;
    while (std::getline(in, first)) {
      const size_t b = first.find_first_not_of(" \t\r");
      if (b == std::string::npos) continue;
      has_header = std::isalpha(static_cast<unsigned char>(first[b])) != 0;
      break;
    }
  }
  NumericTable table;
  try {
    CsvOptions options;
    options.has_header = has_header;
    options.expected_cols = 9;
    table = ReadNumericCsv(path, options);
  } catch (const std::exception& e) {
    Fail(std::string("parameter LUT: ") + e.what() +
         " (columns: n, Ts, kx, ky, kz, bx, by, bz, delta_l0z)");
  }
  std::vector<LutRow> rows;
  rows.reserve(table.rows.size());
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const std::vector<double>& v = table.rows[i];
    if (v[0] != std::floor(v[0]) || v[0] < 2) {
      Fail("parameter LUT \"" + path.string() + "\": data row " + std::to_string(i + 1) +
           " has n = " + Num(v[0]) + "; expected an integer >= 2");
    }
    LutRow row;
    row.n = static_cast<int>(v[0]);
    row.ts_s = v[1];
    row.params = FromVector({v[2], v[3], v[4], v[5], v[6], v[7], v[8]});
    rows.push_back(row);
  }
  return rows;
}

namespace {

std::string ListRows(const std::vector<LutRow>& rows) {
  if (rows.empty()) return "none";
  std::string out;
  for (const LutRow& r : rows) {
    if (!out.empty()) out += ", ";
    out += "(" + std::to_string(r.n) + ", " + Num(r.ts_s) + ")";
  }
  return out;
}

}  // namespace

Params LookupParams(const std::vector<LutRow>& rows, const std::filesystem::path& path, int n,
                    double ts_s, double ts_tolerance_s) {
  const LutRow* found = nullptr;
  for (const LutRow& r : rows) {
    // docs/method.md §7 item 18: the authors matched Ts by exact float equality; we use a
    // tolerance so that 0.02 read from a config matches 0.02 read from the CSV.
    if (r.n != n || !(std::abs(r.ts_s - ts_s) <= ts_tolerance_s)) continue;
    if (found != nullptr) {
      Fail("parameter LUT \"" + path.string() + "\" has two rows for n = " + std::to_string(n) +
           ", Ts = " + Num(ts_s) + " s within " + Num(ts_tolerance_s) + " s: Ts = " +
           Num(found->ts_s) + " and " + Num(r.ts_s) + "; lower ts_tolerance_s");
    }
    found = &r;
  }
  if (found == nullptr) {
    Fail("parameter LUT \"" + path.string() + "\" has no row for n = " + std::to_string(n) +
         ", Ts = " + Num(ts_s) + " s (|dTs| <= " + Num(ts_tolerance_s) +
         " s); rows (n, Ts) present: " + ListRows(rows) + "; " + kHowToGiveExplicitly +
         ", or use a listed (n, Ts)");
  }
  return found->params;
}

Params ResolveParams(const ExplicitParams& given, const mesh::Grid& grid, double ts_s,
                     double ts_tolerance_s, const std::filesystem::path& lut_path) {
  Params params;
  if (!given.complete()) {
    const std::string needed = "needed for n = " + std::to_string(grid.n_rows) +
                               ", Ts = " + Num(ts_s) +
                               " s because stiffness_n_per_m, damping_n_s_per_m and "
                               "delta_l0z_m are not all given";
    if (lut_path.empty()) {
      Fail("no parameter LUT (" + needed +
           "): lut_file is empty and the host has no data pack (data_dir); set lut_file, or " +
           kHowToGiveExplicitly);
    }
    std::error_code ec;
    if (!std::filesystem::exists(lut_path, ec)) {
      Fail("parameter LUT \"" + lut_path.string() + "\" not found (" + needed + "); set " +
           "lut_file, or " + kHowToGiveExplicitly);
    }
    if (grid.n_rows != grid.n_cols) {
      Fail("parameter LUT \"" + lut_path.string() + "\" has rows only for square meshes, this " +
           "mesh is " + std::to_string(grid.n_rows) + "x" + std::to_string(grid.n_cols) +
           " (n_rows x n_cols); " + kHowToGiveExplicitly);
    }
    params = LookupParams(ReadParamsLut(lut_path), lut_path, grid.n_rows, ts_s, ts_tolerance_s);
  }
  if (given.stiffness_n_per_m) params.stiffness_n_per_m = *given.stiffness_n_per_m;
  if (given.damping_n_s_per_m) params.damping_n_s_per_m = *given.damping_n_s_per_m;
  if (given.delta_l0z_m) params.delta_l0z_m = *given.delta_l0z_m;
  CheckParams(params);
  return params;
}

}  // namespace clothmpc::linear_com
