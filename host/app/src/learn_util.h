// Small pieces shared by commands: the -j N of the learning commands, a printf-formatted number.
#ifndef CLOTHMPC_APP_LEARN_UTIL_H_
#define CLOTHMPC_APP_LEARN_UTIL_H_

#include <string>

#include "command_line.h"

namespace clothmpc::app {

/// The -j N of a learning command: 1 when not given.
/// @throws InputError for a value that is not an integer in [1, 256].
int JobsArg(const ParsedArgs& args);

/// printf-formatted number (error messages).
std::string Num(double v, const char* fmt = "%.15g");

}  // namespace clothmpc::app

#endif  // CLOTHMPC_APP_LEARN_UTIL_H_
