// Declared options: every key of a plug-in's component entry is written once, in an
// OptionTable (name, type, unit, range or choices, default, description). The table gives the
// JSON schema the plug-in's descriptor returns (the host validates entries and prints
// `clothmpc schema` / `clothmpc plugins --describe` from it) and reads the entry into typed
// values with the same checks, so the schema and the reader cannot disagree. The host
// validates an entry against the schema first; a plug-in may be created by a test or another
// host, so every value is checked again here, with one-line messages of the form
//   model/linear_com: /n_rows = 1; expected an integer >= 2
// Header-only, like the rest of the SDK: it compiles into the plug-in.
#ifndef CLOTHMPC_SDK_OPTIONS_H_
#define CLOTHMPC_SDK_OPTIONS_H_

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/sdk/names.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::sdk {

/// Returns the shortest decimal text of `v` that reads as `v` at 12 digits ("0.66", "1e-06").
inline std::string NumberText(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.12g", v);
  return buffer;
}

/// The default of an option that has none: the entry may omit it, the plug-in asks Has().
inline const nlohmann::json kNoDefault = nlohmann::json(nlohmann::json::value_t::discarded);

enum class OptionType {
  kInteger,    ///< an integer (read as int)
  kNumber,     ///< a finite number
  kBoolean,    ///< true or false
  kString,     ///< any string
  kEnum,       ///< one of the choices (a string)
  kNumbers,    ///< an array of finite numbers; the range applies to every item
  kStrings,    ///< an array of strings
  kObject,     ///< an object: free (name -> value) or, with a nested table, checked
  kList,       ///< an array of entries, each checked against the item table
  kComponent,  ///< a component entry {"plugin": "<kind>/<name>", ...} created through the host
  kCustom,     ///< any JSON value of a shape the plug-in checks itself (schema via Schema())
};

class OptionTable;

/// One declared option. Built through OptionTable's builder calls.
struct Option {
  std::string name;
  OptionType type = OptionType::kNumber;
  std::string unit;         ///< e.g. "N s/m^3"; "" for non-numeric, and for dimensionless (the schema says "1")
  std::string description;
  nlohmann::json fallback = kNoDefault;  ///< the default, as written into the schema
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  nlohmann::json lo_json, hi_json;  ///< the bounds as written into the schema (int or float)
  std::vector<std::string> choices;  ///< kEnum
  int min_items = -1, max_items = -1;  ///< kNumbers, kList
  std::string expected;       ///< replaces the generated "expected ..." text when not empty
  std::string item_expected;  ///< the same for one item of kNumbers
  std::string kind;           ///< kComponent: "model", "observer", ...
  std::shared_ptr<const OptionTable> nested;  ///< kObject (checked), kList (item table)
  bool param = false;         ///< a learnable parameter (effects: get/set_params)
  /// kInteger: when not empty, 0 is allowed besides the range and means this ("= n_rows").
  std::string zero_means;
  nlohmann::json schema_extra = nlohmann::json::object();  ///< merged into the option's schema

  bool has_default() const { return !fallback.is_discarded(); }
  bool numeric() const {
    return type == OptionType::kInteger || type == OptionType::kNumber ||
           type == OptionType::kNumbers;
  }
  /// True when the finite number `x` is within the declared range.
  bool InRange(double x) const {
    if (!zero_means.empty() && x == 0) return true;
    return std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }
};

/// How a table words its messages. The defaults are the house form; solvers end their
/// messages with a full stop and name unknown keys first ("unknown key /x; known keys: ...").
struct MessageStyle {
  std::string end;               ///< appended to every message ("" or ".")
  bool unit_in_expected = false; ///< "a number >= 0 [s]" instead of "a number >= 0"
  bool unknown_key_first = false;  ///< "unknown key /x; known keys: a, b" form
};

/// The options of one component entry (or of a nested object / list item).
class OptionTable {
 public:
  /// `plugin_name` prefixes every message ("model/linear_com"); `description` is the schema's.
  explicit OptionTable(std::string plugin_name, std::string description = "")
      : name_(std::move(plugin_name)), description_(std::move(description)) {}

  // ---- declaring options (each call adds one; the modifiers below change the last one) ----

  OptionTable& Integer(std::string name, nlohmann::json fallback, std::string description) {
    return Add(std::move(name), OptionType::kInteger, std::move(fallback), "",
               std::move(description));
  }
  OptionTable& Number(std::string name, nlohmann::json fallback, std::string unit,
                      std::string description) {
    return Add(std::move(name), OptionType::kNumber, std::move(fallback), std::move(unit),
               std::move(description));
  }
  OptionTable& Boolean(std::string name, nlohmann::json fallback, std::string description) {
    return Add(std::move(name), OptionType::kBoolean, std::move(fallback), "",
               std::move(description));
  }
  OptionTable& String(std::string name, nlohmann::json fallback, std::string description) {
    return Add(std::move(name), OptionType::kString, std::move(fallback), "",
               std::move(description));
  }
  OptionTable& Enum(std::string name, nlohmann::json fallback, std::vector<std::string> choices,
                    std::string description) {
    Add(std::move(name), OptionType::kEnum, std::move(fallback), "", std::move(description));
    options_.back().choices = std::move(choices);
    return *this;
  }
  /// An array of numbers; Items() sets its length, Min()/Max()/... the range of every item.
  OptionTable& Numbers(std::string name, nlohmann::json fallback, std::string unit,
                       std::string description) {
    return Add(std::move(name), OptionType::kNumbers, std::move(fallback), std::move(unit),
               std::move(description));
  }
  /// An array of strings; Items() sets its length.
  OptionTable& Strings(std::string name, nlohmann::json fallback, std::string description) {
    return Add(std::move(name), OptionType::kStrings, std::move(fallback), "",
               std::move(description));
  }
  /// A free object (name -> value), checked only to be an object.
  OptionTable& Object(std::string name, nlohmann::json fallback, std::string description) {
    return Add(std::move(name), OptionType::kObject, std::move(fallback), "",
               std::move(description));
  }
  /// A nested entry checked against `nested` (its messages carry the pointer "/name/key").
  OptionTable& Object(std::string name, const OptionTable& nested, nlohmann::json fallback,
                      std::string description) {
    Add(std::move(name), OptionType::kObject, std::move(fallback), "", std::move(description));
    options_.back().nested = std::make_shared<OptionTable>(nested);
    return *this;
  }
  /// An array of entries, each checked against `item`.
  OptionTable& List(std::string name, const OptionTable& item, nlohmann::json fallback,
                    std::string description) {
    Add(std::move(name), OptionType::kList, std::move(fallback), "", std::move(description));
    options_.back().nested = std::make_shared<OptionTable>(item);
    return *this;
  }
  /// A component entry of `kind` ("model", "observer", ...) that the plug-in creates through
  /// the host.
  OptionTable& Component(std::string name, std::string kind, nlohmann::json fallback,
                         std::string description) {
    Add(std::move(name), OptionType::kComponent, std::move(fallback), "",
        std::move(description));
    options_.back().kind = std::move(kind);
    return *this;
  }

  /// An option of a shape the other kinds do not cover (e.g. a 3 x 3 matrix by rows): its
  /// schema comes from Schema(), the plug-in reads it with Entry::Raw() and checks it itself.
  OptionTable& Custom(std::string name, nlohmann::json fallback, std::string description) {
    return Add(std::move(name), OptionType::kCustom, std::move(fallback), "",
               std::move(description));
  }

  /// Inclusive lower bound (x >= v). An int `v` is written into the schema as an integer.
  template <class T>
  OptionTable& Min(T v) { return Lower(static_cast<double>(v), nlohmann::json(v), false); }
  /// Exclusive lower bound (x > v).
  template <class T>
  OptionTable& Above(T v) { return Lower(static_cast<double>(v), nlohmann::json(v), true); }
  /// Inclusive upper bound (x <= v).
  template <class T>
  OptionTable& Max(T v) { return Upper(static_cast<double>(v), nlohmann::json(v), false); }
  /// Exclusive upper bound (x < v).
  template <class T>
  OptionTable& Below(T v) { return Upper(static_cast<double>(v), nlohmann::json(v), true); }
  /// Inclusive range [lo, hi].
  template <class L, class H>
  OptionTable& Range(L lo, H hi) { return Min(lo).Max(hi); }
  /// Allows 0 besides the range of the last option (an integer), meaning `meaning`: e.g.
  /// `.Integer("n_cols", 0, ...).Range(3, 1000).OrZero("= n_rows")` reads 0 or 3..1000 and
  /// words its message "expected 0 (= n_rows) or an integer in [3, 1000]". The schema's
  /// minimum is 0, so the host's validation lets 0 through and the table refuses 1 and 2.
  OptionTable& OrZero(std::string meaning) {
    Last().zero_means = std::move(meaning);
    return *this;
  }
  /// Array length bounds (kNumbers, kList); -1 = none.
  OptionTable& Items(int min_items, int max_items) {
    Last().min_items = min_items;
    Last().max_items = max_items;
    return *this;
  }
  /// Replaces the generated "expected ..." text of the last option (and of its items: an
  /// array's numbers, a list's entries).
  OptionTable& Expect(std::string text, std::string item_text = "") {
    Last().expected = std::move(text);
    Last().item_expected = std::move(item_text);
    return *this;
  }
  /// Sets the unit of the last option (for kinds declared without one, e.g. an integer).
  OptionTable& Unit(std::string unit) {
    Last().unit = std::move(unit);
    return *this;
  }
  /// Marks the last option a learnable parameter (effects: reported by ParamNames()).
  OptionTable& Param() {
    Last().param = true;
    return *this;
  }
  /// Merges further schema keywords into the last option's schema (e.g. "x-file": true); a
  /// null value removes the keyword (e.g. a bound the plug-in checks but the schema omits).
  OptionTable& Schema(const nlohmann::json& extra) {
    Last().schema_extra.update(extra);
    return *this;
  }

  /// The schema refuses keys it does not declare ("additionalProperties": false).
  OptionTable& Closed() {
    closed_ = true;
    return *this;
  }
  /// Further keywords of the table's own schema (e.g. "required": [...] of a list item).
  OptionTable& Keywords(const nlohmann::json& extra) {
    keywords_.update(extra);
    return *this;
  }
  OptionTable& Style(MessageStyle style) {
    style_ = std::move(style);
    return *this;
  }

  // ---- using the table ----

  const std::string& plugin_name() const { return name_; }
  const std::vector<Option>& options() const { return options_; }
  const MessageStyle& style() const { return style_; }
  /// The option `key`, or nullptr.
  const Option* Find(const std::string& key) const {
    for (const Option& o : options_) {
      if (o.name == key) return &o;
    }
    return nullptr;
  }
  /// The option `key`. @throws std::logic_error when the table does not declare it (a bug).
  const Option& At(const std::string& key) const {
    const Option* o = Find(key);
    if (o == nullptr) throw std::logic_error(name_ + ": option " + key + " is not declared");
    return *o;
  }

  /// The JSON schema of the entry: {"type": "object", "description", "properties": {...}}.
  nlohmann::json SchemaJson() const {
    nlohmann::json s = {{"type", "object"}};
    if (!description_.empty()) s["description"] = description_;
    if (closed_) s["additionalProperties"] = false;
    nlohmann::json properties = nlohmann::json::object();
    for (const Option& o : options_) properties[o.name] = OptionSchema(o);
    s["properties"] = std::move(properties);
    s.update(keywords_);
    return s;
  }
  /// The schema as text, for the descriptor. The pointer lives as long as the table (declare
  /// the table as a function-local static, or use TableOf).
  const char* schema_text() const {
    if (!schema_text_) schema_text_ = std::make_shared<std::string>(SchemaJson().dump());
    return schema_text_->c_str();
  }

  /// What option `o` allows, as messages print it: "a number in (0, 1]", "one of "a", "b"".
  std::string Expected(const Option& o) const {
    if (!o.expected.empty()) return o.expected;
    std::string s;
    switch (o.type) {
      case OptionType::kInteger:
        s = "an integer" + RangeText(o, true);
        if (!o.zero_means.empty()) s = "0 (" + o.zero_means + ") or " + s;
        break;
      case OptionType::kNumber: s = "a number" + RangeText(o, false); break;
      case OptionType::kBoolean: return "true or false";
      case OptionType::kString: return "a string";
      case OptionType::kEnum: {
        s = "one of ";
        for (size_t i = 0; i < o.choices.size(); ++i) {
          s += (i ? ", \"" : "\"") + o.choices[i] + "\"";
        }
        return s;
      }
      case OptionType::kNumbers: {
        s = "an array of " + CountText(o) + "numbers";
        const std::string range = RangeText(o, false);
        if (!range.empty()) s += ", each" + range;
        break;
      }
      case OptionType::kStrings: return "an array of " + CountText(o) + "strings";
      case OptionType::kObject: return "an object";
      case OptionType::kList: return "an array of entries";
      case OptionType::kComponent:
        return "a component entry {\"plugin\": \"" + o.kind + "/<name>\", ...}";
      case OptionType::kCustom: return "see the schema";
    }
    if (style_.unit_in_expected && !o.unit.empty()) s += " [" + o.unit + "]";
    return s;
  }
  /// What one item of the array option `o` allows ("a number <= 0").
  std::string ItemExpected(const Option& o) const {
    if (!o.item_expected.empty()) return o.item_expected;
    std::string s = "a number" + RangeText(o, false);
    if (style_.unit_in_expected && !o.unit.empty()) s += " [" + o.unit + "]";
    return s;
  }

  /// The declared key closest to `key` by edit distance, or "" when none is close (for "did
  /// you mean" hints in a plug-in's own messages).
  std::string Suggest(const std::string& key) const {
    std::vector<std::string> names;
    for (const Option& o : options_) names.push_back(o.name);
    return ClosestName(key, names);
  }

  /// "<plugin>: /<pointer> = <value>; expected <allowed>", as an sdk::Error.
  [[noreturn]] void Fail(const std::string& pointer, const nlohmann::json& value,
                         const std::string& allowed) const {
    throw Error(name_ + ": /" + pointer + " = " + value.dump() + "; expected " + allowed +
                style_.end);
  }

 private:
  OptionTable& Add(std::string name, OptionType type, nlohmann::json fallback, std::string unit,
                   std::string description) {
    Option o;
    o.name = std::move(name);
    o.type = type;
    o.fallback = std::move(fallback);
    o.unit = std::move(unit);
    o.description = std::move(description);
    options_.push_back(std::move(o));
    schema_text_.reset();
    return *this;
  }
  Option& Last() {
    if (options_.empty()) throw std::logic_error(name_ + ": a modifier before any option");
    return options_.back();
  }
  OptionTable& Lower(double v, nlohmann::json j, bool open) {
    Last().lo = v;
    Last().lo_json = std::move(j);
    Last().lo_open = open;
    return *this;
  }
  OptionTable& Upper(double v, nlohmann::json j, bool open) {
    Last().hi = v;
    Last().hi_json = std::move(j);
    Last().hi_open = open;
    return *this;
  }

  static std::string Bound(double v, bool integer) {
    return integer ? std::to_string(static_cast<long long>(v)) : NumberText(v);
  }
  static std::string RangeText(const Option& o, bool integer) {
    const bool has_lo = std::isfinite(o.lo), has_hi = std::isfinite(o.hi);
    if (has_lo && has_hi) {
      return std::string(" in ") + (o.lo_open ? "(" : "[") + Bound(o.lo, integer) + ", " +
             Bound(o.hi, integer) + (o.hi_open ? ")" : "]");
    }
    if (has_lo) return std::string(o.lo_open ? " > " : " >= ") + Bound(o.lo, integer);
    if (has_hi) return std::string(o.hi_open ? " < " : " <= ") + Bound(o.hi, integer);
    return "";
  }
  static std::string CountText(const Option& o) {
    const std::string lo = std::to_string(o.min_items), hi = std::to_string(o.max_items);
    if (o.min_items >= 0 && o.min_items == o.max_items) return lo + " ";
    if (o.min_items >= 0 && o.max_items >= 0) return lo + " to " + hi + " ";
    if (o.max_items >= 0) return "at most " + hi + " ";
    if (o.min_items >= 0) return "at least " + lo + " ";
    return "";
  }
  static void WriteBounds(const Option& o, nlohmann::json& s) {
    if (!o.zero_means.empty() && o.lo > 0) {
      s["minimum"] = 0;  // OrZero: 0 or the range
    } else if (!o.lo_json.is_null()) {
      s[o.lo_open ? "exclusiveMinimum" : "minimum"] = o.lo_json;
    }
    if (!o.hi_json.is_null()) s[o.hi_open ? "exclusiveMaximum" : "maximum"] = o.hi_json;
  }
  static nlohmann::json OptionSchema(const Option& o) {
    nlohmann::json s;
    switch (o.type) {
      case OptionType::kInteger: s["type"] = "integer"; WriteBounds(o, s); break;
      case OptionType::kNumber: s["type"] = "number"; WriteBounds(o, s); break;
      case OptionType::kBoolean: s["type"] = "boolean"; break;
      case OptionType::kString: s["type"] = "string"; break;
      case OptionType::kEnum: s["type"] = "string"; s["enum"] = o.choices; break;
      case OptionType::kNumbers: {
        s["type"] = "array";
        nlohmann::json items = {{"type", "number"}};
        WriteBounds(o, items);
        s["items"] = std::move(items);
        break;
      }
      case OptionType::kStrings:
        s["type"] = "array";
        s["items"] = {{"type", "string"}};
        break;
      case OptionType::kObject:
        s = o.nested ? o.nested->SchemaJson() : nlohmann::json{{"type", "object"}};
        break;
      case OptionType::kList:
        s["type"] = "array";
        s["items"] = o.nested->SchemaJson();
        break;
      case OptionType::kComponent: s["x-component"] = o.kind; break;
      case OptionType::kCustom: s = nlohmann::json::object(); break;
    }
    if (o.min_items >= 0) s["minItems"] = o.min_items;
    if (o.max_items >= 0) s["maxItems"] = o.max_items;
    // Every numeric option states its unit; counts and ratios are "1" (SI's dimensionless).
    const bool numeric = o.type == OptionType::kInteger || o.type == OptionType::kNumber ||
                         o.type == OptionType::kNumbers;
    if (!o.unit.empty() || numeric) s["unit"] = o.unit.empty() ? "1" : o.unit;
    if (o.has_default()) s["default"] = o.fallback;
    if (!o.description.empty()) s["description"] = o.description;
    for (auto it = o.schema_extra.begin(); it != o.schema_extra.end(); ++it) {
      if (it.value().is_null()) {
        s.erase(it.key());
      } else {
        s[it.key()] = it.value();
      }
    }
    return s;
  }

  std::string name_;
  std::string description_;
  bool closed_ = false;
  MessageStyle style_;
  nlohmann::json keywords_ = nlohmann::json::object();
  std::vector<Option> options_;
  mutable std::shared_ptr<std::string> schema_text_;
};

/// The table `Declare` returns, built on first use and kept while the plug-in is loaded: the
/// plug-in's objects and the descriptor's schema text point into it. A plug-in declares its
/// options in a function `OptionTable Options()` and uses TableOf<Options>() wherever it
/// needs the table.
template <OptionTable (*Declare)()>
const OptionTable& TableOf() {
  static const OptionTable table = Declare();
  return table;
}

/// One component entry (or nested object) read against its table: construction checks that it
/// is an object without unknown keys; each accessor checks one value when it is read and
/// returns the declared default when the key is absent. Every failure throws sdk::Error naming
/// the plug-in, the JSON pointer, the value and what is allowed.
class Entry {
 public:
  /// @throws sdk::Error when `entry` is not an object or holds an undeclared key (the key
  /// "plugin", the host's selector, is always allowed).
  Entry(const OptionTable& table, nlohmann::json entry)
      : Entry(table, std::move(entry), "", table) {}

 private:
  // A nested entry: `pointer` prefixes its keys ("filter/"); messages are `root`'s.
  Entry(const OptionTable& table, nlohmann::json entry, std::string pointer,
        const OptionTable& root)
      : table_(&table), root_(&root), entry_(std::move(entry)), pointer_(std::move(pointer)) {
    const MessageStyle& st = root.style();
    const std::string& name = root.plugin_name();
    if (!entry_.is_object()) {
      if (!pointer_.empty()) {
        root.Fail(pointer_.substr(0, pointer_.size() - 1), entry_, "an object");
      }
      throw Error(name + ": the component entry is " + entry_.dump() +
                  "; expected a JSON object" + st.end);
    }
    for (auto it = entry_.begin(); it != entry_.end(); ++it) {
      if (it.key() == "plugin" || table.Find(it.key()) != nullptr) continue;
      std::vector<std::string> names;
      for (const Option& o : table.options()) names.push_back(o.name);
      std::sort(names.begin(), names.end());
      std::string list;
      for (const std::string& k : names) list += (list.empty() ? "" : ", ") + k;
      const std::string closest = ClosestName(it.key(), names);
      const std::string hint = closest.empty() ? "" : " (did you mean \"" + closest + "\"?)";
      if (st.unknown_key_first) {
        throw Error(name + ": unknown key /" + pointer_ + it.key() + hint +
                    "; known keys: " + list + st.end);
      }
      throw Error(name + ": /" + pointer_ + it.key() + " is not a known key" + hint +
                  "; known: " + (list.empty() ? "none" : list) + st.end);
    }
  }


 public:
  const OptionTable& table() const { return *table_; }
  /// The entry as given (with "plugin" when it was there).
  const nlohmann::json& json() const { return entry_; }
  /// True when the entry holds `key`.
  bool Has(const std::string& key) const { return entry_.contains(key); }
  /// The raw value of `key`. @pre Has(key).
  const nlohmann::json& Raw(const std::string& key) const { return entry_.at(key); }

  int Integer(const std::string& key) const {
    const Option& o = Declared(key, OptionType::kInteger);
    const nlohmann::json& v = ValueOrDefault(o);
    const bool ok = v.is_number_integer() && v.get<long long>() >= std::numeric_limits<int>::min() &&
                    v.get<long long>() <= std::numeric_limits<int>::max() &&
                    o.InRange(static_cast<double>(v.get<long long>()));
    if (!ok) Fail(key, v, root_->Expected(o));
    return v.get<int>();
  }
  double Number(const std::string& key) const {
    const Option& o = Declared(key, OptionType::kNumber);
    const nlohmann::json& v = ValueOrDefault(o);
    if (!v.is_number() || !o.InRange(v.get<double>())) Fail(key, v, root_->Expected(o));
    return v.get<double>();
  }
  /// The number when the entry holds `key`, else nullopt (options without a default).
  std::optional<double> OptionalNumber(const std::string& key) const {
    if (!Has(key)) return std::nullopt;
    return Number(key);
  }
  bool Boolean(const std::string& key) const {
    const Option& o = Declared(key, OptionType::kBoolean);
    const nlohmann::json& v = ValueOrDefault(o);
    if (!v.is_boolean()) Fail(key, v, root_->Expected(o));
    return v.get<bool>();
  }
  /// A kString or kEnum option.
  std::string String(const std::string& key) const {
    const Option& o = table_->At(key);
    if (o.type == OptionType::kEnum) return o.choices[Choice(key)];
    Declared(key, OptionType::kString);
    const nlohmann::json& v = ValueOrDefault(o);
    if (!v.is_string()) Fail(key, v, root_->Expected(o));
    return v.get<std::string>();
  }
  /// The index of a kEnum option's value in its choices.
  size_t Choice(const std::string& key) const {
    const Option& o = Declared(key, OptionType::kEnum);
    const nlohmann::json& v = ValueOrDefault(o);
    if (v.is_string()) {
      for (size_t i = 0; i < o.choices.size(); ++i) {
        if (v.get<std::string>() == o.choices[i]) return i;
      }
    }
    Fail(key, v, root_->Expected(o));
  }
  /// A kNumbers option: the length, then every item ("/key/2 = ...; expected ...").
  std::vector<double> Numbers(const std::string& key) const {
    const Option& o = Declared(key, OptionType::kNumbers);
    const nlohmann::json& v = ValueOrDefault(o);
    const bool length_ok = v.is_array() &&
                           (o.min_items < 0 || v.size() >= static_cast<size_t>(o.min_items)) &&
                           (o.max_items < 0 || v.size() <= static_cast<size_t>(o.max_items));
    if (!length_ok) Fail(key, v, root_->Expected(o));
    std::vector<double> out;
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number() || !o.InRange(v[i].get<double>())) {
        Fail(key + "/" + std::to_string(i), v[i], root_->ItemExpected(o));
      }
      out.push_back(v[i].get<double>());
    }
    return out;
  }
  /// A kStrings option.
  std::vector<std::string> Strings(const std::string& key) const {
    const Option& o = Declared(key, OptionType::kStrings);
    const nlohmann::json& v = ValueOrDefault(o);
    bool ok = v.is_array() && (o.min_items < 0 || v.size() >= static_cast<size_t>(o.min_items)) &&
              (o.max_items < 0 || v.size() <= static_cast<size_t>(o.max_items));
    for (size_t i = 0; ok && i < v.size(); ++i) ok = v[i].is_string();
    if (!ok) Fail(key, v, root_->Expected(o));
    return v.get<std::vector<std::string>>();
  }
  /// A free kObject option: the object (or its default).
  nlohmann::json Object(const std::string& key) const {
    const Option& o = Declared(key, OptionType::kObject);
    const nlohmann::json& v = ValueOrDefault(o);
    if (!v.is_object()) Fail(key, v, root_->Expected(o));
    return v;
  }
  /// A kObject option with a nested table, as an Entry (the default when absent).
  Entry Nested(const std::string& key) const {
    const Option& o = Declared(key, OptionType::kObject);
    return Entry(*o.nested, ValueOrDefault(o), pointer_ + key + "/", *root_);
  }
  /// A kList option: one Entry per item ("/key/3/...").
  std::vector<Entry> List(const std::string& key) const {
    const Option& o = Declared(key, OptionType::kList);
    const nlohmann::json& v = ValueOrDefault(o);
    const bool length_ok = v.is_array() &&
                           (o.min_items < 0 || v.size() >= static_cast<size_t>(o.min_items)) &&
                           (o.max_items < 0 || v.size() <= static_cast<size_t>(o.max_items));
    if (!length_ok) Fail(key, v, root_->Expected(o));
    std::vector<Entry> out;
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_object()) {
        Fail(key + "/" + std::to_string(i), v[i],
             o.item_expected.empty() ? "an object" : o.item_expected);
      }
      out.push_back(Entry(*o.nested, v[i], pointer_ + key + "/" + std::to_string(i) + "/", *root_));
    }
    return out;
  }
  /// A kComponent option: an entry {"plugin": "<kind>/...", ...} (or its default).
  nlohmann::json Component(const std::string& key) const {
    const Option& o = Declared(key, OptionType::kComponent);
    const nlohmann::json& v = ValueOrDefault(o);
    const bool ok = v.is_object() && v.contains("plugin") && v["plugin"].is_string() &&
                    v["plugin"].get<std::string>().rfind(o.kind + "/", 0) == 0;
    if (!ok) Fail(key, v, root_->Expected(o));
    return v;
  }

  /// "<plugin>: /<pointer><key> = <value>; expected <allowed>" (for cross-checks that the
  /// table cannot state, e.g. "a number in (0, frame_rate_hz = 30]").
  [[noreturn]] void Fail(const std::string& key, const nlohmann::json& value,
                         const std::string& allowed) const {
    root_->Fail(pointer_ + key, value, allowed);
  }
  /// Fail() with the key's own value.
  [[noreturn]] void Fail(const std::string& key, const std::string& allowed) const {
    Fail(key, Has(key) ? Raw(key) : table_->At(key).fallback, allowed);
  }

 private:
  const Option& Declared(const std::string& key, OptionType type) const {
    const Option& o = table_->At(key);
    if (o.type != type) {
      throw std::logic_error(root_->plugin_name() + ": option " + key + " read as another type");
    }
    return o;
  }
  const nlohmann::json& ValueOrDefault(const Option& o) const {
    const auto it = entry_.find(o.name);
    if (it != entry_.end()) return *it;
    if (!o.has_default()) {
      throw Error(root_->plugin_name() + ": /" + pointer_ + o.name + " is missing; expected " +
                  root_->Expected(o) + root_->style().end);
    }
    return o.fallback;
  }

  const OptionTable* table_;
  const OptionTable* root_;
  nlohmann::json entry_;
  std::string pointer_;
};

}  // namespace clothmpc::sdk

#endif  // CLOTHMPC_SDK_OPTIONS_H_
