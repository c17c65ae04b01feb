#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <cstring>
#include <fstream>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/base64.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"

namespace clothmpc {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

fs::path TempDir() {
  fs::path d = fs::temp_directory_path() / ("clothmpc_common_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

void Write(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

TEST(Base64, RfcVectorsAndFloat32RoundTrip) {
  // RFC 4648 §10 test vectors: every padding case.
  const char* plain[] = {"", "f", "fo", "foo", "foob", "fooba", "foobar"};
  const char* coded[] = {"", "Zg==", "Zm8=", "Zm9v", "Zm9vYg==", "Zm9vYmE=", "Zm9vYmFy"};
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(Base64Encode(plain[i], std::strlen(plain[i])), coded[i]);
    const std::vector<unsigned char> back = Base64Decode(coded[i], "t");
    EXPECT_EQ(std::string(back.begin(), back.end()), plain[i]);
  }
  // 1.0f is 0x3f800000, little-endian 00 00 80 3f.
  EXPECT_EQ(Base64Float32({1.0f}), "AACAPw==");
  const std::vector<float> v = {0.f, -1.5f, 3.25e-7f, 1e30f};
  EXPECT_EQ(Base64ToFloat32(Base64Float32(v), "t"), v);
  EXPECT_THAT([] { Base64Decode("abc", "mesh_log.json: /som/positions_f32"); },
              ThrowsMessage<InputError>(HasSubstr("mesh_log.json: /som/positions_f32: base64 text of 3 characters")));
  EXPECT_THAT([] { Base64Decode("ab!d", "x"); }, ThrowsMessage<InputError>(HasSubstr("character 2 is not base64")));
  EXPECT_THROW(Base64ToFloat32("AAAA", "x"), InputError);  // 3 bytes: not whole floats
}

TEST(AtomicFile, WritesAndReplacesWholeFile) {
  const fs::path p = TempDir() / "out.txt";
  WriteFileAtomically(p, "first");
  WriteFileAtomically(p, "second");
  std::ifstream in(p);
  std::string s;
  std::getline(in, s);
  EXPECT_EQ(s, "second");
  // No temporary left behind.
  int others = 0;
  for (const auto& e : fs::directory_iterator(p.parent_path())) {
    if (e.path().filename().string().rfind(".out.txt.tmp", 0) == 0) ++others;
  }
  EXPECT_EQ(others, 0);
}

TEST(AtomicFile, MissingFolderIsAClearError) {
  try {
    WriteFileAtomically("/nonexistent_dir_clothmpc/x.json", "{}");
    FAIL() << "expected RuntimeError";
  } catch (const RuntimeError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent_dir_clothmpc/x.json"));
  }
}

TEST(Csv, ReadsNumbersAndCrlf) {
  const fs::path p = TempDir() / "a.csv";
  Write(p, "1,2,3\r\n4,5,6\r\n");
  const NumericTable t = ReadNumericCsv(p);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(t.rows[1][2], 6.0);
}

TEST(Csv, PinsWidthAndNumberErrorsWithLine) {
  const fs::path p = TempDir() / "b.csv";
  Write(p, "1,2,3\n4,5\n");
  try {
    ReadNumericCsv(p);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), p.string() + ":2: 2 columns, expected 3");
  }
  Write(p, "1,2,3\n4,x,6\n");
  try {
    ReadNumericCsv(p);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), p.string() + ":2: column 2 = \"x\"; expected a number");
  }
  Write(p, "1,nan,3\n");
  EXPECT_THROW(ReadNumericCsv(p), InputError);
  CsvOptions allow;
  allow.allow_nan = true;
  EXPECT_TRUE(std::isnan(ReadNumericCsv(p, allow).rows[0][1]));
}

TEST(Csv, DirectoryAndEmptyFile) {
  EXPECT_THROW(ReadNumericCsv(TempDir()), InputError);
  const fs::path p = TempDir() / "empty.csv";
  Write(p, "");
  EXPECT_THROW(ReadNumericCsv(p), InputError);
}

}  // namespace
}  // namespace clothmpc

// The fuzzer's finding (tools/fuzz/run, CI): a JSON key or string with a newline in it, quoted
// into an error, split the one-line message in two. Every issue is now one line by construction.
TEST(InputError, EveryIssueIsOneLineWhateverTheUserWrote) {
  using clothmpc::InputError;
  using clothmpc::OneLine;
  EXPECT_EQ(OneLine("a\nb\r\tc\x01\x7f" "d"), "a\\nb\\r\\tc\\x01\\x7fd");
  EXPECT_EQ(OneLine("plain text; ünïcode stays"), "plain text; ünïcode stays");
  const InputError one(std::string("cfg.json: /a\nb = 1; unknown key"));
  EXPECT_STREQ(one.what(), "cfg.json: /a\\nb = 1; unknown key");
  ASSERT_EQ(one.issues().size(), 1u);

  const InputError several(std::vector<std::string>{"x.json: /p = 1; expected > 2", "x.json: /q\n is missing"});
  EXPECT_STREQ(several.what(), "x.json: /p = 1; expected > 2\nx.json: /q\\n is missing");
  const InputError in_context("sweep.json: run 3: ", several);
  EXPECT_THAT(in_context.issues(), ::testing::ElementsAre("sweep.json: run 3: x.json: /p = 1; expected > 2",
                                                          "sweep.json: run 3: x.json: /q\\n is missing"));
}
