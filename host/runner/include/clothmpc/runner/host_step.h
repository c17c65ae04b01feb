// The host owns the sampling time Ts (/controller/ts_s): it hands it to every plug-in in the
// context, and a model that reports stepping at another Ts is an error, not a value the loop
// quietly prefers (the COM's matrices of Eq. (1) hold for one Ts only).
#ifndef CLOTHMPC_RUNNER_HOST_STEP_H_
#define CLOTHMPC_RUNNER_HOST_STEP_H_

#include <cmath>
#include <cstdio>
#include <string>

#include "clothmpc/common/error.h"

namespace clothmpc::runner {

/// Returns host_ts_s when the plug-in's reported step agrees with it (to 1e-12 relative; a
/// plug-in that reports none, <= 0, agrees). @throws InputError naming `who`, both steps.
inline double CheckedStep(double host_ts_s, double plugin_ts_s, const std::string& who) {
  if (plugin_ts_s > 0 && std::abs(plugin_ts_s - host_ts_s) > 1e-12 * host_ts_s) {
    char buf[256];
    std::snprintf(buf, sizeof(buf),
                  "%s steps at Ts = %.12g s, the experiment's /controller/ts_s is %.12g s; a plug-in "
                  "takes the host's Ts from its context",
                  who.c_str(), plugin_ts_s, host_ts_s);
    throw InputError(buf);
  }
  return host_ts_s;
}

}  // namespace clothmpc::runner

#endif  // CLOTHMPC_RUNNER_HOST_STEP_H_
