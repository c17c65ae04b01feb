#include "clothmpc/config/schema.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "clothmpc/common/error.h"
#include "clothmpc/sdk/names.h"

namespace clothmpc::config {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string FormatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string Article(const std::string& noun) {
  return (noun.empty() || std::string("aeiou").find(noun[0]) == std::string::npos ? "a " : "an ") +
         noun;
}

std::vector<std::string> Types(const json& schema) {
  std::vector<std::string> types;
  if (!schema.contains("type")) return types;
  const json& t = schema["type"];
  if (t.is_string()) {
    types.push_back(t.get<std::string>());
  } else if (t.is_array()) {
    for (const json& e : t) types.push_back(e.get<std::string>());
  }
  return types;
}

bool HasType(const json& value, const std::string& type) {
  if (type == "object") return value.is_object();
  if (type == "array") return value.is_array();
  if (type == "string") return value.is_string();
  if (type == "boolean") return value.is_boolean();
  if (type == "null") return value.is_null();
  if (type == "integer") return value.is_number_integer();
  if (type == "number") return value.is_number();
  return false;
}

std::string RangeText(const json& schema, bool integer) {
  const bool has_lo = schema.contains("minimum") || schema.contains("exclusiveMinimum");
  const bool has_hi = schema.contains("maximum") || schema.contains("exclusiveMaximum");
  const bool lo_open = schema.contains("exclusiveMinimum");
  const bool hi_open = schema.contains("exclusiveMaximum");
  const double lo = has_lo ? schema.value(lo_open ? "exclusiveMinimum" : "minimum", 0.0) : 0.0;
  const double hi = has_hi ? schema.value(hi_open ? "exclusiveMaximum" : "maximum", 0.0) : 0.0;
  (void)integer;
  if (has_lo && has_hi) {
    return std::string(" in ") + (lo_open ? "(" : "[") + FormatNumber(lo) + ", " +
           FormatNumber(hi) + (hi_open ? ")" : "]");
  }
  if (has_lo) return std::string(lo_open ? " > " : " >= ") + FormatNumber(lo);
  if (has_hi) return std::string(hi_open ? " < " : " <= ") + FormatNumber(hi);
  return "";
}

std::string Escape(const std::string& key) { return EscapeToken(key); }

}  // namespace

std::string DescribeAllowed(const json& schema) {
  std::string unit = schema.value("unit", std::string());
  // "1" (a count or a ratio) is the schema's way of saying dimensionless: nothing to print.
  const std::string unit_text = unit.empty() || unit == "1" ? "" : " [" + unit + "]";
  if (schema.contains("enum")) {
    std::string s = "expected one of ";
    bool first = true;
    for (const json& e : schema["enum"]) {
      s += (first ? "" : ", ") + e.dump();
      first = false;
    }
    return s;
  }
  const std::vector<std::string> types = Types(schema);
  if (types.size() == 1) {
    const std::string& t = types[0];
    if (t == "integer") return "expected an integer" + RangeText(schema, true) + unit_text;
    if (t == "number") return "expected a number" + RangeText(schema, false) + unit_text;
    if (t == "boolean") return "expected true or false";
    if (t == "string") {
      return schema.value("x-file", false) ? "expected the path of an existing file"
                                           : "expected a string";
    }
    if (t == "object") return "expected an object";
    if (t == "array") {
      std::string items;
      if (schema.contains("items")) {
        const std::vector<std::string> it = Types(schema["items"]);
        if (it.size() == 1) items = it[0] == "integer" ? "integers" : it[0] + "s";
      }
      const int lo = schema.value("minItems", -1), hi = schema.value("maxItems", -1);
      if (lo >= 0 && lo == hi) {
        return "expected an array of " + std::to_string(lo) + " " +
               (items.empty() ? "values" : items) + unit_text;
      }
      return "expected an array" + (items.empty() ? "" : " of " + items) + unit_text;
    }
  }
  if (types.size() > 1) {
    std::string s = "expected ";
    for (size_t i = 0; i < types.size(); ++i) {
      s += (i == 0 ? "" : (i + 1 == types.size() ? " or " : ", ")) +
           (types[i] == "null" ? std::string("null") : Article(types[i]));
    }
    return s + unit_text;
  }
  return "see `clothmpc plugins --describe`";
}

std::vector<Issue> Validator::Validate(Document& doc, const json& schema,
                                       const std::string& pointer) {
  std::vector<Issue> issues;
  json& value = pointer.empty() ? doc.value : doc.value[json::json_pointer(pointer)];
  Check(doc, value, schema, pointer, issues);
  // A key or string the user wrote may hold a newline or a control code: one line each.
  for (Issue& i : issues) i.message = OneLine(i.message);
  return issues;
}

void Validator::CheckComponent(Document& doc, json& value, const std::string& kind,
                               const std::string& pointer, std::vector<Issue>& issues) {
  if (!value.is_object()) {
    issues.push_back({pointer, FormatIssue(doc, pointer, ValueText(value),
                                           "expected a component entry {\"plugin\": \"" + kind +
                                               "/<name>\", ...}")});
    return;
  }
  const std::string plugin_ptr = pointer + "/plugin";
  if (!value.contains("plugin") || !value["plugin"].is_string()) {
    issues.push_back({plugin_ptr, FormatIssue(doc, plugin_ptr,
                                              value.contains("plugin") ? ValueText(value["plugin"])
                                                                       : "",
                                              "expected a plug-in name \"" + kind + "/<name>\"")});
    return;
  }
  const std::string name = value["plugin"].get<std::string>();
  std::string allowed;
  const json* schema = resolver_ ? resolver_(kind, name, &allowed) : nullptr;
  if (schema == nullptr) {
    issues.push_back({plugin_ptr, doc.OriginOf(plugin_ptr) + ": " + plugin_ptr + " = \"" + name +
                                      "\" is not a known plug-in; " + allowed + "."});
    return;
  }
  json plugin_name = value["plugin"];
  value.erase("plugin");
  // A model entry may carry "effects" (docs/models.md "Effects"): the host strips it before the model
  // sees the entry and wraps the model, so it is checked here as a list of effect entries.
  std::optional<json> effects;
  if (kind == "model" && value.contains("effects")) {
    effects = std::move(value["effects"]);
    value.erase("effects");
  }
  Check(doc, value, *schema, pointer, issues);
  if (effects) {
    static const json kEffects = json::parse(
        R"({"type": "array", "items": {"x-component": "effect"}})");
    Check(doc, *effects, kEffects, pointer + "/effects", issues);
  }
  // Put "plugin" first again (readability of config.resolved.json), "effects" last.
  json ordered = json::object();
  ordered["plugin"] = plugin_name;
  for (auto it = value.begin(); it != value.end(); ++it) ordered[it.key()] = it.value();
  if (effects) ordered["effects"] = std::move(*effects);
  value = std::move(ordered);
}

void Validator::Check(Document& doc, json& value, const json& schema, const std::string& pointer,
                      std::vector<Issue>& issues) {
  if (schema.contains("x-component")) {
    CheckComponent(doc, value, schema["x-component"].get<std::string>(), pointer, issues);
    return;
  }
  auto fail = [&](const std::string& allowed) {
    issues.push_back({pointer, FormatIssue(doc, pointer, ValueText(value), allowed)});
  };
  const std::vector<std::string> types = Types(schema);
  if (!types.empty() &&
      std::none_of(types.begin(), types.end(), [&](const std::string& t) { return HasType(value, t); })) {
    fail(DescribeAllowed(schema));
    return;
  }
  if (schema.contains("enum")) {
    const json& options = schema["enum"];
    if (std::find(options.begin(), options.end(), value) == options.end()) {
      fail(DescribeAllowed(schema));
      return;
    }
  }
  if (value.is_number()) {
    const double v = value.get<double>();
    const bool bad = !std::isfinite(v) ||
                     (schema.contains("minimum") && v < schema["minimum"].get<double>()) ||
                     (schema.contains("maximum") && v > schema["maximum"].get<double>()) ||
                     (schema.contains("exclusiveMinimum") &&
                      v <= schema["exclusiveMinimum"].get<double>()) ||
                     (schema.contains("exclusiveMaximum") &&
                      v >= schema["exclusiveMaximum"].get<double>());
    if (bad) {
      fail(DescribeAllowed(schema));
      return;
    }
  }
  if (value.is_string() && schema.value("x-file", false)) {
    const fs::path given = value.get<std::string>();
    const fs::path resolved =
        given.is_absolute() ? given : (doc.DirOf(pointer) / given).lexically_normal();
    std::error_code ec;
    if (given.empty() || !fs::exists(resolved, ec)) {
      fail("no such file (resolved to " + resolved.string() + ")");
      return;
    }
    value = fs::absolute(resolved, ec).lexically_normal().string();
  }
  if (value.is_array()) {
    const int lo = schema.value("minItems", -1), hi = schema.value("maxItems", -1);
    if ((lo >= 0 && static_cast<int>(value.size()) < lo) ||
        (hi >= 0 && static_cast<int>(value.size()) > hi)) {
      fail(DescribeAllowed(schema));
      return;
    }
    if (schema.contains("items")) {
      for (size_t i = 0; i < value.size(); ++i) {
        Check(doc, value[i], schema["items"], pointer + "/" + std::to_string(i), issues);
      }
    }
  }
  if (value.is_object()) {
    const json empty = json::object();
    const json& properties = schema.contains("properties") ? schema["properties"] : empty;
    // Unknown keys are errors unless the schema opens the object (style.md: OCS2's silent
    // defaults hide typos).
    const json additional = schema.value("additionalProperties", json(false));
    for (auto it = value.begin(); it != value.end(); ++it) {
      if (properties.contains(it.key())) continue;
      const std::string child = pointer + "/" + Escape(it.key());
      if (additional.is_object()) {
        Check(doc, it.value(), additional, child, issues);
        continue;
      }
      if (additional.is_boolean() && additional.get<bool>()) continue;
      std::vector<std::string> keys;
      for (auto p = properties.begin(); p != properties.end(); ++p) keys.push_back(p.key());
      const std::string suggestion = sdk::ClosestName(it.key(), keys);
      std::string allowed = "unknown key";
      if (!suggestion.empty()) allowed += " (did you mean \"" + suggestion + "\"?)";
      if (keys.empty()) {
        allowed += "; this entry takes no keys";
      } else {
        allowed += "; allowed keys: ";
        for (size_t i = 0; i < keys.size(); ++i) allowed += (i ? ", " : "") + keys[i];
      }
      issues.push_back({child, FormatIssue(doc, child, ValueText(it.value()), allowed)});
    }
    for (auto p = properties.begin(); p != properties.end(); ++p) {
      const std::string child = pointer + "/" + Escape(p.key());
      if (!value.contains(p.key())) {
        if (p.value().contains("default")) {
          value[p.key()] = p.value()["default"];
        } else {
          continue;
        }
      }
      Check(doc, value[p.key()], p.value(), child, issues);
    }
    if (schema.contains("required")) {
      for (const json& r : schema["required"]) {
        const std::string key = r.get<std::string>();
        if (!value.contains(key)) {
          const std::string child = pointer + "/" + Escape(key);
          const json sub = properties.contains(key) ? properties[key] : json::object();
          std::string what = sub.contains("x-component")
                                 ? "required: a component entry {\"plugin\": \"" +
                                       sub["x-component"].get<std::string>() + "/<name>\", ...}"
                                 : "required; " + DescribeAllowed(sub);
          issues.push_back({child, FormatIssue(doc, child, "", what)});
        }
      }
    }
  }
}

}  // namespace clothmpc::config
