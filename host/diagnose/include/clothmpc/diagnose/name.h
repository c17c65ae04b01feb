// Name, add, iterate (docs/discrepancy.md, steps 3-5). Each candidate effect is added to the current model
// (the base, or the base with the effects found so far), its parameters fitted with BOBYQA
// (core/learn) on the fitting windows together with the effects already found and the model
// parameters listed for re-fitting, and scored on the held-out windows. A candidate is
// significant when it beats the current model on the held-out blocks (one-sided Wilcoxon
// signed-rank test, α), lowers the held-out MSE by a minimum fraction, closes a minimum
// fraction of the gap above the vision noise floor, and wins after the complexity penalty.
// Among the significant candidates within a tie of the best, the one whose predicted features
// the locate step found wins. The winner becomes the current model; the loop ends when no
// candidate is significant ("no significant missing effect") or after max_effects. With two or
// more effects found, each must stay significant given the others: the model without it
// (the rest re-fitted) is compared with the full one by the same rules, and an effect that no
// longer passes is dropped. Without a measured arm path (tcp.csv) a lag is always named a
// command-to-mesh lag: mesh and command alone cannot tell an actuation delay from a sensor
// latency.
#ifndef CLOTHMPC_DIAGNOSE_NAME_H_
#define CLOTHMPC_DIAGNOSE_NAME_H_

#include <nlohmann/json.hpp>

#include "clothmpc/diagnose/candidates.h"
#include "clothmpc/diagnose/dataset.h"
#include "clothmpc/diagnose/diagnosis.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::diagnose {

/// Runs the loop. @throws InputError when the model entry cannot take the effects (e.g. a
/// linear model and an effect it refuses is reported as that candidate's failure, not thrown).
Diagnosis Diagnose(const runner::ValidatedConfig& cfg, const Dataset& data, const Library& library,
                   const DiagnoseOptions& options);

/// The cloth's mass for "auto" entry keys: the entry's mass_kg (Bullet), else ρ (rho_kg_per_m2,
/// default 0.2 kg/m²) times the area of frame 0 of the first recording.
double ClothMassKg(const nlohmann::json& entry, const Dataset& data);

/// The cloth's width: the distance of the upper corners at frame 0 of the first recording.
double ClothWidthM(const Dataset& data);

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_NAME_H_
