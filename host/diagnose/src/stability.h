// Where a candidate's box must end (docs/discrepancy.md "Boxes the base can integrate"): the
// host holds an effect's force over a whole step of Ts, so a stiffness (bending, shear) makes a
// mode whose ω Ts grows with it and with a finer mesh (ω² ∝ k / m_node); above ω Ts of order 1
// the base model's replay diverges. A box written for the cloth, not for the mesh, can lie
// almost wholly above that edge (bending on the FEM SOM n 10 at Ts 20 ms: the edge at 1 % of the
// box), and every evaluation there is a diverging replay that is slower and tells nothing.
#ifndef CLOTHMPC_DIAGNOSE_STABILITY_H_
#define CLOTHMPC_DIAGNOSE_STABILITY_H_

#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/diagnose/candidates.h"
#include "clothmpc/diagnose/dataset.h"
#include "clothmpc/diagnose/diagnosis.h"
#include "clothmpc/learn/thread_pool.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::diagnose {

/// Candidate c's model-entry effect: its fixed keys ("auto" filled with the cloth's mass), its
/// parameters at their starts.
nlohmann::json EffectEntry(const Candidate& c, double cloth_mass_kg);

/// How long a stretch of the first recording the edge is tested on [s], and the mesh's RMS
/// acceleration beyond which the replay has diverged [m/s²]: 5 g, which no cloth hanging from
/// an arm reaches (the bases stay below 1 g on the benches' motions), while a mode that flutters
/// at the model's own step, x alternating by ±A every Ts, accelerates at 4 A / Ts² (a 1 mm
/// flutter at Ts 20 ms: 10 m/s²; measured on the FEM SOM n 10: 3.7–10 m/s² where it held, 110
/// m/s² and more where it diverged).
inline constexpr double kStabilityStretchS = 6.0;
inline constexpr double kDivergedAccelerationM_per_s2 = 5 * 9.81;

/// For every candidate parameter marked stable_upper: the base entry `base` with the effect
/// added (its other parameters at their starts) is replayed on the first kStabilityStretchS of
/// the first recording (resampled at the model's step, so that every step is seen), at the start and at the box's upper end; if the start holds and the
/// upper end diverges, at the upper end halved until it holds (at most 12 times), then three
/// geometric bisections between the last diverging and the first holding value. The returned
/// library has each such upper end lowered to the largest value that held (unchanged when the
/// upper end held, or when the start itself did not: then no edge can be told); `edges` gets one
/// entry per marked parameter. The parameters are tested in parallel on `pool`.
Library StableBoxes(const runner::ValidatedConfig& cfg, const Dataset& data, const Library& lib,
                    const DiagnoseOptions& opt, const nlohmann::json& base, learn::ThreadPool& pool,
                    std::vector<StableEdge>& edges);

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_STABILITY_H_
