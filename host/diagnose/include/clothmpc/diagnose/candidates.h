// The candidate library (docs/discrepancy.md, step 3):
// configs/diagnose/candidates.json names, for each effect plug-in, its free parameters with box
// bounds and start values (absolute, or relative to the cloth they are added to: its mass, its
// mass per area, its weight per width), the entry keys it is given fixed, and the located
// features it predicts; plus the decision settings (significance level, minimum improvement,
// complexity penalty), the model parameters that may be re-fitted, and per model plug-in the
// ones re-fitted by default (the base fits before it accuses).
#ifndef CLOTHMPC_DIAGNOSE_CANDIDATES_H_
#define CLOTHMPC_DIAGNOSE_CANDIDATES_H_

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/loader/registry.h"

namespace clothmpc::diagnose {

struct FreeParameter {
  std::string name;  ///< the entry key (effect) or the model's parameter name
  double lower = 0, upper = 1, start = 0;
  /// "" (absolute) or a cloth quantity the bounds and start are multiples of (ClothScale).
  std::string relative_to;
  /// The upper end is lowered, before the rounds, to the largest value at which the base model
  /// still integrates the effect (stability.h): a stiffness held over a step of Ts as a force
  /// diverges above ω Ts of order 1, which no measured cloth is and which costs a diverging
  /// replay per evaluation.
  bool stable_upper = false;
};

/// The cloth quantities a box can be relative to, for one cloth of mass m [kg] and width L [m]
/// (area L², gravity g = 9.81 m/s²) on a mesh of `cells` quads per row (spacing h = L / cells):
/// "cloth_mass_kg" m, "mass_per_area_kg_per_m2" m / L², "weight_per_width_n_per_m" m g / L,
/// "width_per_weight_m_per_n" L / (m g), and "plate_bending_n_per_m" m g L / h²: the
/// second-difference stiffness k_b = B / h² of a plate of bending rigidity B = m g L, so that a
/// bending box holds the same rigidities on a coarse and a fine mesh.
struct ClothScales {
  double mass_kg = 0, width_m = 0;
  int cells = 4;
  /// @throws InputError for an unknown name.
  double Of(const std::string& relative_to) const;
};
const std::vector<std::string>& KnownScales();

struct Candidate {
  std::string plugin;  ///< "effect/drag"
  std::string label;   ///< in words: "aerodynamic drag along the cloth normal"
  std::vector<FreeParameter> params;
  nlohmann::json fixed = nlohmann::json::object();  ///< more entry keys ("auto" = filled by the host)
  std::vector<std::string> predicts;                 ///< located features (locate.h)
  std::string prefix() const { return plugin.substr(plugin.find('/') + 1); }
};

struct DecisionSettings {
  double alpha = 0.05;                     ///< one-sided Wilcoxon over held-out blocks
  double min_relative_improvement = 0.10;  ///< of the held-out MSE
  double min_gap_fraction = 0.25;          ///< of the held-out MSE above the noise floor (3σ²)
  double complexity_penalty = 0.02;        ///< per free parameter, added to ln(held-out MSE)
  double tie_tolerance = 0.05;             ///< penalised scores within this are a tie: features decide
  double lag_tie_tolerance = 0.05;         ///< delay vs latency: held-out MSE within this is one lag
  long max_evaluations = 60;               ///< BOBYQA evaluations per candidate fit
};

struct Library {
  std::filesystem::path file;
  std::vector<Candidate> candidates;
  DecisionSettings settings;
  std::vector<FreeParameter> model_parameters;  ///< bounds of model parameters one may re-fit
  std::vector<std::string> refit_model;         ///< those re-fitted with every candidate
  /// Per model plug-in ("model/fem_som"), the parameters re-fitted by default (the base's own
  /// damping, stiffness, ...: a base that is merely mis-tuned must not be explained by an
  /// effect). clothmpc diagnose uses them unless --refit or --no-refit is given.
  std::map<std::string, std::vector<std::string>> refit_by_model;
};

/// The library with every relative box made absolute for `scales` (the relative_to fields
/// kept, for the report).
Library Scaled(const Library& lib, const ClothScales& scales);

/// The feature names Locate can report (the allowed "predicts" values).
const std::vector<std::string>& KnownFeatures();

/// Reads and checks the library: unknown keys, plug-ins not on the search path (kind effect),
/// parameters the plug-in's schema does not have, empty or inverted boxes, starts outside,
/// unknown features. @throws InputError "FILE: /candidates/2/parameters/delay_s/upper = ...; ...".
Library LoadLibrary(const std::filesystem::path& file, const loader::Registry& registry);

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_CANDIDATES_H_
