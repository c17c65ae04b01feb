#include "clothmpc/diagnose/name.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include <Eigen/Geometry>

#include "clothmpc/common/error.h"
#include "clothmpc/diagnose/stats.h"
#include "clothmpc/learn/nlopt_learner.h"
#include "clothmpc/learn/thread_pool.h"
#include "clothmpc/sdk/abi.h"
#include "decide.h"
#include "magnitude.h"
#include "stability.h"

namespace clothmpc::diagnose {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool ModelHasKey(const runner::ValidatedConfig& cfg, const json& entry, const std::string& key) {
  const loader::Plugin* p = cfg.registry.Find(CLOTHMPC_KIND_MODEL, entry.value("plugin", ""));
  return p != nullptr && p->schema.contains("properties") && p->schema["properties"].contains(key);
}

// What a fit searches: the slots of `entry` on their box normalised to [0, 1], scored by a
// replay on the fitting windows. Slots without a start get the model's value (clamped).
class FitSpace {
 public:
  FitSpace(const runner::ValidatedConfig& cfg, const Dataset& data, const std::string& pointer, const json& entry,
           std::vector<Slot>& slots)
      : cfg_(cfg), data_(data), pointer_(pointer), entry_(entry), seed_(runner::ParseExperimentSpec(cfg.doc).seed) {
    model_ = NewModel();
    const std::vector<std::string> names = model_->ParamNames();
    full0_ = model_->Params();
    const Eigen::Index d = static_cast<Eigen::Index>(slots.size());
    lo_.resize(d), hi_.resize(d), x0_.resize(d);
    for (Eigen::Index j = 0; j < d; ++j) {
      Slot& s = slots[static_cast<size_t>(j)];
      const auto it = std::find(names.begin(), names.end(), s.wrapped_name);
      if (it == names.end()) throw InputError(model_->name() + " has no parameter " + s.wrapped_name + " to fit");
      idx_.push_back(static_cast<Eigen::Index>(it - names.begin()));
      if (std::isnan(s.start)) s.start = std::clamp(full0_[idx_.back()], s.lower, s.upper);
      lo_[j] = s.lower, hi_[j] = s.upper;
      x0_[j] = (s.start - s.lower) / (s.upper - s.lower);
    }
  }
  Eigen::Index dims() const { return x0_.size(); }
  const Eigen::VectorXd& start() const { return x0_; }
  loader::ModelComponent& model() { return *model_; }
  std::unique_ptr<loader::ModelComponent> NewModel() const { return runner::CreateModel(cfg_, pointer_, data_.ts_s, entry_, seed_); }
  Eigen::VectorXd Physical(const Eigen::VectorXd& x) const { return lo_ + x.cwiseProduct(hi_ - lo_); }
  void Apply(loader::ModelComponent& m, const Eigen::VectorXd& x) const {
    const Eigen::VectorXd th = Physical(x);
    Eigen::VectorXd full = full0_;
    for (Eigen::Index j = 0; j < dims(); ++j) full[idx_[static_cast<size_t>(j)]] = th[j];
    m.SetParams(full);
  }
  /// The reward of x: minus the fitting windows' MSE [cm²]; -inf when the model refuses x or diverges.
  double Score(loader::ModelComponent& m, const Eigen::VectorXd& x) const {
    try {
      Apply(m, x);
      const Scores s = diagnose::Score(data_, ReplayAll(m, data_));
      return s.finite ? -s.fit_mse * 1e4 : -std::numeric_limits<double>::infinity();  // cm²
    } catch (const RuntimeError&) {
      return -std::numeric_limits<double>::infinity();  // the model refused θ or diverged
    }
  }

 private:
  const runner::ValidatedConfig& cfg_;
  const Dataset& data_;
  std::string pointer_;
  json entry_;
  uint64_t seed_;
  std::unique_ptr<loader::ModelComponent> model_;
  Eigen::VectorXd full0_, lo_, hi_, x0_;
  std::vector<Eigen::Index> idx_;
};

// A coarse scan first (the start and 3 + 3d points of a Halton sequence over the box): an open-loop
// replay error is not smooth in the parameters at the millimetre level (the inextensible cloth
// amplifies small differences), which can stop BOBYQA's trust region at its first steps; the
// scan puts it in the right basin. Every point but the first (the start) depends on d alone.
std::vector<Eigen::VectorXd> ScanPoints(const Eigen::VectorXd& start) {
  const Eigen::Index d = start.size();
  std::vector<Eigen::VectorXd> points = {start};
  const int primes[] = {2, 3, 5, 7, 11, 13, 17, 19};
  for (int i = 1; i <= 3 + 3 * d; ++i) {
    Eigen::VectorXd x(d);
    for (Eigen::Index j = 0; j < d; ++j) {
      const int b = primes[j % 8];
      double h = 1, r = 0;
      for (int k = i; k > 0; k /= b) h /= b, r += h * (k % b);
      x[j] = r;
    }
    points.push_back(x);
  }
  return points;
}

// Fits the slots of `entry` on the fitting windows (the scan, then BOBYQA on the normalised box).
// With `scan_pool` (outside the candidates' own parallel loop) the scan's points are replayed in
// parallel, one model per worker; `prescanned` holds scores of scan points replayed before (NaN:
// not yet). Every point's score, and so the fit, is the same as one after the other.
Fit RunFit(const runner::ValidatedConfig& cfg, const Dataset& data, const std::string& pointer, const json& entry,
           std::vector<Slot> slots, long max_evaluations, learn::ThreadPool* scan_pool = nullptr,
           const std::vector<double>* prescanned = nullptr) {
  Fit f;
  const Clock::time_point t0 = Clock::now();
  FitSpace space(cfg, data, pointer, entry, slots);
  loader::ModelComponent* model = &space.model();
  const Eigen::Index d = space.dims();
  Eigen::VectorXd x0 = space.start();
  Eigen::VectorXd best = x0;
  if (d > 0) {
    const learn::RewardFunction reward = [&](const Eigen::VectorXd& x, int) { return space.Score(*model, x); };
    const std::vector<Eigen::VectorXd> points = ScanPoints(x0);
    std::vector<double> scanned(points.size(), kNaN);
    std::vector<int> todo;
    for (size_t i = 0; i < points.size(); ++i) {
      if (prescanned != nullptr && i < prescanned->size() && !std::isnan((*prescanned)[i])) {
        scanned[i] = (*prescanned)[i];
      } else {
        todo.push_back(static_cast<int>(i));
      }
    }
    if (scan_pool != nullptr && scan_pool->num_workers() > 1) {
      // One model per worker: the fit's own for worker 0.
      std::vector<std::unique_ptr<loader::ModelComponent>> others;
      for (int w = 1; w < scan_pool->num_workers(); ++w) others.push_back(space.NewModel());
      scan_pool->ForEach(static_cast<int>(todo.size()), [&](int k, int w) {
        loader::ModelComponent& m = w == 0 ? *model : *others[static_cast<size_t>(w - 1)];
        const int i = todo[static_cast<size_t>(k)];
        scanned[static_cast<size_t>(i)] = space.Score(m, points[static_cast<size_t>(i)]);
      });
    } else {
      for (int i : todo) scanned[static_cast<size_t>(i)] = space.Score(*model, points[static_cast<size_t>(i)]);
    }
    double best_reward = scanned[0];
    for (size_t i = 1; i < points.size(); ++i) {
      if (scanned[i] > best_reward) best_reward = scanned[i], x0 = points[i];
    }
    learn::NloptLearnerOptions o;
    o.algorithm = "bobyqa";
    o.lower = Eigen::VectorXd::Zero(d);
    o.upper = Eigen::VectorXd::Ones(d);
    o.initial_step = Eigen::VectorXd::Constant(d, 0.15);
    o.max_evaluations = max_evaluations;
    o.xtol_rel = 1e-4;
    o.min_reward = -1e9;
    const learn::NloptLearnerResult r = learn::RunNloptLearner(x0, reward, o);
    best = r.best_reward >= best_reward ? r.best_theta : x0;
    f.evaluations = r.evaluations + static_cast<long>(points.size());
  }
  space.Apply(*model, best);
  f.replays = ReplayAll(*model, data);
  f.scores = Score(data, f.replays);
  f.theta = space.Physical(best);
  f.slots = slots;
  f.entry = entry;
  for (Eigen::Index j = 0; j < d; ++j) {
    const Slot& s = slots[static_cast<size_t>(j)];
    if (s.effect >= 0) {
      f.entry["effects"][static_cast<size_t>(s.effect)][s.key] = f.theta[j];
    } else if (ModelHasKey(cfg, entry, s.key)) {
      f.entry[s.key] = f.theta[j];
    }
  }
  f.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return f;
}

// Wrapped-model prefix of the effect at `index` of `effects` (a repeated effect gets _2, ...).
std::string PrefixAt(const json& effects, size_t index) {
  std::map<std::string, int> seen;
  std::string prefix;
  for (size_t i = 0; i <= index; ++i) {
    const std::string name = effects[i]["plugin"].get<std::string>();
    prefix = name.substr(name.find('/') + 1);
    const int k = ++seen[prefix];
    if (k > 1) prefix += "_" + std::to_string(k);
  }
  return prefix;
}


}  // namespace

double ClothMassKg(const json& entry, const Dataset& data) {
  if (entry.contains("mass_kg") && entry["mass_kg"].is_number()) return entry["mass_kg"].get<double>();
  const double rho = entry.contains("rho_kg_per_m2") && entry["rho_kg_per_m2"].is_number() ? entry["rho_kg_per_m2"].get<double>() : 0.2;
  if (data.recordings.empty()) return 0;
  const recording::Recording& r = data.recordings[0];
  const mesh::Grid& g = r.grid;
  const int n = g.num_nodes();
  double area = 0;
  auto p = [&](int k) { return Eigen::Vector3d(r.positions(k, 0), r.positions(n + k, 0), r.positions(2 * n + k, 0)); };
  for (int row = 0; row + 1 < g.n_rows; ++row) {
    for (int c = 0; c + 1 < g.n_cols; ++c) {
      const int k = row * g.n_cols + c;
      area += 0.5 * ((p(k + 1) - p(k)).cross(p(k + g.n_cols) - p(k))).norm() +
              0.5 * ((p(k + 1) - p(k + g.n_cols + 1)).cross(p(k + g.n_cols) - p(k + g.n_cols + 1))).norm();
    }
  }
  return rho * area;
}

double ClothWidthM(const Dataset& data) {
  if (data.recordings.empty()) return 0;
  const recording::Recording& r = data.recordings[0];
  const int n = r.grid.num_nodes(), ul = r.grid.upper_left(), ur = r.grid.upper_right();
  return Eigen::Vector3d(r.positions(ur, 0) - r.positions(ul, 0), r.positions(n + ur, 0) - r.positions(n + ul, 0),
                         r.positions(2 * n + ur, 0) - r.positions(2 * n + ul, 0)).norm();
}

namespace {

// Each named effect must stay significant given the others: the model without it (every
// other found effect and the re-fitted model parameters fitted again) against the full model,
// by the same rules as in the rounds. The least significant one that fails is dropped, and
// the check repeats on what is left.
void ConfirmTogether(const runner::ValidatedConfig& cfg, const Dataset& data, const Library& lib, const DiagnoseOptions& opt,
                     const Located& located, Fit& current, std::vector<Dropped>& dropped, learn::ThreadPool& pool) {
  for (;;) {
    const size_t count = current.entry["effects"].size();
    if (count < 2) return;
    int worst = -1;
    double worst_p = -1;
    Fit worst_reduced;
    std::string worst_verdict;
    for (size_t e = 0; e < count; ++e) {
      json entry = current.entry;
      const std::string plugin = entry["effects"][e]["plugin"].get<std::string>();
      entry["effects"].erase(e);
      // The slots of the others, renumbered; the prefixes follow the new order.
      std::vector<Slot> slots;
      for (size_t j = 0; j < current.slots.size(); ++j) {
        Slot sl = current.slots[j];
        sl.start = current.theta[static_cast<Eigen::Index>(j)];
        if (sl.effect == static_cast<int>(e)) continue;
        if (sl.effect > static_cast<int>(e)) --sl.effect;
        if (sl.effect >= 0) sl.wrapped_name = PrefixAt(entry["effects"], static_cast<size_t>(sl.effect)) + "." + sl.key;
        slots.push_back(sl);
      }
      if (opt.progress) *opt.progress << "diagnose: is " << plugin << " significant given the others? fitting the model without it\n";
      Fit reduced = RunFit(cfg, data, opt.pointer, entry, slots, lib.settings.max_evaluations, &pool);
      Fit full = current;
      int own = 0;
      for (const Slot& sl : current.slots) own += sl.effect == static_cast<int>(e) ? 1 : 0;
      full.effect_params = own;
      Decide(reduced, full, data, lib.settings, located);
      if (!full.significant && full.p_value > worst_p) {
        worst = static_cast<int>(e), worst_p = full.p_value;
        worst_reduced = std::move(reduced);
        worst_verdict = full.verdict;
      }
    }
    if (worst < 0) return;
    dropped.push_back({current.entry["effects"][static_cast<size_t>(worst)]["plugin"].get<std::string>(),
                       "without it: " + worst_verdict});
    if (opt.progress) *opt.progress << "diagnose: dropped " << dropped.back().plugin << ": " << dropped.back().verdict << "\n";
    worst_reduced.label = current.label;
    current = std::move(worst_reduced);
  }
}

}  // namespace

namespace {

// Candidate c added to a model (its entry, and its slots with their current values `theta`):
// the entry with c's effect at its starts, the model's own re-fitted slots starting from theta
// (the effects found so far held at their values), then c's parameters.
struct FitInputs {
  json entry;
  std::vector<Slot> slots;
};
FitInputs CandidateInputs(const json& model_entry, const std::vector<Slot>& model_slots, const Eigen::VectorXd& theta,
                          const Candidate& c, double cloth_mass_kg) {
  FitInputs in{model_entry, {}};
  if (!in.entry.contains("effects")) in.entry["effects"] = json::array();
  in.entry["effects"].push_back(EffectEntry(c, cloth_mass_kg));
  const size_t at = in.entry["effects"].size() - 1;
  for (size_t j = 0; j < model_slots.size(); ++j) {
    if (model_slots[j].effect >= 0) continue;
    in.slots.push_back(model_slots[j]);
    in.slots.back().start = theta[static_cast<Eigen::Index>(j)];
  }
  const std::string prefix = PrefixAt(in.entry["effects"], at);
  for (const FreeParameter& p : c.params) {
    in.slots.push_back({prefix + "." + p.name, static_cast<int>(at), p.name, p.lower, p.upper, p.start});
  }
  return in;
}

// Candidate c added to the current model and fitted, then judged. `prescanned`: scores of its
// scan points replayed before (Prescan), or null.
Fit FitCandidate(const runner::ValidatedConfig& cfg, const Dataset& data, const Library& lib, const DiagnoseOptions& opt,
                 const Fit& current, const Candidate& c, const Located& located, const std::vector<double>* prescanned) {
  FitInputs in = CandidateInputs(current.entry, current.slots, current.theta, c, opt.cloth_mass_kg);
  json& entry = in.entry;
  std::vector<Slot>& slots = in.slots;
  Fit f;
  std::string error;
  try {
    f = RunFit(cfg, data, opt.pointer, entry, slots, lib.settings.max_evaluations, nullptr, prescanned);
  } catch (const std::exception& e) {
    // A model that refuses this effect (e.g. a linear model and a grasp effect it cannot
    // hold) is this candidate's failure, not the run's.
    error = e.what();
    f.entry = entry;
    f.scores.finite = false;
    f.scores.heldout_mse = std::numeric_limits<double>::infinity();
  }
  f.plugin = c.plugin;
  f.label = c.label;
  f.effect_params = static_cast<int>(c.params.size());
  f.predicted = c.predicts;
  Decide(current, f, data, lib.settings, located);
  if (!error.empty()) f.verdict = "could not be fitted: " + error;
  return f;
}

// Polish: every effect found so far and the round's winner fitted together (the earlier ones
// were fitted without it), so the next round starts from the joint optimum; kept when better.
void Polish(const runner::ValidatedConfig& cfg, const Dataset& data, const Library& lib, const DiagnoseOptions& opt,
            int r, const Fit& current, Fit& next, learn::ThreadPool& pool) {
  bool prior = false;
  for (const Slot& sl : current.slots) prior = prior || sl.effect >= 0;
  if (!prior) return;
  std::vector<Slot> all;
  for (size_t j = 0; j < current.slots.size(); ++j) {
    if (current.slots[j].effect < 0) continue;
    all.push_back(current.slots[j]);
    all.back().start = current.theta[static_cast<Eigen::Index>(j)];
  }
  for (size_t j = 0; j < next.slots.size(); ++j) {
    all.push_back(next.slots[j]);
    all.back().start = next.theta[static_cast<Eigen::Index>(j)];
  }
  if (opt.progress) *opt.progress << "diagnose: round " << r << ": polishing the " << all.size() << " parameters of the named effects together\n";
  Fit polished = RunFit(cfg, data, opt.pointer, next.entry, all, lib.settings.max_evaluations, &pool);
  if (polished.scores.fit_mse <= next.scores.fit_mse) {
    polished.plugin = next.plugin, polished.label = next.label, polished.effect_params = next.effect_params;
    polished.predicted = next.predicted, polished.agrees = next.agrees, polished.verdict = next.verdict;
    polished.p_value = next.p_value, polished.relative_improvement = next.relative_improvement;
    polished.gap_fraction = next.gap_fraction, polished.score = next.score, polished.significant = true;
    next = std::move(polished);
  }
}

// The model parameters re-fitted with the base and every candidate (library.refit_model), at
// the model's own values.
std::vector<Slot> ModelSlots(const Library& lib) {
  std::vector<Slot> model_slots;
  for (const std::string& name : lib.refit_model) {
    for (const FreeParameter& p : lib.model_parameters) {
      if (p.name == name) model_slots.push_back({name, -1, name, p.lower, p.upper, kNaN});
    }
  }
  return model_slots;
}

// The base, with the listed model parameters re-fitted (so that a candidate is compared with a
// base that had the same chance).
Fit FitBase(const runner::ValidatedConfig& cfg, const Dataset& data, const Library& lib, const DiagnoseOptions& opt,
            const json& base_entry, learn::ThreadPool& pool) {
  json base = base_entry;
  if (!base.contains("effects")) base["effects"] = json::array();
  const std::vector<Slot> model_slots = ModelSlots(lib);
  if (opt.progress) *opt.progress << "diagnose: fitting the base model (" << model_slots.size() << " re-fitted parameters)\n";
  Fit current = RunFit(cfg, data, opt.pointer, base, model_slots, lib.settings.max_evaluations, &pool);
  current.label = "base model";
  return current;
}

// The candidates not in `entry` yet, in the library's order.
std::vector<const Candidate*> Untried(const Library& lib, const json& entry) {
  std::vector<const Candidate*> todo;
  for (const Candidate& c : lib.candidates) {
    bool present = false;
    if (entry.contains("effects")) {
      for (const json& e : entry["effects"]) present = present || e.value("plugin", "") == c.plugin;
    }
    if (!present) todo.push_back(&c);
  }
  return todo;
}

// Round 1's scan points, but the first of each candidate (its start, which holds the base's
// fitted values), replayed on a thread of their own while the base is fitted: the base's
// BOBYQA runs one evaluation after another and leaves the other cores idle, and these points
// depend only on the candidate and its box. Stop() ends after the point in hand; the points not
// reached are replayed in round 1 as before, so the diagnosis is the same either way.
class Prescan {
 public:
  Prescan(const runner::ValidatedConfig& cfg, const Dataset& data, const Library& lib, const DiagnoseOptions& opt, const json& base_entry,
          std::vector<const Candidate*> todo)
      : todo_(std::move(todo)), scores_(todo_.size()) {
    thread_ = std::thread([this, &cfg, &data, &lib, &opt, base_entry] {
      const std::vector<Slot> model_slots = ModelSlots(lib);
      const Eigen::VectorXd unknown = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(model_slots.size()), kNaN);
      // The last candidates first: the round hands candidates out in the library's order, so
      // the last ones run at its end, where one worker may be left alone with them.
      for (size_t k = todo_.size(); k-- > 0;) {
        try {
          FitInputs in = CandidateInputs(base_entry, model_slots, unknown, *todo_[k], opt.cloth_mass_kg);
          FitSpace space(cfg, data, opt.pointer, in.entry, in.slots);
          const std::vector<Eigen::VectorXd> points = ScanPoints(space.start());
          scores_[k].assign(points.size(), kNaN);
          for (size_t i = 1; i < points.size(); ++i) {
            if (stop_) return;
            scores_[k][i] = space.Score(space.model(), points[i]);
          }
        } catch (const std::exception&) {
          // A candidate the model refuses: its fit in round 1 says so.
        }
      }
    });
  }
  Prescan(const Prescan&) = delete;
  Prescan& operator=(const Prescan&) = delete;
  ~Prescan() { Stop(); }
  void Stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  /// After Stop(): the scores for candidate c (NaN where not replayed), or null.
  const std::vector<double>* For(const Candidate* c) const {
    for (size_t k = 0; k < todo_.size(); ++k) {
      if (todo_[k] == c && !scores_[k].empty()) return &scores_[k];
    }
    return nullptr;
  }

 private:
  std::vector<const Candidate*> todo_;
  std::vector<std::vector<double>> scores_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace

Diagnosis Diagnose(const runner::ValidatedConfig& cfg, const Dataset& data, const Library& library, const DiagnoseOptions& opt) {
  Diagnosis out;
  out.scales = opt.scales;
  out.refit_model = library.refit_model;
  out.base_entry = runner::ParseExperimentSpec(cfg.doc).components.At(opt.pointer);
  // -j N: the candidates of a round are fitted in parallel; the fits outside the rounds (the
  // base, the polish, the check of the named effects together) scan their first points in parallel.
  learn::ThreadPool pool(std::max(1, opt.threads));
  // The candidates' stiffness boxes end where the base, as configured, still integrates them.
  const Library lib = StableBoxes(cfg, data, library, opt, out.base_entry, pool, out.edges);
  Fit current;
  std::unique_ptr<Prescan> prescan;
  {
    if (opt.threads > 1 && opt.max_effects >= 1) prescan = std::make_unique<Prescan>(cfg, data, lib, opt, out.base_entry, Untried(lib, out.base_entry));
    current = FitBase(cfg, data, lib, opt, out.base_entry, pool);
    if (prescan) prescan->Stop();
  }
  out.before = current;
  std::mutex progress_mutex;
  for (int r = 1; r <= opt.max_effects; ++r) {
    Round round;
    round.index = r;
    round.current = current;
    round.located = Locate(data, current.replays);
    const std::vector<const Candidate*> todo = Untried(lib, current.entry);
    if (todo.empty()) break;
    round.fits.resize(todo.size());
    pool.ForEach(static_cast<int>(todo.size()), [&](int i, int) {
      const Candidate& c = *todo[static_cast<size_t>(i)];
      Fit f = FitCandidate(cfg, data, lib, opt, current, c, round.located, r == 1 && prescan ? prescan->For(&c) : nullptr);
      if (opt.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        char buf[200];
        std::snprintf(buf, sizeof(buf), "diagnose: round %d: %-28s %4ld evaluations %6.1f s: ", r, c.plugin.c_str(), f.evaluations, f.wall_s);
        *opt.progress << buf << f.verdict << "\n";
      }
      round.fits[static_cast<size_t>(i)] = std::move(f);
    });
    std::stable_sort(round.fits.begin(), round.fits.end(), [](const Fit& a, const Fit& b) { return a.score < b.score; });
    Choose(round, data, lib.settings);
    const bool found = round.winner >= 0;
    if (found) {
      Fit next = round.fits[static_cast<size_t>(round.winner)];
      Polish(cfg, data, lib, opt, r, current, next, pool);
      current = std::move(next);
    }
    out.rounds.push_back(std::move(round));
    if (!found) break;
  }
  if (!out.rounds.empty()) ConfirmTogether(cfg, data, lib, opt, out.rounds.back().located, current, out.dropped, pool);
  out.after = current;
  // How sure is each named effect's magnitude?
  const size_t base_effects = out.base_entry.contains("effects") ? out.base_entry["effects"].size() : 0;
  if (current.entry.contains("effects") && current.entry["effects"].size() > base_effects) {
    for (size_t e = base_effects; e < current.entry["effects"].size(); ++e) {
      if (opt.progress) *opt.progress << "diagnose: how sure is " << current.entry["effects"][e]["plugin"].get<std::string>() << "'s magnitude?\n";
      out.ranges.push_back(RangeOf(cfg, data, opt, current, static_cast<int>(e), lib.settings, pool));
    }
  }
  return out;
}

}  // namespace clothmpc::diagnose
