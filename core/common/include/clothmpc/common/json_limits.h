// JSON input with a bound on nesting: every walk over a parsed value (provenance, merging,
// validation, dump) recurses, so a hostile file of 100 000 nested brackets would overflow the
// stack. The parser itself is iterative; the bound is checked as it goes.
#ifndef CLOTHMPC_COMMON_JSON_LIMITS_H_
#define CLOTHMPC_COMMON_JSON_LIMITS_H_

#include <string>

#include <nlohmann/json.hpp>

#include "clothmpc/common/error.h"

namespace clothmpc {

/// Deeper than this is no config, trajectory or recording of this project (they nest < 10).
constexpr int kMaxJsonDepth = 64;

/// Parses `text` like nlohmann::json::parse (a json::parse_error for bad JSON, for the
/// caller's line:column message).
/// @throws InputError "WHERE: nested deeper than 64 levels; ..." for deeper input.
inline nlohmann::json ParseJsonBounded(const std::string& text, const std::string& where) {
  return nlohmann::json::parse(text, [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json&) {
    if (depth >= kMaxJsonDepth && (event == nlohmann::json::parse_event_t::object_start ||
                                   event == nlohmann::json::parse_event_t::array_start)) {
      throw InputError(where + ": nested deeper than " + std::to_string(kMaxJsonDepth) +
                       " levels; expected a config, trajectory or recording file");
    }
    return true;
  });
}

}  // namespace clothmpc

#endif  // CLOTHMPC_COMMON_JSON_LIMITS_H_
