// FreshDir's folders (cli_runner.h): removed when the test process ends with every test passed,
// kept and named on stderr when one failed. Run on a probe program, since the decision is made
// at the process's exit.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;

TEST(FreshDir, IsRemovedWhenEveryTestPassedAndKeptWhenOneFailed) {
  const fs::path work = FreshDir("fresh_dir_test");
  for (const bool fail : {false, true}) {
    SCOPED_TRACE(fail ? "a failed test" : "every test passed");
    const fs::path out = work / (fail ? "failed_out" : "passed_out");
    const fs::path err = work / (fail ? "failed_err" : "passed_err");
    const std::string cmd = "CLOTHMPC_PROBE_OUT='" + out.string() + "' " + (fail ? "CLOTHMPC_PROBE_FAIL=1 " : "") +
                            "'" CLOTHMPC_FRESH_DIR_PROBE "' > /dev/null 2> '" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status) != 0, fail);
    const std::string made = ReadFile(out);
    ASSERT_FALSE(made.empty()) << "the probe did not say which folder it made";
    EXPECT_EQ(fs::exists(made), fail) << made;
    if (fail) {
      EXPECT_THAT(ReadFile(err), ::testing::HasSubstr("kept for inspection: " + made));
      EXPECT_TRUE(fs::exists(fs::path(made) / "made"));
    }
    std::error_code ignored;
    fs::remove_all(made, ignored);
  }
}

}  // namespace
}  // namespace clothmpc::testing
