#include "fem_cloth.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace clothmpc::fem_som {

namespace {

using Triplet = Eigen::Triplet<double>;
using Sparse = Eigen::SparseMatrix<double>;

// Bilinear quad, local node a at (ξ_a, η_a): N_a = ¼(1 + ξ_a ξ)(1 + η_a η).
constexpr double kXi[4] = {-1, 1, 1, -1};
constexpr double kEta[4] = {-1, -1, 1, 1};

struct GaussData {
  double N[4], dxi[4], deta[4];
};

std::array<GaussData, 4> MakeGauss() {
  std::array<GaussData, 4> g{};
  const double q = 1.0 / std::sqrt(3.0);
  const double pts[4][2] = {{-q, -q}, {q, -q}, {q, q}, {-q, q}};
  for (int p = 0; p < 4; ++p) {
    for (int a = 0; a < 4; ++a) {
      const double xi = pts[p][0], eta = pts[p][1];
      g[p].N[a] = 0.25 * (1 + kXi[a] * xi) * (1 + kEta[a] * eta);
      g[p].dxi[a] = 0.25 * kXi[a] * (1 + kEta[a] * eta);
      g[p].deta[a] = 0.25 * kEta[a] * (1 + kXi[a] * xi);
    }
  }
  return g;
}

Eigen::Vector3d Node(const Eigen::VectorXd& phi, int n, int k) {
  return {phi[k], phi[n + k], phi[2 * n + k]};
}

// One run of a node's outer product: entries (a, b .. b + length - 1), consecutive in the
// band's storage, each + w (x_a x_b + y_a y_b + z_a z_b) as the entry-by-entry sum had it.
inline void AddRun(double* __restrict s, const double* __restrict x, const double* __restrict y,
                   const double* __restrict z, int length, double w, double xa, double ya, double za) {
  for (int t = 0; t < length; ++t) s[t] += w * (xa * x[t] + ya * y[t] + za * z[t]);
}

}  // namespace

FemCloth::FemCloth(int n_rows, int n_cols, const Eigen::VectorXd& reference,
                   std::vector<int> fixed, const FemParameters& p)
    : n_rows_(n_rows), n_cols_(n_cols), reference_(reference), fixed_(std::move(fixed)), p_(p) {
  if (n_rows < 3 || n_cols < 3) throw std::invalid_argument("the FEM cloth needs at least 3x3 nodes");
  if (reference.size() != 3 * num_nodes()) throw std::invalid_argument("reference of the wrong size");
  is_fixed_.assign(num_nodes(), 0);
  for (int k : fixed_) is_fixed_[k] = 1;
  phi_ = reference_;
  phi_dot_ = Eigen::VectorXd::Zero(3 * num_nodes());
  BuildOperators();
}

void FemCloth::BuildOperators() {
  const int n = num_nodes();
  const std::array<GaussData, 4> gauss = MakeGauss();
  mass_ = Eigen::VectorXd::Zero(n);
  std::vector<Triplet> lap;
  // Per-node accumulators of the quasi-isometry constraints: pair -> coefficient.
  std::vector<std::map<std::pair<int, int>, double>> str_xi(n), str_eta(n), angle(n);
  struct GpRecord {
    int nodes[4];
    double dS;
    const GaussData* g;
  };
  std::vector<GpRecord> records;
  for (int r = 0; r + 1 < n_rows_; ++r) {
    for (int c = 0; c + 1 < n_cols_; ++c) {
      const int nodes[4] = {r * n_cols_ + c, r * n_cols_ + c + 1, (r + 1) * n_cols_ + c + 1,
                            (r + 1) * n_cols_ + c};
      for (const GaussData& g : gauss) {
        Eigen::Vector3d px = Eigen::Vector3d::Zero(), pe = Eigen::Vector3d::Zero();
        for (int a = 0; a < 4; ++a) {
          px += g.dxi[a] * Node(reference_, n, nodes[a]);
          pe += g.deta[a] * Node(reference_, n, nodes[a]);
        }
        // Reference metric: E, F, G; dS = sqrt(EG - F²) (Gauss weights are 1).
        const double E = px.dot(px), F = px.dot(pe), G = pe.dot(pe);
        const double det = E * G - F * F;
        if (!(det > 0)) throw std::invalid_argument("degenerate reference element (zero area)");
        const double dS = std::sqrt(det);
        for (int a = 0; a < 4; ++a) {
          mass_[nodes[a]] += g.N[a] * dS;  // row sum of the consistent mass
          for (int b = 0; b < 4; ++b) {
            // Surface gradient through the metric inverse: [Nξ Nη] g⁻¹ [Nξ; Nη].
            const double v = (G * g.dxi[a] * g.dxi[b] - F * (g.dxi[a] * g.deta[b] + g.deta[a] * g.dxi[b]) +
                              E * g.deta[a] * g.deta[b]) / det;
            lap.emplace_back(nodes[a], nodes[b], v * dS);
          }
        }
        GpRecord rec;
        std::copy(nodes, nodes + 4, rec.nodes);
        rec.dS = dS;
        rec.g = &g;
        records.push_back(rec);
      }
    }
  }
  L_.resize(n, n);
  L_.setFromTriplets(lap.begin(), lap.end());
  const Eigen::VectorXd minv = mass_.cwiseInverse();
  Kben_ = Sparse(L_.transpose() * minv.asDiagonal() * L_);

  // Constraints (docs/method.md §3): stretch along ξ and η at interior nodes, angle at
  // interior nodes and the four corners, the squared length of every boundary edge.
  for (const GpRecord& rec : records) {
    for (int l = 0; l < 4; ++l) {
      const int node = rec.nodes[l];
      const double w = rec.g->N[l] * rec.dS;
      for (int a = 0; a < 4; ++a) {
        for (int b = 0; b < 4; ++b) {
          const std::pair<int, int> key{rec.nodes[a], rec.nodes[b]};
          str_xi[node][key] += w * rec.g->dxi[a] * rec.g->dxi[b];
          str_eta[node][key] += w * rec.g->deta[a] * rec.g->deta[b];
          angle[node][key] += w * 0.5 * (rec.g->dxi[a] * rec.g->deta[b] + rec.g->deta[a] * rec.g->dxi[b]);
        }
      }
    }
  }
  auto add = [&](const std::map<std::pair<int, int>, double>& terms, double weight) {
    QuadraticConstraint c;
    bool touches_free = false;
    for (const auto& [pair, coef] : terms) {
      c.pairs.push_back({pair.first, pair.second});
      c.coef.push_back(coef * weight);
      touches_free = touches_free || !is_fixed_[pair.first] || !is_fixed_[pair.second];
    }
    if (touches_free) constraints_.push_back(std::move(c));
  };
  auto interior = [&](int k) {
    const int r = k / n_cols_, c = k % n_cols_;
    return r > 0 && r + 1 < n_rows_ && c > 0 && c + 1 < n_cols_;
  };
  auto corner = [&](int k) {
    return k == 0 || k == n_cols_ - 1 || k == n - n_cols_ || k == n - 1;
  };
  for (int k = 0; k < n; ++k) {
    if (interior(k)) {
      add(str_xi[k], 1.0 / mass_[k]);
      add(str_eta[k], 1.0 / mass_[k]);
    }
    if (interior(k) || corner(k)) add(angle[k], 1.0 / mass_[k]);
  }
  auto edge = [&](int i, int j) {
    add({{{i, i}, 1.0}, {{j, j}, 1.0}, {{i, j}, -1.0}, {{j, i}, -1.0}}, 1.0);
  };
  for (int c = 0; c + 1 < n_cols_; ++c) {
    edge(c, c + 1);
    edge((n_rows_ - 1) * n_cols_ + c, (n_rows_ - 1) * n_cols_ + c + 1);
  }
  for (int r = 0; r + 1 < n_rows_; ++r) {
    edge(r * n_cols_, (r + 1) * n_cols_);
    edge(r * n_cols_ + n_cols_ - 1, (r + 1) * n_cols_ + n_cols_ - 1);
  }
  // Order the constraints along the mesh (by the middle of the nodes each touches) so that
  // J M⁻¹ Jᵀ is banded: the projection factorises it in its natural order.
  auto centre = [](const QuadraticConstraint& c) {
    int lo = c.pairs.front()[0], hi = lo;
    for (const auto& p : c.pairs) {
      lo = std::min({lo, p[0], p[1]});
      hi = std::max({hi, p[0], p[1]});
    }
    return lo + hi;
  };
  std::stable_sort(constraints_.begin(), constraints_.end(),
                   [&](const QuadraticConstraint& a, const QuadraticConstraint& b) {
                     return centre(a) < centre(b);
                   });
  // Targets and scales. A target that is zero (the angles of a rectangular mesh) is measured
  // against the mean stretch target, not ignored as the authors' relative test does.
  double typical = 0;
  int count = 0;
  for (QuadraticConstraint& c : constraints_) {
    c.target = Evaluate(c, reference_);
    if (std::abs(c.target) > 1e-12) {
      typical += std::abs(c.target);
      ++count;
    }
  }
  typical = count > 0 ? typical / count : 1.0;
  for (QuadraticConstraint& c : constraints_) c.scale = std::abs(c.target) > 1e-6 ? std::abs(c.target) : typical;
  BuildProjectionPattern();
  SetParameters(p_);
}

void FemCloth::UpdateNodeWeights() {
  const int n = num_nodes();
  node_weight_.resize(n);
  // The projection weights nodes by their inverse inertia; ρ is common to all nodes and
  // cancels, so an extra mass m enters as m / ρ of area.
  for (int k = 0; k < n; ++k) {
    const double extra = extra_mass_.size() == n ? extra_mass_[k] / p_.rho_kg_per_m2 : 0.0;
    node_weight_[k] = is_fixed_[k] ? 0.0 : 1.0 / (extra_mass_.size() == n ? mass_[k] + extra : mass_[k]);
  }
}

void FemCloth::SetExtraNodeMass(const Eigen::VectorXd& extra_kg) {
  if (extra_kg.size() != num_nodes() || (extra_kg.array() < 0).any() || !extra_kg.allFinite()) {
    throw std::invalid_argument("extra node masses: expected " + std::to_string(num_nodes()) + " finite values >= 0 kg");
  }
  if ((extra_kg.array() == 0).all()) {
    extra_mass_.resize(0);
  } else {
    extra_mass_ = extra_kg;
  }
  UpdateNodeWeights();
  factorised_h_ = -1;
}

void FemCloth::SetParameters(const FemParameters& p) {
  p_ = p;
  const Sparse M = Sparse(mass_.asDiagonal());
  D_ = p_.alpha_per_s * M + p_.beta_s * Kben_;
  K_ = p_.bending * Kben_;
  if (extra_mass_.size() > 0) UpdateNodeWeights();  // the extra mass weighs m / ρ
  factorised_h_ = -1;
}

void FemCloth::SetState(const Eigen::VectorXd& positions, const Eigen::VectorXd& velocities) {
  phi_ = positions;
  phi_dot_ = velocities;
}

double FemCloth::Evaluate(const QuadraticConstraint& c, const Eigen::VectorXd& phi) const {
  const int n = num_nodes();
  double v = 0;
  for (size_t i = 0; i < c.pairs.size(); ++i) {
    v += c.coef[i] * Node(phi, n, c.pairs[i][0]).dot(Node(phi, n, c.pairs[i][1]));
  }
  return v;
}

double FemCloth::MaxConstraintErrorPercent() const {
  double worst = 0;
  for (const QuadraticConstraint& c : constraints_) {
    worst = std::max(worst, 100.0 * std::abs(Evaluate(c, phi_) - c.target) / c.scale);
  }
  return worst;
}

double FemCloth::Energy() const {
  const int n = num_nodes();
  double e = 0;
  for (int k = 0; k < n; ++k) {
    const double extra = extra_mass_.size() == n ? extra_mass_[k] : 0.0;
    e += 0.5 * (p_.rho_kg_per_m2 * mass_[k] + extra) * Node(phi_dot_, n, k).squaredNorm();
    e += (p_.delta_kg_per_m2 * mass_[k] + extra) * p_.gravity_m_per_s2 * phi_[2 * n + k];
  }
  return e;
}

void FemCloth::Factorise(double h) {
  const Sparse M = Sparse(mass_.asDiagonal());
  const Sparse inertia = extra_mass_.size() == 0 ? Sparse(p_.rho_kg_per_m2 * M)
                                                 : Sparse((p_.rho_kg_per_m2 * mass_ + extra_mass_).asDiagonal());
  const Sparse A = inertia + h * D_ + h * h * K_;
  implicit_.compute(A);  // factorised once per mesh and step size
  implicit_rhs_ = inertia + h * D_;  // and the right-hand side's ρM + hD with it
  if (implicit_.info() != Eigen::Success) throw std::runtime_error("FEM implicit matrix is not positive definite");
  factorised_h_ = h;
}

void FemCloth::Step(const Eigen::VectorXd& targets, double dt, const Eigen::VectorXd& external_force) {
  const int sub = std::max(1, p_.substeps);
  const double h = dt / sub;
  const int n = num_nodes();
  Eigen::VectorXd start(3 * fixed_.size());
  for (size_t i = 0; i < fixed_.size(); ++i) {
    for (int a = 0; a < 3; ++a) start[3 * i + a] = phi_[a * n + fixed_[i]];
  }
  for (int s = 1; s <= sub; ++s) {
    const Eigen::VectorXd t = start + (targets - start) * (static_cast<double>(s) / sub);
    SubStep(t, h, external_force);
  }
}

void FemCloth::SubStep(const Eigen::VectorXd& targets, double h, const Eigen::VectorXd& f_ext) {
  if (std::abs(h - factorised_h_) > 1e-15) Factorise(h);
  const int n = num_nodes();
  const Eigen::VectorXd phi_prev = phi_;
  const bool extra = extra_mass_.size() == n;
  const Sparse& B = implicit_rhs_;
  // 1. Unconstrained implicit Euler per coordinate (the paper's FEM cloth, Sec. III-B):
  //    (ρM + hD + h²K) φ* = h² F_g + h ρ M φ̇ + (ρM + hD) φ, with the extra point masses
  //    added to ρM and to the weight.
  for (int a = 0; a < 3; ++a) {
    Eigen::VectorXd rhs = B * phi_.segment(a * n, n) +
                          h * p_.rho_kg_per_m2 * mass_.cwiseProduct(phi_dot_.segment(a * n, n));
    if (extra) rhs += h * extra_mass_.cwiseProduct(phi_dot_.segment(a * n, n));
    if (a == 2) rhs -= h * h * p_.delta_kg_per_m2 * p_.gravity_m_per_s2 * mass_;
    if (a == 2 && extra) rhs -= h * h * p_.gravity_m_per_s2 * extra_mass_;
    if (f_ext.size() == 3 * n) rhs += h * h * f_ext.segment(a * n, n);
    phi_.segment(a * n, n) = implicit_.solve(rhs);
  }
  // 2. The grasp: the fixed nodes are where the robot holds them.
  for (size_t i = 0; i < fixed_.size(); ++i) {
    for (int a = 0; a < 3; ++a) phi_[a * n + fixed_[i]] = targets[3 * i + a];
  }
  // 3. Projection onto the constraints.
  Project(h);
  phi_dot_ = (phi_ - phi_prev) / h;
}

void FemCloth::BuildProjectionPattern() {
  const int n = num_nodes(), m = num_constraints();
  // Slots: the distinct (row, node) pairs of every constraint.
  std::vector<std::vector<int>> column_slots(n);  // node -> slots in its column
  slot_row_.clear();
  slot_node_.clear();
  fill_terms_.clear();
  fill_begin_.clear();
  for (int i = 0; i < m; ++i) {
    std::map<int, int> slot_of;
    auto slot = [&](int node) {
      auto it = slot_of.find(node);
      if (it != slot_of.end()) return it->second;
      const int s = static_cast<int>(slot_row_.size());
      slot_row_.push_back(i);
      slot_node_.push_back(node);
      column_slots[node].push_back(s);
      slot_of.emplace(node, s);
      return s;
    };
    // ∂(coef φ_a·φ_b)/∂φ_a = coef φ_b, and /∂φ_b = coef φ_a: one term per (slot, other
    // node) with the coefficients of (a, b) and (b, a) summed.
    const QuadraticConstraint& c = constraints_[i];
    std::map<std::pair<int, int>, double> terms;
    for (size_t q = 0; q < c.pairs.size(); ++q) {
      const int a = c.pairs[q][0], b = c.pairs[q][1];
      terms[{slot(a), b}] += c.coef[q];
      terms[{slot(b), a}] += c.coef[q];
    }
    for (const auto& [key, coef] : terms) {
      if (coef == 0.0) continue;
      // The map is ordered by slot and the slots of row i follow those of row i - 1.
      while (static_cast<int>(fill_begin_.size()) <= key.first) fill_begin_.push_back(static_cast<int>(fill_terms_.size()));
      fill_terms_.push_back({key.second, coef});
    }
  }
  const int slots = static_cast<int>(slot_row_.size());
  while (static_cast<int>(fill_begin_.size()) <= slots) fill_begin_.push_back(static_cast<int>(fill_terms_.size()));
  node_slot_begin_.assign(1, 0);  // every node's slots (the grasped ones' too), ascending
  node_slots_.clear();
  for (int k = 0; k < n; ++k) {
    node_slots_.insert(node_slots_.end(), column_slots[k].begin(), column_slots[k].end());
    node_slot_begin_.push_back(static_cast<int>(node_slots_.size()));
  }
  row_begin_.assign(m + 1, 0);  // the slots were made row after row
  for (int s = 0; s < slots; ++s) row_begin_[slot_row_[s] + 1] = s + 1;
  for (int i = 0; i < m; ++i) row_begin_[i + 1] = std::max(row_begin_[i + 1], row_begin_[i]);
  jac_.assign(3 * static_cast<size_t>(slots), 0.0);
  weighted_jac_.assign(3 * static_cast<size_t>(slots), 0.0);
  UpdateNodeWeights();
  BuildSchurPattern(column_slots);
}

void FemCloth::BuildSchurPattern(const std::vector<std::vector<int>>& column_slots) {
  const int n = num_nodes(), m = num_constraints();
  // S = Σ_d J_d W J_dᵀ: entry (i, j) collects, over the free nodes k both rows touch,
  // w_k Σ_d J_d(i, k) J_d(j, k). Only the lower triangle is stored (SimplicialLDLT reads it).
  // Only the lower band is stored; the bandwidth comes from the constraint order.
  int bandwidth = 0;
  for (int k = 0; k < n; ++k) {
    if (is_fixed_[k]) continue;
    for (int sa : column_slots[k]) {
      for (int sb : column_slots[k]) bandwidth = std::max(bandwidth, slot_row_[sa] - slot_row_[sb]);
    }
  }
  schur_.Resize(m, bandwidth);
  std::vector<int> first(m);
  for (int i = 0; i < m; ++i) first[i] = i;
  free_nodes_.clear();
  column_begin_.assign(1, 0);
  column_slots_.clear();
  schur_runs_.clear();
  run_begin_.assign(1, 0);
  size_t longest = 0;
  for (int k = 0; k < n; ++k) {
    if (is_fixed_[k]) continue;
    const std::vector<int>& col = column_slots[k];  // slots of one node: ascending rows
    free_nodes_.push_back(k);
    // The node's slots with the row between two of its runs of rows as an empty slot (-1,
    // J = 0; a node's rows come in threes with one-row gaps), so that the outer product's
    // runs are long (an interior node: 459 entries in 54 runs, was 378 in 135). An empty
    // slot's entries add w (x_a 0 + y_a 0 + z_a 0) = ±0, which leaves S unchanged bit for
    // bit: S starts at +0 and a sum is -0 only if both terms are, so S never holds -0 and
    // S + (±0) is S. Those entries lie in the band (between rows of the node) and, where
    // left of a row's first structural non-zero (schur_first_), stay +0.
    std::vector<int> padded, rows;
    for (const int s : col) {
      constexpr int kMaxGap = 1;
      const int row = slot_row_[s];
      if (!rows.empty() && row - rows.back() - 1 <= kMaxGap) {
        for (int gap = rows.back() + 1; gap < row; ++gap) {
          padded.push_back(-1);
          rows.push_back(gap);
        }
      }
      padded.push_back(s);
      rows.push_back(row);
    }
    column_slots_.insert(column_slots_.end(), padded.begin(), padded.end());
    column_begin_.push_back(static_cast<int>(column_slots_.size()));
    longest = std::max(longest, padded.size());
    for (size_t a = 0; a < padded.size(); ++a) {
      if (padded[a] < 0) continue;
      for (size_t b = 0; b <= a; ++b) {
        if (padded[b] >= 0) first[rows[a]] = std::min(first[rows[a]], rows[b]);
        // Slots of consecutive rows are consecutive entries of the band's row: one run.
        const bool extends = b > 0 && rows[b] == rows[b - 1] + 1;
        if (extends) {
          ++schur_runs_.back().length;
        } else {
          schur_runs_.push_back({schur_.Index(rows[a], rows[b]), static_cast<int>(a), static_cast<int>(b), 1});
        }
      }
    }
    run_begin_.push_back(static_cast<int>(schur_runs_.size()));
  }
  column_scratch_.assign(3 * longest, 0.0);
  schur_first_ = std::move(first);
  schur_diagonal_.resize(m);
  for (int i = 0; i < m; ++i) schur_diagonal_[i] = schur_.Index(i, i);
}

void FemCloth::FillJacobian() {
  const int n = num_nodes();
  const int slots = static_cast<int>(slot_row_.size());
  const double *x = phi_.data(), *y = x + n, *z = y + n;
  const FillTerm* terms = fill_terms_.data();
  double* J = jac_.data();
  for (int s = 0; s < slots; ++s) {
    double jx = 0, jy = 0, jz = 0;
    for (int t = fill_begin_[s]; t < fill_begin_[s + 1]; ++t) {
      jx += terms[t].coef * x[terms[t].other_node];
      jy += terms[t].coef * y[terms[t].other_node];
      jz += terms[t].coef * z[terms[t].other_node];
    }
    J[3 * s] = jx;
    J[3 * s + 1] = jy;
    J[3 * s + 2] = jz;
  }
}

void FemCloth::AssembleSchur() {
  const int m = num_constraints();
  const int slots = static_cast<int>(slot_row_.size());
  const double* J = jac_.data();
  double* WJ = weighted_jac_.data();
  for (int s = 0; s < slots; ++s) {
    const double w = node_weight_[slot_node_[s]];
    for (int d = 0; d < 3; ++d) WJ[3 * s + d] = w * J[3 * s + d];
  }
  double* S = schur_.values();
  // Entries left of a row's first structural non-zero stay 0: L has no fill left of it, and
  // the factorisation leaves them (or writes ±0), so only the rest is cleared.
  for (int i = 0; i < m; ++i) std::fill(S + schur_.Index(i, schur_first_[i]), S + schur_.Index(i, i) + 1, 0.0);
  // Node by node, the outer product w_k J(:, k) J(:, k)ᵀ of the node's column: its few J
  // values gathered by axis so that the products over b vectorise, by runs of entries that
  // are consecutive in the band (BuildProjectionPattern). Each entry still sums
  // w_k (J_x J_x + J_y J_y + J_z J_z) over the nodes in ascending order, as the per-entry
  // assembly did, so S is bit for bit the same (for finite J: an empty slot adds ±0).
  const SchurRun* runs = schur_runs_.data();
  double *X = column_scratch_.data(), *Y = X + column_scratch_.size() / 3, *Z = Y + column_scratch_.size() / 3;
  for (size_t f = 0; f < free_nodes_.size(); ++f) {
    const int begin = column_begin_[f], count = column_begin_[f + 1] - begin;
    for (int a = 0; a < count; ++a) {
      const int slot = column_slots_[begin + a];
      const double* j = J + 3 * (slot < 0 ? 0 : slot);
      X[a] = slot < 0 ? 0.0 : j[0];
      Y[a] = slot < 0 ? 0.0 : j[1];
      Z[a] = slot < 0 ? 0.0 : j[2];
    }
    const double w = node_weight_[free_nodes_[f]];
    for (int q = run_begin_[f]; q < run_begin_[f + 1]; ++q) {
      const SchurRun& run = runs[q];
      const double xa = X[run.a], ya = Y[run.a], za = Z[run.a];
      AddRun(S + run.index, X + run.b, Y + run.b, Z + run.b, run.length, w, xa, ya, za);
    }
  }
  // The flat start makes S singular (out-of-plane motion has no first-order effect on the
  // constraints; and some are redundant): a tiny Levenberg shift handles it, so no repeated
  // first step from rest is needed.
  double diag_mean = 0;
  for (int i = 0; i < m; ++i) diag_mean += S[schur_diagonal_[i]];
  diag_mean /= std::max(1, m);
  for (int i = 0; i < m; ++i) S[schur_diagonal_[i]] += 1e-10 * diag_mean + 1e-300;
  if (!(factorise_schur_ ? factorise_schur_(schur_) : schur_.Factorise())) throw std::runtime_error("FEM projection: factorisation failed");
  ++factorisations_;
}

double FemCloth::Residual(Eigen::VectorXd& r) {
  const int n = num_nodes(), m = num_constraints();
  FillJacobian();
  // The constraints are homogeneous quadratics, so c(φ) = ½ J(φ) φ (Euler): the residual
  // comes from the Jacobian already filled.
  // Row by row (a row's slots are consecutive), its terms in the order of the axis-by-axis
  // sum over all slots that r once had: the x terms in slot order, then y, then z, from 0.
  const double* J = jac_.data();
  const double* phi = phi_.data();
  const int* node = slot_node_.data();
  double worst = 0;
  for (int i = 0; i < m; ++i) {
    double c = 0.0;
    for (int d = 0; d < 3; ++d) {
      const double* x = phi + d * n;
      for (int s = row_begin_[i]; s < row_begin_[i + 1]; ++s) c += 0.5 * J[3 * s + d] * x[node[s]];
    }
    r[i] = c - constraints_[i].target;
    worst = std::max(worst, 100.0 * std::abs(r[i]) / constraints_[i].scale);
  }
  return worst;
}

void FemCloth::NewtonStep(const Eigen::VectorXd& r) {
  const int n = num_nodes();
  Eigen::VectorXd& y = newton_rhs_;
  y = r;
  schur_.Solve(y);
  // φ ← φ − M⁻¹ Jᵀ y (M⁻¹ J from the assembly of S at the same φ), node by node: each
  // coordinate takes its slots' terms in ascending slot order, as the loop over the slots
  // did, without a round trip through memory per term.
  double *px = phi_.data(), *py = px + n, *pz = py + n;
  const double* WJ = weighted_jac_.data();
  const int* row = slot_row_.data();
  for (int k = 0; k < n; ++k) {
    double x = px[k], yk = py[k], z = pz[k];
    for (int q = node_slot_begin_[k]; q < node_slot_begin_[k + 1]; ++q) {
      const int s = node_slots_[q];
      const double ys = y[row[s]];
      x -= WJ[3 * s] * ys;
      yk -= WJ[3 * s + 1] * ys;
      z -= WJ[3 * s + 2] * ys;
    }
    px[k] = x;
    py[k] = yk;
    pz[k] = z;
  }
}

void FemCloth::Project(double /*h*/) {
  const int m = num_constraints();
  last_iterations_ = 0;
  Eigen::VectorXd r(m);
  double worst = Residual(r);
  for (int it = 0; it < p_.max_projection_iterations; ++it) {
    // At least one iteration; then stop at the tolerance (docs/method.md §3 step 2).
    if (it > 0 && worst <= p_.tolerance_percent) break;
    // Newton on the constraints with J M⁻¹ Jᵀ rebuilt at the current φ every iteration: a
    // factor kept from an earlier iteration (simplified Newton) was tried and rejected
    // (docs/models.md): the error then does not fall even twofold per iteration.
    AssembleSchur();
    NewtonStep(r);
    worst = Residual(r);
    ++last_iterations_;
  }
}

}  // namespace clothmpc::fem_som
