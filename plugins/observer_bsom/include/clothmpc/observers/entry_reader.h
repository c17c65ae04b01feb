// Defensive reading of an observer's component entry. The host validates the entry against
// the plug-in's schema first, but a plug-in may be created by a test or by another host, so
// every value is checked again here with a message of the form
//   observer/ema: /alpha = 0; expected a number in (0, 1]
#ifndef CLOTHMPC_OBSERVERS_ENTRY_READER_H_
#define CLOTHMPC_OBSERVERS_ENTRY_READER_H_

#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/plugin.h"

namespace clothmpc::observers {

/// Returns the shortest decimal text of `v` that reads as `v` at 12 digits ("0.66", "1e-06").
inline std::string NumberText(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.12g", v);
  return buffer;
}

/// Reads keys of one component entry; every failure throws sdk::Error naming the plug-in, the
/// key, the value and what is allowed. Borrows `entry`, which must outlive the reader.
class EntryReader {
 public:
  /// @throws sdk::Error when `entry` is not an object or holds a key outside `known` (the key
  /// "plugin" is always allowed: the host strips it before validating but passes it on).
  EntryReader(std::string plugin_name, const nlohmann::json& entry,
              const std::set<std::string>& known)
      : name_(std::move(plugin_name)), entry_(entry) {
    if (!entry_.is_object()) {
      throw sdk::Error(name_ + ": the component entry is " + entry_.dump() +
                       "; expected a JSON object");
    }
    for (auto it = entry_.begin(); it != entry_.end(); ++it) {
      if (it.key() == "plugin" || known.count(it.key()) != 0) continue;
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw sdk::Error(name_ + ": /" + it.key() + " is not a known key; known: " +
                       (list.empty() ? "none" : list));
    }
  }

  const std::string& plugin_name() const { return name_; }

  /// True when the entry holds `key`.
  bool Has(const std::string& key) const { return entry_.contains(key); }

  /// The raw value of `key`. @pre Has(key).
  const nlohmann::json& Raw(const std::string& key) const { return entry_.at(key); }

  /// Throws sdk::Error "<plugin>: /<key> = <value>; expected <allowed>".
  [[noreturn]] void Fail(const std::string& key, const nlohmann::json& value,
                         const std::string& allowed) const {
    throw sdk::Error(name_ + ": /" + key + " = " + value.dump() + "; expected " + allowed);
  }

  /// A number in the interval [lo, hi] (open at an end when lo_open / hi_open), or `fallback`
  /// when absent. Non-finite values are rejected.
  double Number(const std::string& key, double fallback, double lo, bool lo_open, double hi,
                bool hi_open) const {
    if (!Has(key)) return fallback;
    const nlohmann::json& v = Raw(key);
    const std::string allowed = std::string("a number in ") + (lo_open ? "(" : "[") +
                                NumberText(lo) + ", " + NumberText(hi) + (hi_open ? ")" : "]");
    if (!v.is_number()) Fail(key, v, allowed);
    const double x = v.get<double>();
    const bool ok =
        std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
    if (!ok) Fail(key, v, allowed);
    return x;
  }

  /// A number > lo (lo_open) or >= lo, without an upper bound, or `fallback` when absent.
  double NumberAbove(const std::string& key, double fallback, double lo, bool lo_open) const {
    if (!Has(key)) return fallback;
    const nlohmann::json& v = Raw(key);
    const std::string allowed =
        std::string("a number ") + (lo_open ? "> " : ">= ") + NumberText(lo);
    if (!v.is_number()) Fail(key, v, allowed);
    const double x = v.get<double>();
    if (!std::isfinite(x) || !(lo_open ? x > lo : x >= lo)) Fail(key, v, allowed);
    return x;
  }

  /// An integer in [lo, hi], or `fallback` when absent.
  int Integer(const std::string& key, int fallback, int lo, int hi) const {
    if (!Has(key)) return fallback;
    const nlohmann::json& v = Raw(key);
    const std::string allowed =
        "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v.is_number_integer()) Fail(key, v, allowed);
    const long long x = v.get<long long>();
    if (x < lo || x > hi) Fail(key, v, allowed);
    return static_cast<int>(x);
  }

  /// One of `options`, or `fallback` when absent.
  std::string Enum(const std::string& key, const std::string& fallback,
                   const std::vector<std::string>& options) const {
    if (!Has(key)) return fallback;
    const nlohmann::json& v = Raw(key);
    std::string allowed = "one of ";
    for (size_t i = 0; i < options.size(); ++i) allowed += (i ? ", \"" : "\"") + options[i] + "\"";
    if (!v.is_string()) Fail(key, v, allowed);
    const std::string s = v.get<std::string>();
    for (const std::string& o : options) {
      if (s == o) return s;
    }
    Fail(key, v, allowed);
  }

  /// A component entry {"plugin": "<kind>/<name>", ...}, or `fallback` when absent.
  nlohmann::json Component(const std::string& key, const std::string& kind,
                           const nlohmann::json& fallback) const {
    if (!Has(key)) return fallback;
    const nlohmann::json& v = Raw(key);
    const bool ok = v.is_object() && v.contains("plugin") && v["plugin"].is_string() &&
                    v["plugin"].get<std::string>().rfind(kind + "/", 0) == 0;
    if (!ok) Fail(key, v, "a component entry {\"plugin\": \"" + kind + "/<name>\", ...}");
    return v;
  }

 private:
  std::string name_;
  const nlohmann::json& entry_;
};

}  // namespace clothmpc::observers

#endif  // CLOTHMPC_OBSERVERS_ENTRY_READER_H_
