// The one command-line parser and the registry of commands: every command refuses a flag it
// does not declare, and its --help lists exactly the flags it declares.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc_version.h"
#include "command_line.h"
#include "commands.h"

namespace clothmpc::app {
namespace {

using ::testing::HasSubstr;

CommandSpec Toy() {
  return {"toy",
          "a command for the parser's tests",
          {{"CONFIG"}},
          "Prose stays as written.\n",
          {{"--out", "DIR", "the folder"},
           {"--set", "P=V", "one value", true},
           {"-j", "N", "jobs", false, {"--jobs"}},
           {"--quiet", "", "quiet", false, {"-q"}},
           {"--task", "DIR INDEX", "two words", false, {}, 2}},
          ""};
}

std::string Message(const CommandSpec& spec, const std::vector<std::string>& words) {
  try {
    Parse(spec, words);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The flags --help lists: the first word of each line of its "options:" block.
std::set<std::string> HelpFlags(const std::string& help) {
  std::set<std::string> flags;
  std::istringstream in(help.substr(help.find("\noptions:\n")));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("  -", 0) != 0) continue;
    std::istringstream words(line);
    std::string first;
    words >> first;
    if (!first.empty() && first.back() == ',') first.pop_back();
    flags.insert(first);
  }
  return flags;
}

TEST(CommandLine, ReadsEverySpellingOfADeclaredFlag) {
  const ParsedArgs a = Parse(Toy(), {"cfg.json", "--out", "d", "--set", "/a=1", "--set=/b=2", "-j4", "-q",
                                     "--task", "t", "7"});
  EXPECT_EQ(a.positional(), std::vector<std::string>({"cfg.json"}));
  EXPECT_EQ(a.Get("--out"), "d");
  EXPECT_EQ(a.All("--set"), std::vector<std::string>({"/a=1", "/b=2"}));
  EXPECT_EQ(a.Get("-j"), "4");
  EXPECT_TRUE(a.Has("--quiet"));
  EXPECT_EQ(a.All("--task"), std::vector<std::string>({"t", "7"}));
  EXPECT_EQ(Parse(Toy(), {"--jobs", "3"}).Get("-j"), "3");
  EXPECT_EQ(Parse(Toy(), {"--out=x", "--out", "y"}).Get("--out"), "y");  // the last one counts
  EXPECT_FALSE(Parse(Toy(), {}).Has("--out"));
  EXPECT_EQ(Parse(Toy(), {}).Get("--out", "dflt"), "dflt");
  EXPECT_TRUE(Parse(Toy(), {"-h"}).help());
  EXPECT_TRUE(Parse(Toy(), {"--out", "--help"}).help());  // help, not a folder named --help
}

TEST(CommandLine, AnUnknownFlagIsNamedWithTheFlagsTheCommandTakes) {
  EXPECT_EQ(Message(Toy(), {"cfg", "--drive", "mesh"}),
            "clothmpc toy: unknown option --drive; it takes --out DIR, --set P=V, -j N, --quiet, --task DIR INDEX, "
            "--help (see clothmpc toy --help)");
  EXPECT_THAT(Message(Toy(), {"--drive=mesh"}), HasSubstr("unknown option --drive;"));
  EXPECT_THAT(Message(Toy(), {"--quiet=yes"}), HasSubstr("unknown option --quiet;"));  // a switch takes no value
  EXPECT_THAT(Message(Toy(), {"-x"}), HasSubstr("unknown option -x;"));
  EXPECT_EQ(Message(Toy(), {"--out"}), "--out needs DIR; see clothmpc toy --help");
  EXPECT_EQ(Message(Toy(), {"--task", "t"}), "--task needs DIR INDEX; see clothmpc toy --help");
}

TEST(CommandLine, HelpIsTheUsageTheProseAndEveryFlag) {
  const std::string help = HelpText(Toy());
  EXPECT_EQ(help.substr(0, help.find('\n')),
            "usage: clothmpc toy CONFIG [--out DIR] [--set P=V]... [-j N] [--quiet] [--task DIR INDEX]");
  EXPECT_THAT(help, HasSubstr("\nProse stays as written.\n"));
  EXPECT_THAT(help, HasSubstr("\n  --quiet, -q"));
  EXPECT_EQ(HelpFlags(help), std::set<std::string>({"--out", "--set", "-j", "--quiet", "--task", "-h"}));
}

TEST(Commands, EveryHelpListsExactlyTheDeclaredFlags) {
  for (const Command& c : Commands()) {
    const CommandSpec& spec = c.spec();
    std::set<std::string> declared = {"-h"};
    for (const Flag& f : spec.flags) EXPECT_TRUE(declared.insert(f.name).second) << c.key << ": " << f.name << " twice";
    const std::string help = HelpText(spec);
    EXPECT_EQ(HelpFlags(help), declared) << c.key << "\n" << help;
    EXPECT_FALSE(spec.summary.empty()) << c.key;
    EXPECT_FALSE(spec.prose.empty()) << c.key;
    EXPECT_EQ(help.rfind("usage: clothmpc " + spec.name, 0), 0u) << help;
    // A usage form names only declared flags.
    for (const UsageForm& form : spec.forms) {
      for (const std::string& flag : form.flags) EXPECT_TRUE(declared.count(flag)) << c.key << ": " << flag;
    }
  }
}

TEST(Commands, EveryCommandRefusesAFlagOfAnother) {
  std::set<std::string> all_flags = {"--bogus"};
  for (const Command& c : Commands()) {
    for (const Flag& f : c.spec().flags) all_flags.insert(f.name);
  }
  for (const Command& c : Commands()) {
    const CommandSpec& spec = c.spec();
    std::set<std::string> own;
    for (const Flag& f : spec.flags) {
      own.insert(f.name);
      own.insert(f.aliases.begin(), f.aliases.end());
    }
    for (const std::string& flag : all_flags) {
      if (own.count(flag)) continue;
      const std::string m = Message(spec, {"x", flag, "v"});
      EXPECT_THAT(m, HasSubstr("unknown option " + flag + ";")) << c.key;
      EXPECT_THAT(m, HasSubstr("--help")) << c.key;
      for (const Flag& f : spec.flags) EXPECT_THAT(m, HasSubstr(FlagSynopsis(f))) << c.key;
    }
  }
}

TEST(Commands, RunRefusesTheReplayDrive) {
  EXPECT_THAT(Message(RunSpec(), {"configs/default.json", "--drive", "mesh"}),
              HasSubstr("clothmpc run: unknown option --drive; it takes --set /json/pointer=value, --out DIR, --quiet"));
}

TEST(Commands, KeysSelectTheSubcommandsAndTheBagImport) {
  EXPECT_EQ(CommandKey({"run", "c.json"}), "run");
  EXPECT_EQ(CommandKey({"learn", "model", "c.json"}), "learn model");
  EXPECT_EQ(CommandKey({"import", "x", "--out", "d"}), "import");
  EXPECT_EQ(CommandKey({"import", "--rosbag", "a.bag", "--out", "d"}), "import --rosbag");
  EXPECT_EQ(CommandKey({"import", "--closed-loop", "r", "--out", "d"}), "import --rosbag");
  std::set<std::string> keys;
  for (const Command& c : Commands()) EXPECT_TRUE(keys.insert(c.key).second) << c.key;
  EXPECT_EQ(CommandList(),
            "commands: run, validate, plugins, import, replay, synth, diagnose, report, replay-closed-loop, sim-vs-real, camera-check, "
            "learn, sweep, plot, view, schema");
  EXPECT_THAT(TopUsage(), HasSubstr(CommandList()));
}

TEST(Version, IsTheProjectVersionOfCMake) { EXPECT_STREQ(CLOTHMPC_VERSION, CLOTHMPC_PROJECT_VERSION); }

}  // namespace
}  // namespace clothmpc::app
