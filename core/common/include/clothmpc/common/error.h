// Two kinds of failure (style.md, after Drake): InputError is the user's (bad config, bad
// file; exit status 2, nothing written), RuntimeError is the run's (exit status 1).
#ifndef CLOTHMPC_COMMON_ERROR_H_
#define CLOTHMPC_COMMON_ERROR_H_

#include <stdexcept>
#include <string>

namespace clothmpc {

/// A user-caused failure: the message names where (file, JSON pointer, line), the value and
/// what is allowed.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A failure while running (solver crash, I/O error on output, plug-in error at run time).
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace clothmpc

#endif  // CLOTHMPC_COMMON_ERROR_H_
