// Names a user may have mistyped: the edit distance and the "did you mean" choice, for the
// option tables' messages, the host's schema check and a plug-in's own lists (Ipopt's options).
#ifndef CLOTHMPC_SDK_NAMES_H_
#define CLOTHMPC_SDK_NAMES_H_

#include <algorithm>
#include <string>
#include <vector>

namespace clothmpc::sdk {

/// Levenshtein distance between two names (single-character edits).
inline size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// The known name a mistyped `name` most plausibly meant: the nearest by edit distance when it
/// is within max(2, |name| / 4) edits, else one that `name` is a prefix of or that is a prefix
/// of `name`; "" when none is.
inline std::string ClosestName(const std::string& name, const std::vector<std::string>& known) {
  std::string best;
  size_t best_distance = std::max<size_t>(2, name.size() / 4) + 1;
  for (const std::string& k : known) {
    const size_t d = EditDistance(name, k);
    if (d < best_distance) {
      best_distance = d;
      best = k;
    }
  }
  if (best.empty()) {
    for (const std::string& k : known) {
      if (!name.empty() && !k.empty() && (k.rfind(name, 0) == 0 || name.rfind(k, 0) == 0)) return k;
    }
  }
  return best;
}

}  // namespace clothmpc::sdk

#endif  // CLOTHMPC_SDK_NAMES_H_
