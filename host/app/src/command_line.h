// The command line of every `clothmpc` command: each command declares its flags once, and the
// one parser here reads them, refuses any other flag and writes the usage and --help text.
#ifndef CLOTHMPC_HOST_APP_COMMAND_LINE_H_
#define CLOTHMPC_HOST_APP_COMMAND_LINE_H_

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace clothmpc::app {

/// One flag of a command.
struct Flag {
  Flag(std::string name_, std::string arg_, std::string help_, bool repeatable_ = false,
       std::vector<std::string> aliases_ = {}, int values_ = 1)
      : name(std::move(name_)), arg(std::move(arg_)), help(std::move(help_)), repeatable(repeatable_),
        aliases(std::move(aliases_)), values(values_) {}
  std::string name;                  ///< "--out", "-j"
  std::string arg;                   ///< its value's name ("DIR"); empty for a switch
  std::string help;                  ///< what it does; "\n" starts an indented continuation line
  bool repeatable = false;           ///< every occurrence is kept (else the last one counts)
  std::vector<std::string> aliases;  ///< other spellings ("-q", "--jobs")
  int values = 1;                    ///< how many words follow a flag with an argument
};

/// One way of calling a command: its operands and the flags shown beside them in the usage.
struct UsageForm {
  UsageForm(std::string operands_, std::vector<std::string> flags_ = {}, bool only_listed_ = false)
      : operands(std::move(operands_)), flags(std::move(flags_)), only_listed(only_listed_) {}
  std::string operands;            ///< "CONFIG", "--all [FOLDER]"
  std::vector<std::string> flags;  ///< the flags shown when `only_listed`
  bool only_listed = false;        ///< false: every flag of the command is shown
};

/// A command's declaration: the parser, the usage text and --help are generated from it.
struct CommandSpec {
  CommandSpec(std::string name_, std::string summary_, std::vector<UsageForm> forms_, std::string prose_,
              std::vector<Flag> flags_, std::string epilog_, std::string help_name_ = "")
      : name(std::move(name_)), summary(std::move(summary_)), forms(std::move(forms_)), prose(std::move(prose_)),
        flags(std::move(flags_)), epilog(std::move(epilog_)), help_name(std::move(help_name_)) {}
  std::string name;              ///< "run", "learn model", "import --rosbag"
  std::string summary;           ///< one line for the command list
  std::vector<UsageForm> forms;  ///< at least one
  std::string prose;             ///< --help's paragraphs between the usage and the flags
  std::vector<Flag> flags;       ///< --help / -h is added by the parser
  std::string epilog;            ///< --help's text after the flags (may be empty)
  std::string help_name;         ///< the name errors point to ("see clothmpc <it> --help"); default `name`
};

/// What the parser read.
class ParsedArgs {
 public:
  const std::vector<std::string>& positional() const { return positional_; }
  bool help() const { return help_; }
  /// True when the flag (by its declared name) was given.
  bool Has(const std::string& flag) const { return values_.count(flag) > 0; }
  /// The last value of the flag, or `fallback` when it was not given.
  std::string Get(const std::string& flag, const std::string& fallback = "") const;
  /// Every value of the flag in order (a repeatable flag; words of a multi-value flag).
  std::vector<std::string> All(const std::string& flag) const;

 private:
  friend ParsedArgs Parse(const CommandSpec& spec, const std::vector<std::string>& words);
  std::vector<std::string> positional_;
  std::map<std::string, std::vector<std::string>> values_;
  bool help_ = false;
};

/// Reads `words` (the arguments after the command's name) against `spec`: `--flag VALUE`,
/// `--flag=VALUE`, `-jN` for a one-letter flag with a value; any other word starting with "-"
/// is an unknown flag.
/// @throws InputError naming an unknown flag and listing the command's, or a missing value.
ParsedArgs Parse(const CommandSpec& spec, const std::vector<std::string>& words);

/// The usage lines of `spec` ("usage: clothmpc run CONFIG [--out DIR] ...").
std::string UsageText(const CommandSpec& spec);

/// The complete --help of `spec`: usage, prose, every flag with its description, epilog.
std::string HelpText(const CommandSpec& spec);

/// "--out DIR" for a flag, as the usage, --help and errors write it.
std::string FlagSynopsis(const Flag& flag);

}  // namespace clothmpc::app

#endif  // CLOTHMPC_HOST_APP_COMMAND_LINE_H_
