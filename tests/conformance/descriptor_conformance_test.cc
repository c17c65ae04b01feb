// Every plug-in found, whatever its kind: the descriptor the host reads before anything else and
// the schema from which the host validates the plug-in's entry and documents it
// (docs/config.md is generated from it).
#include <cstdlib>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "conformance.h"

namespace clothmpc::conformance {
namespace {

using nlohmann::json;

TEST(Discovery, EveryLibraryOnThePathLoads) {
  for (const std::string& failure : LoadFailures()) ADD_FAILURE() << failure;
  EXPECT_FALSE(Discovered().empty()) << "no libclothmpc_*.so on the conformance path "
                                        "($CLOTHMPC_CONFORMANCE_PLUGINS)";
}

// The default run (the shipped plug-ins) has every kind, so that a discovery that finds nothing
// of a kind fails instead of running no test of it; a third party's run checks what they gave.
TEST(Discovery, FindsEveryKindAmongTheShippedPlugins) {
  if (const char* given = std::getenv("CLOTHMPC_CONFORMANCE_PLUGINS"); given && *given) return;
  for (int kind = CLOTHMPC_KIND_MODEL; kind <= CLOTHMPC_KIND_EFFECT; ++kind) {
    EXPECT_FALSE(OfKind(kind).empty()) << "no " << KindName(kind) << " plug-in found";
  }
}

class Descriptor : public ::testing::TestWithParam<Plugin> {};

TEST_P(Descriptor, IsOfThisAbiAndNamedByItsKind) {
  const clothmpc_plugin_descriptor& d = *GetParam().descriptor;
  EXPECT_GE(d.struct_size, sizeof(clothmpc_plugin_descriptor));
  EXPECT_EQ(d.abi_major, CLOTHMPC_ABI_MAJOR) << "a plug-in of another ABI major never loads";
  EXPECT_LE(d.abi_minor, CLOTHMPC_ABI_MINOR) << "built against a newer SDK than this host";
  ASSERT_STRNE(KindName(d.kind), "unknown") << "kind " << d.kind;
  EXPECT_EQ(std::string(d.name).rfind(std::string(KindName(d.kind)) + "/", 0), 0u)
      << d.name << " is not named <kind>/<name>";
  EXPECT_TRUE(std::regex_match(std::string(d.name), std::regex("[a-z]+/[a-z0-9_]+"))) << d.name;
  ASSERT_NE(d.version, nullptr);
  EXPECT_TRUE(std::regex_match(std::string(d.version), std::regex(R"(\d+\.\d+\.\d+)")))
      << "version \"" << d.version << "\" is not MAJOR.MINOR.PATCH";
  ASSERT_NE(d.summary, nullptr);
  EXPECT_FALSE(std::string(d.summary).empty());
  EXPECT_EQ(std::string(d.summary).find('\n'), std::string::npos) << "the summary is one line";
  ASSERT_NE(d.vtable, nullptr);
  const auto* header = static_cast<const clothmpc_vtable_header*>(d.vtable);
  EXPECT_NE(header->create, nullptr);
  EXPECT_NE(header->destroy, nullptr);
}

// True when the option holds numbers: a number, an integer, either among several types, or an
// array of them.
bool IsNumeric(const json& property) {
  const json type = property.value("type", json());
  auto numeric = [](const json& t) { return t == "number" || t == "integer"; };
  if (numeric(type)) return true;
  if (type.is_array()) {
    for (const json& t : type) {
      if (numeric(t)) return true;
    }
  }
  return type == "array" && property.contains("items") && numeric(property["items"].value("type", json()));
}

// Every option of `schema` (an object's), nested objects and list items included: snake_case,
// described, and with a unit when it holds numbers ("1" for counts and ratios).
void ExpectOptionsDescribed(const json& schema, const std::string& pointer) {
  if (!schema.contains("properties")) return;
  for (const auto& [key, property] : schema["properties"].items()) {
    SCOPED_TRACE(pointer + "/" + key);
    EXPECT_TRUE(std::regex_match(key, std::regex("[a-z][a-z0-9_]*"))) << "keys are snake_case";
    ASSERT_TRUE(property.is_object());
    EXPECT_FALSE(property.value("description", std::string()).empty()) << "no description";
    if (IsNumeric(property)) {
      EXPECT_TRUE(property.contains("unit")) << "a numeric option without a unit";
    }
    ExpectOptionsDescribed(property, pointer + "/" + key);
    if (property.value("type", json()) == "array" && property.contains("items") && property["items"].is_object()) {
      ExpectOptionsDescribed(property["items"], pointer + "/" + key + "/*");
    }
  }
}

// The schema the host validates the entry with and documents (docs/config.md): an object whose
// every option, nested ones included, has a snake_case name, a description and, when it holds
// numbers, a unit. (A schema that refuses unknown keys is not yet required: each plug-in
// refuses them when it reads its entry, with "did you mean".)
TEST_P(Descriptor, SchemaDescribesEveryOption) {
  const clothmpc_plugin_descriptor& d = *GetParam().descriptor;
  ASSERT_NE(d.params_schema_json, nullptr);
  json schema;
  ASSERT_NO_THROW(schema = json::parse(d.params_schema_json)) << "the schema is not JSON";
  ASSERT_TRUE(schema.is_object());
  EXPECT_EQ(schema.value("type", ""), "object");
  ASSERT_TRUE(schema.contains("properties"));
  ExpectOptionsDescribed(schema, "");
}

INSTANTIATE_TEST_SUITE_P(Every, Descriptor, ::testing::ValuesIn(Discovered()),
                         [](const auto& info) { return TestName(info.param); });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(Descriptor);

}  // namespace
}  // namespace clothmpc::conformance
