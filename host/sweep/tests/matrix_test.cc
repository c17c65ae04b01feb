// The sweep engine without a run: a matrix file read and checked, its plan order (groups
// crossed, the first outermost, zipped axes together, repetitions innermost), the run hash,
// and the status of run folders.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "clothmpc/common/error.h"
#include "clothmpc/sweep/matrix.h"
#include "clothmpc/sweep/plan.h"
#include "clothmpc/sweep/results.h"

namespace clothmpc::sweep {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path Folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("clothmpc_sweep_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A matrix next to an (empty) base file: the matrix is read without the run configs.
fs::path WriteMatrix(const fs::path& dir, const std::string& body) {
  std::ofstream(dir / "base.json") << "{}\n";
  const fs::path file = dir / "m.json";
  std::ofstream(file) << "{\"format\": \"clothmpc-sweep/1\", \"name\": \"t\", \"base\": \"base.json\", " << body << "}\n";
  return file;
}

const std::string kAxes =
    "\"axes\": [{\"pointer\": \"/a\", \"values\": [1, 2]}, {\"pointer\": \"/b\", \"values\": [10, 20, 30]},"
    " {\"pointer\": \"/c\", \"values\": [\"x\", \"y\", \"z\"]}], \"zip\": [[\"/b\", \"/c\"]]";

TEST(ReadMatrix, CountsZippedAxesOnce) {
  const Matrix m = ReadMatrix(WriteMatrix(Folder("count"), kAxes + ", \"repetitions\": 2"));
  EXPECT_EQ(m.name, "t");
  EXPECT_EQ(m.base, (Folder("count") / "base.json").lexically_normal());
  ASSERT_EQ(m.axes.size(), 3u);
  EXPECT_EQ(m.points, 2 * 3);  // /a crossed with the pair (/b, /c)
  EXPECT_EQ(m.runs(), 12);
}

TEST(Plan, CrossesGroupsFirstOutermostWithRepetitionsInnermost) {
  const Matrix m = ReadMatrix(WriteMatrix(Folder("plan"), kAxes + ", \"repetitions\": 2"));
  const std::vector<sweep::Run> runs = Plan(m);
  ASSERT_EQ(runs.size(), 12u);
  for (size_t i = 0; i < runs.size(); ++i) {
    const sweep::Run& r = runs[i];
    EXPECT_EQ(r.index, static_cast<int>(i));
    EXPECT_EQ(r.repetition, static_cast<int>(i % 2));
    EXPECT_EQ(r.value_index[0], static_cast<int>(i / 6));       // /a, outermost
    EXPECT_EQ(r.value_index[1], static_cast<int>(i / 2 % 3));   // /b ...
    EXPECT_EQ(r.value_index[2], r.value_index[1]);              // ... and /c together
  }
}

TEST(ReadMatrix, RefusesWithTheFileThePointerAndWhatIsAllowed) {
  const fs::path dir = Folder("bad");
  try {
    ReadMatrix(WriteMatrix(dir, "\"axes\": [{\"pointer\": \"/a\", \"values\": [1]}, {\"pointer\": \"/b\", \"values\": [1, 2]}],"
                                " \"zip\": [[\"/a\", \"/b\"]]"));
    FAIL() << "zipped axes of different lengths were accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("m.json"));
    EXPECT_THAT(e.what(), HasSubstr("/zip/0"));
    EXPECT_THAT(e.what(), HasSubstr("the same number of values"));
  }
  std::ofstream(dir / "m2.json") << "{\"format\": \"clothmpc-sweep/1\", \"name\": \"t\", \"base\": \"nope.json\", \"axes\": []}";
  EXPECT_THROW(ReadMatrix(dir / "m2.json"), InputError);
}

TEST(Fnv1a64, IsTheStandardHash) {
  EXPECT_EQ(Fnv1a64(""), 14695981039346656037ull);
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(Fnv1a64("bc", Fnv1a64("a")), Fnv1a64("abc"));
}

TEST(CountRuns, ReadsTheRunFolders) {
  const fs::path dir = Folder("count_runs");
  std::vector<sweep::Run> runs(3);
  for (int i = 0; i < 3; ++i) {
    runs[i].folder = dir / std::to_string(i);
    fs::create_directories(runs[i].folder);
  }
  std::ofstream(runs[0].folder / "kpis.json") << "{}";
  std::ofstream(runs[1].folder / "failed.json") << "{}";
  EXPECT_TRUE(Finished(runs[0]));
  EXPECT_FALSE(Finished(runs[1]));
  const Counts c = CountRuns(runs);
  EXPECT_EQ(c.done, 1);
  EXPECT_EQ(c.failed, 1);
  EXPECT_EQ(c.unfinished, 1);
}

}  // namespace
}  // namespace clothmpc::sweep
