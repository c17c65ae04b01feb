#include "algorithms.h"

namespace clothmpc::solver_nlopt {
namespace {

// Fields: name, NLopt id, equality, inequality, uses_gradient, needs_local, needs_finite_bounds.
// The algorithms both lists offer, written once: they have the same properties as top-level
// algorithms and as sub-problem optimisers of the AUGLAG family.
constexpr Algorithm kSlsqp = {"slsqp", NLOPT_LD_SLSQP, true, true, true, false, false};
constexpr Algorithm kCobyla = {"cobyla", NLOPT_LN_COBYLA, true, true, false, false, false};
constexpr Algorithm kMma = {"mma", NLOPT_LD_MMA, false, true, true, false, false};
constexpr Algorithm kCcsaq = {"ccsaq", NLOPT_LD_CCSAQ, false, true, true, false, false};

constexpr Algorithm kAlgorithms[] = {
    kSlsqp,
    {"auglag", NLOPT_AUGLAG, true, true, true, true, false},
    {"auglag_eq", NLOPT_AUGLAG_EQ, true, true, true, true, false},
    kCobyla,
    {"isres", NLOPT_GN_ISRES, true, true, false, false, true},
    kMma,
    kCcsaq,
};

// Sub-problem optimisers for the AUGLAG family: all of them honour bounds.
constexpr Algorithm kLocalAlgorithms[] = {
    kSlsqp,
    {"lbfgs", NLOPT_LD_LBFGS, false, false, true, false, false},
    kMma,
    kCcsaq,
    {"tnewton", NLOPT_LD_TNEWTON_PRECOND_RESTART, false, false, true, false, false},
    kCobyla,
    {"bobyqa", NLOPT_LN_BOBYQA, false, false, false, false, false},
};

template <size_t N>
const Algorithm* Find(const Algorithm (&table)[N], const std::string& name) {
  for (const Algorithm& a : table) {
    if (name == a.name) return &a;
  }
  return nullptr;
}

template <size_t N>
std::string Names(const Algorithm (&table)[N], bool equality_only) {
  std::string list;
  for (const Algorithm& a : table) {
    if (equality_only && !a.equality) continue;
    list += (list.empty() ? "" : ", ") + std::string(a.name);
  }
  return list;
}

}  // namespace

const Algorithm* FindAlgorithm(const std::string& name) { return Find(kAlgorithms, name); }
const Algorithm* FindLocalAlgorithm(const std::string& name) {
  return Find(kLocalAlgorithms, name);
}
std::string AlgorithmNames() { return Names(kAlgorithms, false); }
std::string LocalAlgorithmNames() { return Names(kLocalAlgorithms, false); }
std::string EqualityAlgorithmNames() { return Names(kAlgorithms, true); }

}  // namespace clothmpc::solver_nlopt
