// The option table of the SDK: the schema it generates, the values it reads and every message
// it gives for a bad entry (plug-ins pin these texts in their own tests).
#include "clothmpc/sdk/options.h"

#include <functional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace clothmpc::sdk {
namespace {

using nlohmann::json;

OptionTable Filter() {
  return OptionTable("item").Number("alpha", 0.5, "", "weight").Above(0).Max(1);
}

OptionTable Table() {
  return OptionTable("model/test", "a test model")
      .Closed()
      .Integer("n_rows", 4, "nodes per column").Min(2)
      .Integer("substeps", 20, "internal steps").Range(1, 1000)
      .Number("mass_kg", 0.1, "kg", "node mass").Above(0)
      .Number("offset_m", kNoDefault, "m", "optional offset").Min(0.0)
      .Boolean("local_frame", true, "step in the local frame")
      .String("lut_file", "", "a file")
      .Enum("mode", "fast", {"fast", "exact"}, "how")
      .Numbers("k", json::array({-1.0, -1.0, -1.0}), "N/m", "stiffness").Items(3, 3).Max(0)
      .Object("options", json::object(), "free options")
      .Object("filter", Filter(), json::object(), "nested filter")
      .List("filters", Filter(), json::array(), "filters")
      .Component("model", "model", json{{"plugin", "model/linear_com"}}, "backup model");
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(OptionTable, GeneratesTheSchema) {
  const json s = Table().SchemaJson();
  EXPECT_EQ(s["type"], "object");
  EXPECT_EQ(s["description"], "a test model");
  EXPECT_EQ(s["additionalProperties"], false);
  const json& p = s["properties"];
  // A count states its unit too: "1", SI's dimensionless.
  EXPECT_EQ(p["n_rows"], json::parse(R"({"type": "integer", "minimum": 2, "default": 4, "unit": "1",
                                          "description": "nodes per column"})"));
  EXPECT_EQ(p["n_rows"]["minimum"].dump(), "2");  // an int bound stays an integer
  EXPECT_EQ(p["substeps"]["maximum"], 1000);
  EXPECT_EQ(p["mass_kg"], json::parse(R"({"type": "number", "exclusiveMinimum": 0,
      "default": 0.1, "unit": "kg", "description": "node mass"})"));
  EXPECT_FALSE(p["offset_m"].contains("default"));
  EXPECT_EQ(p["offset_m"]["minimum"].dump(), "0.0");  // a double bound stays a float
  EXPECT_EQ(p["mode"]["enum"], json::array({"fast", "exact"}));
  EXPECT_EQ(p["k"]["items"], json::parse(R"({"type": "number", "maximum": 0})"));
  EXPECT_EQ(p["k"]["minItems"], 3);
  EXPECT_EQ(p["k"]["unit"], "N/m");
  EXPECT_EQ(p["options"]["type"], "object");
  EXPECT_EQ(p["filter"]["properties"]["alpha"]["exclusiveMinimum"], 0);
  EXPECT_EQ(p["filters"]["items"]["properties"]["alpha"]["maximum"], 1);
  EXPECT_EQ(p["model"]["default"]["plugin"], "model/linear_com");
  EXPECT_EQ(p["model"]["x-component"], "model");
  EXPECT_EQ(json::parse(Table().schema_text()), s);
}

TEST(OptionTable, ExtraSchemaKeywordsAreMerged) {
  const json s = OptionTable("x").String("file", "", "a file").Schema({{"x-file", true}})
                     .SchemaJson();
  EXPECT_EQ(s["properties"]["file"]["x-file"], true);
  EXPECT_FALSE(s.contains("additionalProperties"));
}

TEST(Entry, ReadsValuesAndDefaults) {
  const OptionTable t = Table();
  const Entry e(t, {{"plugin", "model/test"}, {"n_rows", 7}, {"mode", "exact"},
                    {"k", {-1, -2, 0}}, {"filters", {{{"alpha", 0.25}}, json::object()}}});
  EXPECT_EQ(e.Integer("n_rows"), 7);
  EXPECT_EQ(e.Integer("substeps"), 20);
  EXPECT_DOUBLE_EQ(e.Number("mass_kg"), 0.1);
  EXPECT_FALSE(e.OptionalNumber("offset_m").has_value());
  EXPECT_TRUE(e.Boolean("local_frame"));
  EXPECT_EQ(e.String("lut_file"), "");
  EXPECT_EQ(e.String("mode"), "exact");
  EXPECT_EQ(e.Choice("mode"), 1u);
  EXPECT_EQ(e.Numbers("k"), (std::vector<double>{-1, -2, 0}));
  EXPECT_EQ(e.Object("options"), json::object());
  EXPECT_DOUBLE_EQ(e.Nested("filter").Number("alpha"), 0.5);
  const std::vector<Entry> filters = e.List("filters");
  ASSERT_EQ(filters.size(), 2u);
  EXPECT_DOUBLE_EQ(filters[0].Number("alpha"), 0.25);
  EXPECT_DOUBLE_EQ(filters[1].Number("alpha"), 0.5);
  EXPECT_EQ(e.Component("model")["plugin"], "model/linear_com");
}

TEST(Entry, EveryMessageNamesThePointerTheValueAndWhatIsAllowed) {
  const OptionTable t = Table();
  const auto read = [&](const json& entry, const std::function<void(const Entry&)>& f) {
    return ErrorOf([&] { f(Entry(t, entry)); });
  };
  EXPECT_EQ(ErrorOf([&] { Entry(t, json::array()); }),
            "model/test: the component entry is []; expected a JSON object");
  EXPECT_EQ(ErrorOf([&] { Entry(t, {{"n_row", 4}}); }),
            "model/test: /n_row is not a known key (did you mean \"n_rows\"?); known: filter, filters, k, local_frame, "
            "lut_file, mass_kg, mode, model, n_rows, offset_m, options, substeps");
  // A key that is no plausible typo of any gets no suggestion.
  EXPECT_EQ(ErrorOf([&] { Entry(t, {{"zzzzzz", 4}}); }).find("did you mean"), std::string::npos);
  // Each case: the entry, what is read from it, the message.
  struct Case {
    json entry;
    std::function<void(const Entry&)> read;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{{"n_rows", 1}}, [](const Entry& e) { e.Integer("n_rows"); },
       "model/test: /n_rows = 1; expected an integer >= 2"},
      {{{"n_rows", 2.5}}, [](const Entry& e) { e.Integer("n_rows"); },
       "model/test: /n_rows = 2.5; expected an integer >= 2"},
      {{{"n_rows", 3000000000LL}}, [](const Entry& e) { e.Integer("n_rows"); },
       "model/test: /n_rows = 3000000000; expected an integer >= 2"},
      {{{"substeps", 0}}, [](const Entry& e) { e.Integer("substeps"); },
       "model/test: /substeps = 0; expected an integer in [1, 1000]"},
      {{{"mass_kg", 0}}, [](const Entry& e) { e.Number("mass_kg"); },
       "model/test: /mass_kg = 0; expected a number > 0"},
      {{{"mass_kg", "1"}}, [](const Entry& e) { e.Number("mass_kg"); },
       "model/test: /mass_kg = \"1\"; expected a number > 0"},
      {{{"local_frame", 1}}, [](const Entry& e) { e.Boolean("local_frame"); },
       "model/test: /local_frame = 1; expected true or false"},
      {{{"lut_file", 1}}, [](const Entry& e) { e.String("lut_file"); },
       "model/test: /lut_file = 1; expected a string"},
      {{{"mode", "slow"}}, [](const Entry& e) { e.String("mode"); },
       "model/test: /mode = \"slow\"; expected one of \"fast\", \"exact\""},
      {{{"k", {1, 2}}}, [](const Entry& e) { e.Numbers("k"); },
       "model/test: /k = [1,2]; expected an array of 3 numbers, each <= 0"},
      {{{"k", {0, 2, 0}}}, [](const Entry& e) { e.Numbers("k"); },
       "model/test: /k/1 = 2; expected a number <= 0"},
      {{{"options", 3}}, [](const Entry& e) { e.Object("options"); },
       "model/test: /options = 3; expected an object"},
      {{{"model", {{"plugin", "solver/ipopt"}}}}, [](const Entry& e) { e.Component("model"); },
       "model/test: /model = {\"plugin\":\"solver/ipopt\"}; expected a component entry "
       "{\"plugin\": \"model/<name>\", ...}"},
      {json::object(), [](const Entry& e) { e.Number("offset_m"); },
       "model/test: /offset_m is missing; expected a number >= 0"},
      {{{"n_rows", 5}}, [](const Entry& e) { e.Fail("n_rows", "an odd number"); },
       "model/test: /n_rows = 5; expected an odd number"},
  };
  for (const Case& c : cases) EXPECT_EQ(read(c.entry, c.read), c.message) << c.entry.dump();
}

TEST(Entry, NestedAndListMessagesCarryTheFullPointer) {
  const OptionTable t = Table();
  EXPECT_EQ(ErrorOf([&] { Entry(t, {{"filter", {{"alpha", 2}}}}).Nested("filter").Number("alpha"); }),
            "model/test: /filter/alpha = 2; expected a number in (0, 1]");
  EXPECT_EQ(ErrorOf([&] { Entry(t, {{"filter", {{"beta", 2}}}}).Nested("filter"); }),
            "model/test: /filter/beta is not a known key; known: alpha");
  EXPECT_EQ(ErrorOf([&] { Entry(t, {{"filter", 2}}).Nested("filter"); }),
            "model/test: /filter = 2; expected an object");
  EXPECT_EQ(ErrorOf([&] {
              Entry(t, {{"filters", {json::object(), {{"alpha", 0}}}}}).List("filters")[1].Number("alpha");
            }),
            "model/test: /filters/1/alpha = 0; expected a number in (0, 1]");
  EXPECT_EQ(ErrorOf([&] { Entry(t, {{"filters", 1}}).List("filters"); }),
            "model/test: /filters = 1; expected an array of entries");
}

TEST(Entry, StylesOfTheSolversAndTheEffects) {
  const OptionTable solver = OptionTable("solver/x")
                                 .Style({".", false, true})
                                 .Number("tol", 1e-8, "", "tolerance").Above(0);
  EXPECT_EQ(ErrorOf([&] { Entry(solver, {{"tl", 1}}); }),
            "solver/x: unknown key /tl (did you mean \"tol\"?); known keys: tol.");
  EXPECT_EQ(ErrorOf([&] { Entry(solver, {{"tol", -1}}).Number("tol"); }),
            "solver/x: /tol = -1; expected a number > 0.");
  EXPECT_EQ(ErrorOf([&] { Entry(solver, 1); }),
            "solver/x: the component entry is 1; expected a JSON object.");
  const OptionTable effect = OptionTable("effect/x")
                                 .Style({"", true, false})
                                 .Number("delay_s", 0.0, "s", "delay").Range(0, 1);
  EXPECT_EQ(ErrorOf([&] { Entry(effect, {{"delay_s", 2}}).Number("delay_s"); }),
            "effect/x: /delay_s = 2; expected a number in [0, 1] [s]");
  EXPECT_EQ(ErrorOf([&] { Entry(OptionTable("observer/none"), {{"a", 1}}); }),
            "observer/none: /a is not a known key; known: none");
}

TEST(OptionTable, SuggestsTheClosestKey) {
  const OptionTable t = Table();
  EXPECT_EQ(t.Suggest("n_row"), "n_rows");
  EXPECT_EQ(t.Suggest("mas_kg"), "mass_kg");
  EXPECT_EQ(t.Suggest("completely_else"), "");
}

TEST(OptionTable, ExpectedTextCanBeReplaced) {
  const OptionTable t = OptionTable("x").Numbers("w", json::array({1}), "", "weights")
                            .Items(1, 1000).Min(0).Expect("newest first", "a weight >= 0");
  EXPECT_EQ(ErrorOf([&] { Entry(t, {{"w", json::array()}}).Numbers("w"); }),
            "x: /w = []; expected newest first");
  EXPECT_EQ(ErrorOf([&] { Entry(t, {{"w", {-1}}}).Numbers("w"); }),
            "x: /w/0 = -1; expected a weight >= 0");
  EXPECT_EQ(OptionTable("y").Numbers("v", kNoDefault, "", "").Items(1, 5).Min(0)
                .Expected(*OptionTable("y").Numbers("v", kNoDefault, "", "").Items(1, 5).Min(0)
                     .Find("v")),
            "an array of 1 to 5 numbers, each >= 0");
}

TEST(OptionTable, ZeroOrARangeIsOneKind) {
  // "0 = n_rows, else at least 3": the table reads it, words its message and writes its schema.
  const OptionTable t = OptionTable("model/x").Integer("n_cols", 0, "nodes per row; 0 = n_rows")
                            .Range(3, 1000).OrZero("= n_rows");
  EXPECT_EQ(Entry(t, json::object()).Integer("n_cols"), 0);
  EXPECT_EQ(Entry(t, {{"n_cols", 0}}).Integer("n_cols"), 0);
  EXPECT_EQ(Entry(t, {{"n_cols", 3}}).Integer("n_cols"), 3);
  EXPECT_EQ(Entry(t, {{"n_cols", 1000}}).Integer("n_cols"), 1000);
  for (const json& bad : {json(1), json(2), json(-1), json(1001), json(0.5)}) {
    EXPECT_EQ(ErrorOf([&] { Entry(t, {{"n_cols", bad}}).Integer("n_cols"); }),
              "model/x: /n_cols = " + bad.dump() +
                  "; expected 0 (= n_rows) or an integer in [3, 1000]");
  }
  const json s = t.SchemaJson()["properties"]["n_cols"];
  EXPECT_EQ(s["minimum"], 0);
  EXPECT_EQ(s["maximum"], 1000);
  // With a lower bound only.
  const OptionTable open = OptionTable("m").Integer("n", 0, "").Min(2).OrZero("= n_rows");
  EXPECT_EQ(ErrorOf([&] { Entry(open, {{"n", 1}}).Integer("n"); }),
            "m: /n = 1; expected 0 (= n_rows) or an integer >= 2");
  EXPECT_EQ(open.SchemaJson()["properties"]["n"]["minimum"], 0);
}

TEST(ClosestName, SuggestsOnlyPlausibleTypos) {
  const std::vector<std::string> known = {"n_rows", "n_cols", "mass_kg", "max_iter"};
  EXPECT_EQ(ClosestName("n_row", known), "n_rows");
  EXPECT_EQ(ClosestName("mass", known), "mass_kg") << "a prefix";
  EXPECT_EQ(ClosestName("max_itr", known), "max_iter");
  EXPECT_EQ(ClosestName("velocity", known), "");
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
}

}  // namespace
}  // namespace clothmpc::sdk
