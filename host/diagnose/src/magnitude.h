// How sure a named effect's magnitude is (docs/discrepancy.md "How sure is a magnitude"; the
// rule is stated at name.h MagnitudeRange): the profile of the effect's fitted parameters
// scaled around the fit, judged on the held-out blocks by the naming rules.
#ifndef CLOTHMPC_DIAGNOSE_MAGNITUDE_H_
#define CLOTHMPC_DIAGNOSE_MAGNITUDE_H_

#include "clothmpc/diagnose/candidates.h"
#include "clothmpc/diagnose/dataset.h"
#include "clothmpc/diagnose/diagnosis.h"
#include "clothmpc/learn/thread_pool.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::diagnose {

/// The range of effect `effect` (an index into final_fit.entry["effects"]) of the final model.
MagnitudeRange RangeOf(const runner::ValidatedConfig& cfg, const Dataset& data, const DiagnoseOptions& opt, const Fit& final_fit,
                       int effect, const DecisionSettings& settings, learn::ThreadPool& pool);

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_MAGNITUDE_H_
