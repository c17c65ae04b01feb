// Two kinds of failure (style.md, after Drake): InputError is the user's (bad config, bad
// file; exit status 2, nothing written), RuntimeError is the run's (exit status 1).
#ifndef CLOTHMPC_COMMON_ERROR_H_
#define CLOTHMPC_COMMON_ERROR_H_

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace clothmpc {

/// `text` with every control character written as an escape (\n, \r, \t, \xNN), so that a
/// message quoting what the user wrote (a JSON key or string, a file name, a --set) stays on one
/// line and prints no terminal control codes (docs/reliability.md).
std::string OneLine(std::string_view text);

/// A user-caused failure: the message names where (file, JSON pointer, line), the value and
/// what is allowed. Every issue is one line by construction (OneLine): an error with several
/// issues (a config that fails validation in several places) has one line per issue.
class InputError : public std::runtime_error {
 public:
  /// One issue.
  explicit InputError(std::string_view issue) : InputError(std::vector<std::string>{std::string(issue)}) {}
  explicit InputError(const std::string& issue) : InputError(std::string_view(issue)) {}
  explicit InputError(const char* issue) : InputError(std::string_view(issue)) {}
  /// Several issues, one line each, in this order.
  explicit InputError(const std::vector<std::string>& issues);
  /// `cause` in the context `prefix` (e.g. "rec/: "): each of its lines prefixed.
  InputError(std::string_view prefix, const InputError& cause);

  const std::vector<std::string>& issues() const { return issues_; }

 private:
  std::vector<std::string> issues_;
};

/// A failure while running (solver crash, I/O error on output, plug-in error at run time).
class RuntimeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace clothmpc

#endif  // CLOTHMPC_COMMON_ERROR_H_
