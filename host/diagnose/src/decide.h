// The decision of the discrepancy workflow (docs/discrepancy.md): whether a fitted candidate
// is a significant missing effect given the current model, and which one a round names.
#ifndef CLOTHMPC_DIAGNOSE_DECIDE_H_
#define CLOTHMPC_DIAGNOSE_DECIDE_H_

#include "clothmpc/diagnose/candidates.h"
#include "clothmpc/diagnose/dataset.h"
#include "clothmpc/diagnose/locate.h"
#include "clothmpc/diagnose/diagnosis.h"

namespace clothmpc::diagnose {

/// Judges fit `f` against `current` by the library's rules (Wilcoxon over held-out blocks,
/// minimum improvement above the noise floor, complexity penalty, agreement with the located
/// features): sets its p value, improvement, score, significance and verdict.
void Decide(const Fit& current, Fit& f, const Dataset& data, const DecisionSettings& s, const Located& located);

/// The round's winner among its judged fits (sorted by score), or none, with the evidence.
void Choose(Round& round, const Dataset& data, const DecisionSettings& s);

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_DECIDE_H_
