// Fuzz target: the config loader (core/config: /extends chains, --set) and the validator
// against the host's experiment schema, with every plug-in entry validated against a stub
// schema. Input: an optional first line "/pointer=value" (a --set), then the config text.
// The config may extend "fuzz.json" (itself: a cycle) or "base.json" (a fixed valid base).
#include <cstddef>
#include <cstdint>

#include "clothmpc/config/config.h"
#include "clothmpc/config/schema.h"
#include "clothmpc/runner/experiment.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace clothmpc;
  std::string_view bytes(reinterpret_cast<const char*>(data), size);
  std::string set;
  if (!bytes.empty() && bytes[0] == '/') {
    const size_t nl = bytes.find('\n');
    set = std::string(bytes.substr(0, nl));
    bytes.remove_prefix(nl == std::string_view::npos ? bytes.size() : nl + 1);
  }
  static const auto base = fuzz::WriteInput("base.json", R"({"reference": {"trajectory": 6}, "solver": {"plugin": "solver/sqp"}})");
  const auto file = fuzz::WriteInput("fuzz.json", bytes);
  return fuzz::Expect([&] {
    config::Document doc = config::Load(file);
    if (!set.empty()) config::ApplySet(doc, set);
    static const nlohmann::json stub = nlohmann::json::parse(
        R"({"type": "object", "additionalProperties": false, "properties": {
          "n_rows": {"type": "integer", "minimum": 2, "maximum": 50, "default": 4},
          "x": {"type": "number", "default": 1.0}}})");
    config::Validator validator([](const std::string& kind, const std::string& name, std::string* allowed) -> const nlohmann::json* {
      if (name.rfind(kind + "/", 0) == 0 && name.size() > kind.size() + 1) return &stub;
      *allowed = "known " + kind + "s: " + kind + "/x";
      return nullptr;
    });
    const auto issues = validator.Validate(doc, runner::ExperimentSchema());
    for (const config::Issue& i : issues) {
      if (i.message.find('\n') != std::string::npos) std::abort();  // one line per issue
    }
  });
}
