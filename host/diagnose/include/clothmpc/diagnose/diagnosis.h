// What a diagnosis is made of (docs/discrepancy.md): the fits of the candidates, the rounds
// of name-add-iterate, the dropped effects, the magnitude ranges, and the options of a run.
// Shared by the loop (name.h) and the units below it (the decision, the magnitude profile,
// the report), which see nothing of the loop.
#ifndef CLOTHMPC_DIAGNOSE_DIAGNOSIS_H_
#define CLOTHMPC_DIAGNOSE_DIAGNOSIS_H_

#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/diagnose/candidates.h"
#include "clothmpc/diagnose/dataset.h"
#include "clothmpc/diagnose/locate.h"

namespace clothmpc::diagnose {

/// One free parameter of a fit: its name in the wrapped model's list ("drag.linear_n_s_per_m3",
/// "alpha_per_s"), where it lives in the entry (effect index, or -1 for the model), its box.
struct Slot {
  std::string wrapped_name;
  int effect = -1;
  std::string key;
  double lower = 0, upper = 1, start = 0;
};

/// A fitted model entry and its scores.
struct Fit {
  std::string plugin;  ///< the candidate effect ("" for the base)
  std::string label;
  nlohmann::json entry;  ///< the model entry with its effects, fitted values written in
  std::vector<Slot> slots;
  Eigen::VectorXd theta;  ///< fitted values of the slots
  int effect_params = 0;  ///< the candidate's own free parameters (the complexity)
  Scores scores;
  std::vector<runner::ReplayResult> replays;
  long evaluations = 0;
  double wall_s = 0;
  // The decision against the current model.
  double p_value = 1, relative_improvement = 0, gap_fraction = 0, score = 0;
  bool significant = false;
  std::vector<std::string> predicted, agrees;
  std::string verdict;  ///< why it is or is not significant, in words
};

struct Round {
  int index = 1;
  Located located;            ///< of the current model before this round
  Fit current;                ///< the model this round tried to improve
  std::vector<Fit> fits;      ///< every candidate, ranked by penalised score
  int winner = -1;            ///< index into fits, -1: no significant missing effect
  std::string name;           ///< the named effect ("command-to-mesh lag" when ambiguous)
  std::string evidence;       ///< why it was chosen, in words
};

struct DiagnoseOptions {
  std::string pointer = "/som";
  int max_effects = 3;
  int threads = 1;
  double cloth_mass_kg = 0;          ///< for "auto" fixed keys
  ClothScales scales;                ///< what the library's relative boxes were scaled with (report)
  std::ostream* progress = nullptr;  ///< one line per fitted candidate
};

/// An effect found in a round and dropped because it was not significant given the others.
struct Dropped {
  std::string plugin;
  std::string verdict;  ///< the model without it against the model with it
};

/// How sure a named effect's magnitude is (docs/discrepancy.md "How sure is a magnitude"): the
/// effect's own parameters of the final model scaled together by a factor, everything else
/// held, scored on the held-out blocks. A factor is excluded when the workflow's own rules
/// would tell the fit from it as they tell an effect from its absence: the fit better on the
/// held-out blocks (one-sided Wilcoxon at alpha) and its held-out MSE lower by at least
/// min_relative_improvement. The range is the run of factors not excluded around 1, its ends
/// interpolated where the MSE ratio crosses 1 / (1 - min_relative_improvement).
struct MagnitudeRange {
  std::string plugin;
  double low = 1, high = 1;             ///< factors of the fitted value
  bool low_open = false, high_open = false;  ///< no factor on that side of the grid was excluded
  std::vector<double> factors, mse_ratio, p_value;  ///< the profile (held-out MSE / the fit's)
};

/// A box's upper end lowered to where the base model still integrates the effect (stability.h).
struct StableEdge {
  std::string plugin, key;
  double box_upper = 0;  ///< the library's (scaled to the cloth)
  double upper = 0;      ///< the one used: box_upper when it held, else the largest value that held
  double stretch_s = 0, limit_m_per_s2 = 0;  ///< the stretch tested, and the mesh's RMS acceleration that counts as diverged
  std::vector<double> values, rmse_m;  ///< every value tested, in order (the start first), its mesh RMSE over the frames replayed
  std::vector<bool> diverged;          ///< per value: an acceleration beyond limit_m_per_s2 (the replay stopped there), or a failed replay
};

struct Diagnosis {
  std::vector<Round> rounds;
  std::vector<Dropped> dropped;
  ClothScales scales;                    ///< the cloth the relative boxes were scaled for
  std::vector<std::string> refit_model;  ///< the model parameters fitted with the base
  Fit before, after;  ///< the base (re-fitted when refit_model is set) and the final model
  std::vector<MagnitudeRange> ranges;  ///< one per named effect of `after`, in its order
  std::vector<StableEdge> edges;       ///< one per candidate parameter marked stable_upper
  nlohmann::json base_entry;
};

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_DIAGNOSIS_H_
