#include "command_line.h"

#include <algorithm>
#include <sstream>

#include "clothmpc/common/error.h"

namespace clothmpc::app {
namespace {

// Usage and --help lines are wrapped here, as the hand-written texts were.
constexpr size_t kWidth = 100;
// Flag descriptions start in this column of --help.
constexpr size_t kHelpColumn = 28;

const Flag* Find(const CommandSpec& spec, const std::string& word) {
  for (const Flag& f : spec.flags) {
    if (f.name == word || std::find(f.aliases.begin(), f.aliases.end(), word) != f.aliases.end()) return &f;
  }
  return nullptr;
}

// "-j" style: one dash, one letter; such a flag also takes its value attached ("-j4").
bool IsShort(const std::string& s) { return s.size() == 2 && s[0] == '-' && s[1] != '-'; }

std::string Bracketed(const Flag& f) {
  return "[" + FlagSynopsis(f) + "]" + (f.repeatable ? "..." : "");
}

std::string TakesText(const CommandSpec& spec) {
  std::string list;
  for (const Flag& f : spec.flags) list += (list.empty() ? "" : ", ") + FlagSynopsis(f);
  return list.empty() ? "no options but --help" : list + ", --help";
}

}  // namespace

std::string FlagSynopsis(const Flag& flag) { return flag.arg.empty() ? flag.name : flag.name + " " + flag.arg; }

std::string ParsedArgs::Get(const std::string& flag, const std::string& fallback) const {
  const auto it = values_.find(flag);
  return it == values_.end() || it->second.empty() ? fallback : it->second.back();
}

std::vector<std::string> ParsedArgs::All(const std::string& flag) const {
  const auto it = values_.find(flag);
  return it == values_.end() ? std::vector<std::string>() : it->second;
}

ParsedArgs Parse(const CommandSpec& spec, const std::vector<std::string>& words) {
  ParsedArgs a;
  const std::string see = "see clothmpc " + (spec.help_name.empty() ? spec.name : spec.help_name) + " --help";
  for (size_t i = 0; i < words.size(); ++i) {
    const std::string& s = words[i];
    if (s == "--help" || s == "-h") {
      a.help_ = true;
      continue;
    }
    if (s.size() < 2 || s[0] != '-') {
      a.positional_.push_back(s);
      continue;
    }
    std::string key = s;
    std::string attached;
    bool has_attached = false;
    const Flag* f = Find(spec, s);
    if (f == nullptr) {
      if (const size_t eq = s.find('='); s.rfind("--", 0) == 0 && eq != std::string::npos) {
        key = s.substr(0, eq);
        f = Find(spec, key);
        attached = s.substr(eq + 1);
        has_attached = true;
      } else if (s[1] != '-' && s.size() > 2 && IsShort(s.substr(0, 2))) {
        key = s.substr(0, 2);
        f = Find(spec, key);
        attached = s.substr(2);
        has_attached = true;
      }
      if (f != nullptr && f->arg.empty()) f = nullptr;  // a switch takes no attached value
    }
    if (f == nullptr) {
      throw InputError("clothmpc " + spec.name + ": unknown option " + key + "; it takes " + TakesText(spec) + " (" +
                       see + ")");
    }
    std::vector<std::string>& slot = a.values_[f->name];
    if (!f->repeatable) slot.clear();
    if (f->arg.empty()) {
      slot.emplace_back();
      continue;
    }
    if (has_attached) {
      if (f->values != 1) throw InputError(key + " takes " + f->arg + " as separate words; " + see);
      slot.push_back(attached);
      continue;
    }
    // `--rosbag --help` asks for the help, not for a bag named "--help".
    if (i + 1 < words.size() && (words[i + 1] == "--help" || words[i + 1] == "-h")) {
      a.help_ = true;
      continue;
    }
    if (i + static_cast<size_t>(f->values) >= words.size()) throw InputError(key + " needs " + f->arg + "; " + see);
    for (int k = 0; k < f->values; ++k) slot.push_back(words[++i]);
  }
  return a;
}

std::string UsageText(const CommandSpec& spec) {
  std::ostringstream out;
  for (size_t k = 0; k < spec.forms.size(); ++k) {
    const UsageForm& form = spec.forms[k];
    const std::string head = (k == 0 ? "usage: " : "       ") + std::string("clothmpc ") + spec.name;
    std::string line = head + (form.operands.empty() ? "" : " " + form.operands);
    const std::string indent(head.size() + 1, ' ');
    std::vector<const Flag*> shown;
    if (!form.only_listed) {
      for (const Flag& f : spec.flags) shown.push_back(&f);
    } else {
      for (const std::string& name : form.flags) {
        if (const Flag* f = Find(spec, name)) shown.push_back(f);
      }
    }
    for (const Flag* f : shown) {
      const std::string word = Bracketed(*f);
      if (line.size() + 1 + word.size() > kWidth && line.size() > indent.size()) {
        out << line << "\n";
        line = indent + word;
      } else {
        line += " " + word;
      }
    }
    out << line << "\n";
  }
  return out.str();
}

std::string HelpText(const CommandSpec& spec) {
  std::ostringstream out;
  out << UsageText(spec);
  if (!spec.prose.empty()) out << "\n" << spec.prose;
  out << "\noptions:\n";
  auto item = [&](const std::string& names, const std::string& help) {
    std::string line = "  " + names;
    std::istringstream lines(help);
    std::string text;
    bool first = true;
    while (std::getline(lines, text)) {
      if (first && line.size() + 2 > kHelpColumn) {
        out << line << "\n";
        line.clear();
      }
      if (line.empty()) line = std::string(kHelpColumn, ' ');
      line.resize(std::max(line.size(), kHelpColumn), ' ');
      out << line << text << "\n";
      line.clear();
      first = false;
    }
    if (first) out << line << "\n";
  };
  for (const Flag& f : spec.flags) {
    std::string names = FlagSynopsis(f);
    for (const std::string& alias : f.aliases) names += ", " + alias;
    item(names, f.help + (f.repeatable ? "\n(repeatable)" : ""));
  }
  item("-h, --help", "print this help");
  if (!spec.epilog.empty()) out << "\n" << spec.epilog;
  return out.str();
}

}  // namespace clothmpc::app
