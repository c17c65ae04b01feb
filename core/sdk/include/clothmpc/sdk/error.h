// The one exception type of plug-in code (plugin.h turns it into a status and a message at the
// ABI boundary).
#ifndef CLOTHMPC_SDK_ERROR_H_
#define CLOTHMPC_SDK_ERROR_H_

#include <stdexcept>

namespace clothmpc::sdk {

/// Thrown by plug-in code for user-caused failures; its message reaches the host verbatim.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace clothmpc::sdk

#endif  // CLOTHMPC_SDK_ERROR_H_
