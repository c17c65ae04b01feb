// Loads each deliberately broken fixture plug-in and pins the message the host gives.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstddef>
#include <string>

#include "clothmpc/common/error.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/loader/registry.h"

namespace clothmpc::loader {
namespace {

std::string File(const std::string& fixture) {
  return std::string(CLOTHMPC_BAD_PLUGIN_DIR) + "/libclothmpc_fixture_" + fixture + ".so";
}

std::string LoadError(const std::string& fixture) {
  try {
    LoadPluginFile(File(fixture));
  } catch (const InputError& e) {
    return e.what();
  }
  return "(loaded without error)";
}

TEST(BadPlugins, WrongAbiMajor) {
  EXPECT_EQ(LoadError("wrong_abi"), "plugin " + File("wrong_abi") +
                                        ": ABI 2.0, host speaks 1.x; rebuild it against "
                                        "clothmpc SDK 1.");
}

TEST(BadPlugins, WrongDescriptorSize) {
  EXPECT_EQ(LoadError("wrong_size"),
            "plugin " + File("wrong_size") + ": descriptor of 16 bytes, expected " +
                std::to_string(sizeof(clothmpc_plugin_descriptor)) +
                "; rebuild it against clothmpc SDK 1.");
}

TEST(BadPlugins, MissingEntrySymbol) {
  EXPECT_EQ(LoadError("missing_symbol"),
            "plugin " + File("missing_symbol") +
                ": no symbol clothmpc_plugin_entry; not a clothmpc plug-in (build it with "
                "clothmpc_add_plugin)");
}

TEST(BadPlugins, UnknownKind) {
  EXPECT_EQ(LoadError("wrong_kind"), "plugin " + File("wrong_kind") +
                                         ": kind 9 is not a plug-in kind; expected 1..6 (model, "
                                         "solver, observer, robot, sensor, effect)");
}

TEST(BadPlugins, VtableEndingBeforeARequiredEntry) {
  // The solver's `solve` has been required since 1.0: a vtable without it is not a solver.
  EXPECT_EQ(LoadError("small_vtable"),
            "plugin " + File("small_vtable") + ": solver vtable of 8 bytes, expected " +
                std::to_string(sizeof(clothmpc_solver_vtable)) +
                "; rebuild it against clothmpc SDK 1.0 or later");
}

TEST(BadPlugins, EffectBuiltAgainstSdk11IsToldToRebuild) {
  // ABI 1.2 grew the effect vtable by `reset`; an older effect cannot be driven.
  EXPECT_EQ(LoadError("old_effect"),
            "plugin " + File("old_effect") + ": effect vtable of " +
                std::to_string(offsetof(clothmpc_effect_vtable, reset)) + " bytes, expected " +
                std::to_string(offsetof(clothmpc_effect_vtable, node_mass)) +
                "; rebuild it against clothmpc SDK 1.2 or later");
}

TEST(BadPlugins, NameDoesNotMatchKind) {
  EXPECT_EQ(LoadError("name_mismatch"),
            "plugin " + File("name_mismatch") +
                ": name \"model/name_mismatch\" does not match its kind; expected "
                "\"solver/<name>\"");
}

TEST(BadPlugins, NotAFileAtAll) {
  // Refused before dlopen, which would search its own path for the name.
  EXPECT_EQ(LoadError("does_not_exist"), "plugin " + File("does_not_exist") + ": no such file");
}

TEST(BadPlugins, ThrowsOnCreateReportsItsMessage) {
  Registry registry;
  registry.Add(LoadPluginFile(File("throws_on_create")));
  try {
    Create<SolverComponent>(registry, CLOTHMPC_KIND_SOLVER,
                            {{"plugin", "solver/throws_on_create"}}, nlohmann::json::object());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "solver/throws_on_create failed to create: licence server unreachable "
                 "(deliberate fixture failure)");
  }
}

TEST(BadPlugins, ScanKeepsGoingAndRemembersEveryFailure) {
  Registry registry;
  registry.Scan({CLOTHMPC_BAD_PLUGIN_DIR});
  // Only throws_on_create loads (it fails later, at create); the other seven are recorded.
  ASSERT_EQ(registry.plugins().size(), 1u);
  EXPECT_EQ(registry.failures().size(), 7u);
  try {
    registry.Get(CLOTHMPC_KIND_SOLVER, "solver/ipopot");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "\"solver/ipopot\" is not a known plug-in; known solvers: "
                 "solver/throws_on_create (7 file(s) failed to load; see `clothmpc plugins`).");
  }
}

}  // namespace
}  // namespace clothmpc::loader
