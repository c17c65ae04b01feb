// The program fresh_dir_test.cc runs: one test that makes a FreshDir, writes its path to
// $CLOTHMPC_PROBE_OUT, and fails when $CLOTHMPC_PROBE_FAIL is set. Not a test of the suite.
#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>

#include "cli_runner.h"

TEST(Probe, MakesAFolder) {
  const std::filesystem::path dir = clothmpc::testing::FreshDir("fresh_dir_probe");
  clothmpc::testing::WriteFile(dir / "made", "1");
  std::ofstream(std::getenv("CLOTHMPC_PROBE_OUT")) << dir.string();
  if (std::getenv("CLOTHMPC_PROBE_FAIL") != nullptr) ADD_FAILURE() << "failing on purpose";
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
