#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "clothmpc/common/error.h"
#include "clothmpc/config/config.h"
#include "clothmpc/config/schema.h"

namespace clothmpc::config {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

class ConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("clothmpc_config_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "sub");
  }
  fs::path Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  std::string Expect1(Document& doc, const json& schema) {
    Validator v(resolver_);
    const std::vector<Issue> issues = v.Validate(doc, schema);
    EXPECT_EQ(issues.size(), 1u);
    return issues.empty() ? "" : issues[0].message;
  }
  fs::path dir_;
  json solver_schema_ = json::parse(R"({"type":"object","properties":{
      "tol":{"type":"number","exclusiveMinimum":0,"default":1e-8}}})");
  json model_schema_ = json::parse(R"({"type":"object","properties":{
      "n_rows":{"type":"integer","minimum":2,"default":4}}})");
  json effect_schema_ = json::parse(R"({"type":"object","properties":{
      "delay_s":{"type":"number","minimum":0,"unit":"s","default":0.0}}})");
  ComponentResolver resolver_ = [this](const std::string& kind, const std::string& name,
                                       std::string* allowed) -> const json* {
    if (kind == "solver" && name == "solver/ipopt") return &solver_schema_;
    if (kind == "model" && name == "model/a") return &model_schema_;
    if (kind == "effect" && name == "effect/delay") return &effect_schema_;
    *allowed = "known " + kind + "s: " + (kind == "effect" ? "effect/delay" : "solver/ipopt");
    return nullptr;
  };
  json schema_ = json::parse(R"({"type":"object","properties":{
      "seed":{"type":"integer","minimum":0,"default":0},
      "clock":{"enum":["deterministic","wall"],"default":"deterministic"},
      "solver":{"x-component":"solver"},
      "controller":{"type":"object","default":{},"properties":{
         "ts_s":{"type":"number","exclusiveMinimum":0,"maximum":1,"unit":"s","default":0.02},
         "horizon_steps":{"type":"integer","minimum":1,"default":25},
         "q":{"type":"array","items":{"type":"number"},"minItems":3,"maxItems":3}}},
      "reference":{"type":"object","properties":{"file":{"type":"string","x-file":true}}}
    },"required":["solver"]})");
};

TEST_F(ConfigTest, ExtendsMergesRecursivelyAndRemembersOrigins) {
  Write("base.json", R"({"seed": 1, "controller": {"ts_s": 0.01, "horizon_steps": 10}})");
  const fs::path child = Write("sub/child.json",
                               R"({"extends": "../base.json", "controller": {"ts_s": 0.02}})");
  Document doc = Load(child);
  EXPECT_EQ(doc.value["seed"], 1);
  EXPECT_EQ(doc.value["controller"]["ts_s"], 0.02);
  EXPECT_EQ(doc.value["controller"]["horizon_steps"], 10);
  EXPECT_FALSE(doc.value.contains("extends"));
  EXPECT_EQ(doc.OriginOf("/controller/horizon_steps"), (dir_ / "base.json").string());
  EXPECT_EQ(doc.OriginOf("/controller/ts_s"), child.string());
}

TEST_F(ConfigTest, SwitchingAPluginReplacesTheEntryInsteadOfMerging) {
  Write("base.json", R"({"solver": {"plugin": "solver/ipopt", "tol": 1e-8}, "com": {"plugin": "model/a", "k": 1}})");
  Document doc = Load(Write("child.json", R"({"extends": "base.json", "solver": {"plugin": "solver/nlopt"},
                                               "com": {"plugin": "model/a", "n": 2}})"));
  EXPECT_EQ(doc.value["solver"], json::parse(R"({"plugin": "solver/nlopt"})"));
  EXPECT_EQ(doc.value["com"], json::parse(R"({"plugin": "model/a", "k": 1, "n": 2})"));
  ApplySet(doc, "/com/plugin=model/b");
  EXPECT_EQ(doc.value["com"], json::parse(R"({"plugin": "model/b"})"));
  ApplySet(doc, "/com/plugin=model/b");  // same plug-in: nothing else changes
  ApplySet(doc, "/com/n=3");
  ApplySet(doc, "/com/plugin=model/b");
  EXPECT_EQ(doc.value["com"]["n"], 3);
}

TEST_F(ConfigTest, ModelEntriesCarryEffectsEachCheckedAgainstItsPlugin) {
  json schema = schema_;
  schema["properties"]["som"] = {{"x-component", "model"}};
  Document doc = Load(Write("c.json", R"({"solver": {"plugin": "solver/ipopt"},
      "som": {"plugin": "model/a", "effects": [{"plugin": "effect/delay"}, {"plugin": "effect/delay", "delay_s": 0.1}]}})"));
  Validator v(resolver_);
  EXPECT_TRUE(v.Validate(doc, schema).empty());
  EXPECT_EQ(doc.value["som"]["n_rows"], 4);                    // the model's defaults
  EXPECT_EQ(doc.value["som"]["effects"][0]["delay_s"], 0.0);   // and each effect's
  EXPECT_EQ(doc.value["som"]["effects"][1]["delay_s"], 0.1);
  Document bad = Load(Write("bad.json", R"({"solver": {"plugin": "solver/ipopt"},
      "som": {"plugin": "model/a", "effects": [{"plugin": "effect/delay"}, {"plugin": "effect/delay", "delay_s": -0.1}]}})"));
  EXPECT_EQ(Expect1(bad, schema), (dir_ / "bad.json").string() +
                                      ": /som/effects/1/delay_s = -0.1; expected a number >= 0 [s]");
  Document unknown = Load(Write("unknown.json", R"({"solver": {"plugin": "solver/ipopt"},
      "som": {"plugin": "model/a", "effects": [{"plugin": "effect/nope"}]}})"));
  EXPECT_THAT(Expect1(unknown, schema), HasSubstr("/som/effects/0/plugin = \"effect/nope\" is not a known "
                                                  "plug-in; known effects: effect/delay."));
  // Only model entries take effects.
  Document solver = Load(Write("solver.json", R"({"solver": {"plugin": "solver/ipopt", "effects": []}})"));
  EXPECT_THAT(Expect1(solver, schema), HasSubstr("/solver/effects = []; unknown key"));
}

TEST_F(ConfigTest, CyclicExtendsIsPinned) {
  const fs::path a = Write("a.json", R"({"extends": "b.json"})");
  Write("b.json", R"({"extends": "a.json"})");
  try {
    Load(a);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("b.json: /extends = \"a.json\"; cyclic extends chain: "));
  }
}

TEST_F(ConfigTest, FileErrorsNameTheFile) {
  EXPECT_THROW(Load(dir_ / "missing.json"), InputError);
  try {
    Load(dir_ / "sub");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a directory"));
  }
  const fs::path bad = Write("bad.json", "{\n  \"seed\": 1,\n  oops\n}");
  try {
    Load(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(bad.string() + ":3:3: invalid JSON"));
  }
  const fs::path empty = Write("empty.json", "  \n");
  try {
    Load(empty);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), empty.string() + ": empty file; expected a JSON object");
  }
  Write("arr.json", "[1, 2]");
  EXPECT_THROW(Load(dir_ / "arr.json"), InputError);
  Write("utf.json", std::string("{\"a\": \"\xff\xfe\"}"));
  EXPECT_THROW(Load(dir_ / "utf.json"), InputError);
}

TEST_F(ConfigTest, DefaultsAreFilledIncludingNestedAndPluginSchemas) {
  Document doc = Load(Write("c.json", R"({"solver": {"plugin": "solver/ipopt"}})"));
  Validator v(resolver_);
  EXPECT_TRUE(v.Validate(doc, schema_).empty());
  EXPECT_EQ(doc.value["clock"], "deterministic");
  EXPECT_EQ(doc.value["controller"]["horizon_steps"], 25);
  EXPECT_EQ(doc.value["solver"]["tol"], 1e-8);
  EXPECT_EQ(doc.value["solver"].begin().key(), "plugin");
}

TEST_F(ConfigTest, EachBadValueClassHasItsPinnedMessage) {
  const fs::path p = Write("x.json", R"({"solver": {"plugin": "solver/ipopt"},
      "controller": {"horizon_steps": 0}})");
  Document doc = Load(p);
  EXPECT_EQ(Expect1(doc, schema_),
            p.string() + ": /controller/horizon_steps = 0; expected an integer >= 1");

  doc = Load(p);
  doc.value["controller"] = {{"ts_s", 20}};
  EXPECT_EQ(Expect1(doc, schema_),
            p.string() + ": /controller/ts_s = 20; expected a number in (0, 1] [s]");

  doc = Load(p);
  doc.value["controller"] = {{"horizon", 20}};
  EXPECT_THAT(Expect1(doc, schema_),
              HasSubstr(p.string() + ": /controller/horizon = 20; unknown key (did you mean "
                                     "\"horizon_steps\"?); allowed keys: "));

  doc = Load(p);
  doc.value["controller"] = json::object();
  doc.value["clock"] = "fast";
  EXPECT_EQ(Expect1(doc, schema_),
            p.string() + ": /clock = \"fast\"; expected one of \"deterministic\", \"wall\"");

  doc = Load(p);
  doc.value["controller"] = {{"q", {1, 2}}};
  EXPECT_EQ(Expect1(doc, schema_),
            p.string() + ": /controller/q = [1,2]; expected an array of 3 numbers");

  doc = Load(p);
  doc.value["controller"] = {{"horizon_steps", "25"}};
  EXPECT_EQ(Expect1(doc, schema_),
            p.string() + ": /controller/horizon_steps = \"25\"; expected an integer >= 1");
}

TEST_F(ConfigTest, UnknownPluginListsTheKnownOnes) {
  const fs::path p = Write("u.json", R"({"solver": {"plugin": "solver/ipopot"}})");
  Document doc = Load(p);
  EXPECT_EQ(Expect1(doc, schema_),
            p.string() + ": /solver/plugin = \"solver/ipopot\" is not a known plug-in; known "
                         "solvers: solver/ipopt.");
}

TEST_F(ConfigTest, MissingRequiredAndMissingFile) {
  const fs::path p = Write("m.json", R"({"reference": {"file": "nope.json"}})");
  Document doc = Load(p);
  Validator v(resolver_);
  const std::vector<Issue> issues = v.Validate(doc, schema_);
  ASSERT_EQ(issues.size(), 2u);
  EXPECT_EQ(issues[0].message, p.string() + ": /reference/file = \"nope.json\"; no such file "
                                            "(resolved to " + (dir_ / "nope.json").string() + ")");
  EXPECT_EQ(issues[1].message, p.string() + ": /solver is missing; required: a component entry "
                                            "{\"plugin\": \"solver/<name>\", ...}");
}

TEST_F(ConfigTest, FilePathsResolveAgainstTheFileThatSetThem) {
  Write("sub/traj.json", "{}");
  Write("sub/base.json", R"({"reference": {"file": "traj.json"}, "solver": {"plugin": "solver/ipopt"}})");
  Document doc = Load(Write("top.json", R"({"extends": "sub/base.json"})"));
  Validator v(resolver_);
  EXPECT_TRUE(v.Validate(doc, schema_).empty());
  EXPECT_EQ(doc.value["reference"]["file"], (dir_ / "sub/traj.json").string());
}

TEST_F(ConfigTest, SetOverridesAndIsNamedInErrors) {
  Document doc = Load(Write("s.json", R"({"solver": {"plugin": "solver/ipopt"}})"));
  ApplySet(doc, "/controller/horizon_steps=-3");
  ApplySet(doc, "/solver/plugin=solver/ipopt");
  EXPECT_EQ(doc.value["solver"]["plugin"], "solver/ipopt");
  EXPECT_EQ(Expect1(doc, schema_), "--set: /controller/horizon_steps = -3; expected an integer >= 1");
  EXPECT_THROW(ApplySet(doc, "controller=1"), InputError);
  EXPECT_THROW(ApplySet(doc, "/=1"), InputError);
}

}  // namespace
}  // namespace clothmpc::config
