// The controller-weight structures the authors learned with REPS (docs/method.md §4.3):
//   W1 θ = [q, r]            Q = q I,               R = r I
//   W2 θ = [qx, qy, qz, r]   Q = diag(qx, qy, qz),  R = r I
//   W3 θ = [qx, qy, qz, κ]   Q = diag(qx, qy, qz),  R = Q · 10^κ (R proportional to Q)
// Q and R are per axis (x, y, z), the same for both lower corners (Eq. (9) of the paper with
// W_Q = diag(Q) and W_R = diag(R) over the corners' coordinates).
#ifndef CLOTHMPC_LEARN_CONTROLLER_WEIGHTS_H_
#define CLOTHMPC_LEARN_CONTROLLER_WEIGHTS_H_

#include <string>
#include <vector>

#include <Eigen/Core>

namespace clothmpc::learn {

enum class WeightStructure { kW1, kW2, kW3 };

/// "W1", "W2", "W3" (as in the authors' folder names).
/// @throws InputError for anything else.
WeightStructure ParseWeightStructure(const std::string& name);
const char* WeightStructureName(WeightStructure s);

/// Names of θ's entries, e.g. {"q", "r"} for W1.
std::vector<std::string> WeightParamNames(WeightStructure s);

/// True for the entries of θ that are weights (every entry but W3's κ): these are bounded to
/// [0, 1] and normalised to a maximum of 1.
std::vector<bool> WeightMask(WeightStructure s);

/// The authors' initial distribution: μ0 = 0.5 for every weight, κ0 = 0; Σ0 = 0.5 I, κ
/// variance 1.
void InitialDistribution(WeightStructure s, Eigen::VectorXd* mean, Eigen::VectorXd* variance);

/// A sample is redrawn when a weight is < 0 or > 1, or every weight is 0 (docs/method.md §4.3).
bool FeasibleWeights(WeightStructure s, const Eigen::VectorXd& theta);

/// θ with its weight entries divided by their maximum (the cost only depends on the ratios;
/// the authors normalise every sample and the updated mean this way). θ with no positive
/// weight is returned unchanged.
Eigen::VectorXd NormaliseWeights(WeightStructure s, const Eigen::VectorXd& theta);

struct AxisWeights {
  Eigen::Vector3d q;  ///< per axis x, y, z
  Eigen::Vector3d r;
};

/// Q and R of θ.
/// @throws InputError when θ has the wrong size for the structure.
AxisWeights WeightsFromTheta(WeightStructure s, const Eigen::VectorXd& theta);

}  // namespace clothmpc::learn

#endif  // CLOTHMPC_LEARN_CONTROLLER_WEIGHTS_H_
