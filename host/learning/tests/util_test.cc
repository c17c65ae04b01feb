// The learning folder's resume check (one config per folder, descriptions and keys added at an
// empty default aside) and the number format of the learning tables.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "clothmpc/common/error.h"
#include "util.h"

namespace clothmpc::learning {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using nlohmann::json;

fs::path Folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("clothmpc_learning_test_" + name);
  fs::remove_all(dir);
  return dir;
}

TEST(CheckOrWriteResolvedConfig, WritesTheConfigOfANewFolder) {
  const fs::path out = Folder("new");
  const json cfg = {{"epochs", 3}, {"description", "a"}};
  CheckOrWriteResolvedConfig(cfg, out);
  std::ifstream in(out / "config.resolved.json");
  EXPECT_EQ(json::parse(in), cfg);
}

TEST(CheckOrWriteResolvedConfig, ResumesTheSameConfigWhateverItsDescription) {
  const fs::path out = Folder("same");
  CheckOrWriteResolvedConfig({{"epochs", 3}, {"description", "a"}}, out);
  EXPECT_NO_THROW(CheckOrWriteResolvedConfig({{"epochs", 3}, {"description", "b"}}, out));
  // A key the schema gained since, at an empty default, is the same run.
  EXPECT_NO_THROW(CheckOrWriteResolvedConfig({{"epochs", 3}, {"validation_recordings", json::array()}}, out));
}

TEST(CheckOrWriteResolvedConfig, RefusesAnotherConfigNamingTheFirstDifference) {
  const fs::path out = Folder("other");
  CheckOrWriteResolvedConfig({{"epochs", 3}}, out);
  try {
    CheckOrWriteResolvedConfig({{"epochs", 4}}, out);
    FAIL() << "another config was resumed";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("holds a run of another config (first difference at /epochs)"));
  }
  std::ofstream(out / "config.resolved.json") << "{not json";
  EXPECT_THROW(CheckOrWriteResolvedConfig({{"epochs", 3}}, out), InputError);
}

TEST(Num, FormatsWithTheGivenFormat) {
  EXPECT_EQ(Num(0.1), "0.1");
  EXPECT_EQ(Num(1.0 / 3.0, "%.3f"), "0.333");
}

}  // namespace
}  // namespace clothmpc::learning
