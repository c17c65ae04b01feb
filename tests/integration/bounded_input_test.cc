// Bounded input beyond the hostile-input table (docs/reliability.md): a plug-in named by a
// relative path is the file in the working folder, not one on the dynamic loader's search path;
// a sweep states its run count before it validates each run's config.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path kPlugins = fs::path(CLOTHMPC_BIN).parent_path().parent_path() / "lib" / "clothmpc" / "plugins";

CliResult RunIn(const fs::path& dir, const std::string& args) { return RunCliIn(dir, args); }

TEST(BoundedInput, ARelativePluginPathNamesTheFileInTheWorkingFolder) {
  const fs::path dir = FreshDir("relative_plugin");
  // A name that is on no loader path: only the working folder has it.
  fs::copy_file(kPlugins / "libclothmpc_solver_sqp.so", dir / "mine.so");
  for (const char* name : {"mine.so", "./mine.so"}) {
    const CliResult r = RunIn(dir, std::string("plugins --load ") + name);
    EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
    EXPECT_THAT(r.out, HasSubstr("solver/sqp")) << name;
    EXPECT_THAT(r.err, ::testing::Not(HasSubstr("cannot open shared object file"))) << name;
  }
  // And one that is not there is refused by its name, not searched for elsewhere.
  const CliResult missing = RunIn(dir, "plugins --load libclothmpc_solver_sqp.so");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_EQ(missing.err, "plugin libclothmpc_solver_sqp.so: no such file\n");
  fs::remove_all(dir);
}

TEST(BoundedInput, ASweepStatesItsRunCountBeforeValidatingTheRuns) {
  const fs::path dir = FreshDir("sweep_count");
  // 3 x 2 points, 2 repetitions; the last horizon is out of range, so validation fails after the
  // count was printed and nothing is written.
  WriteFile(dir / "m.json", R"({"format": "clothmpc-sweep/1", "name": "count", "base": ")" CLOTHMPC_SOURCE_DIR
                            R"(/configs/sim_lin.json", "repetitions": 2,
      "axes": [{"pointer": "/controller/horizon_steps", "values": [5, 6, 9999]}, {"pointer": "/controller/r", "values": [0.1, 0.2]}]})");
  const CliResult r = RunCli("sweep '" + (dir / "m.json").string() + "' --out '" + (dir / "out").string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.out, "sweep count: 12 runs (6 points x 2 repetition(s)); checking every run's config\n");
  EXPECT_THAT(r.err, HasSubstr("/controller/horizon_steps = 9999"));
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace clothmpc::testing
