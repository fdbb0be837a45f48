// Every `calib CMD --help` against what the command accepts: each flag it
// takes is documented, each --flag the text names is one it takes, and its
// usage line is the one `calib --help` lists and names the flags it cannot
// run without. Acceptance is probed from outside: `calib CMD --flag=VALUE`
// with no other argument stops at a usage error before any work, and names
// the flag when the command does not take it.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_util.h"

namespace calib {
namespace {

using test::Output;

struct Help {
  std::string usage;                         // the line after "usage: "
  std::string text;                          // all of it
  std::map<std::string, std::string> flags;  // documented flag -> its default
};

// `calib CMD --help`, parsed.
Help HelpOf(const std::string& command) {
  const Output o = test::Calib(command + " --help");
  EXPECT_EQ(o.code, 0) << o.text;
  Help h;
  h.text = o.text;
  std::istringstream lines(o.text);
  const std::regex flag_line(R"(^  --([a-z_0-9]+) +.*\(default: (.*)\)$)");
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (line.rfind("usage: ", 0) == 0 && h.usage.empty()) h.usage = line.substr(7);
    if (std::regex_match(line, m, flag_line)) h.flags[m[1]] = m[2] == "\"\"" ? "" : std::string(m[2]);
  }
  return h;
}

// The commands `calib --help` lists, with their usage lines.
std::map<std::string, std::string> ListedCommands() {
  const Output o = test::Calib("--help");
  std::map<std::string, std::string> commands;
  std::istringstream lines(o.text);
  const std::regex command_line(R"(^  ([a-z][a-z-]*) +(calib \1( .*)?)$)");
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_match(line, m, command_line)) commands[m[1]] = m[2];
  }
  return commands;
}

// Every --flag a text names ("--noplots" as plots when `known` has it).
std::set<std::string> Mentioned(const std::string& text, const std::map<std::string, std::string>& known) {
  std::set<std::string> flags;
  const std::regex mention(R"(--([a-z][a-z_0-9]*))");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), mention); it != std::sregex_iterator(); ++it) {
    std::string f = (*it)[1];
    if (f == "help") continue;
    if (!known.count(f) && f.rfind("no", 0) == 0 && known.count(f.substr(2))) f = f.substr(2);
    flags.insert(f);
  }
  return flags;
}

// Every flag the program defines (DEFINE_* in calib/cli/), from the source.
std::set<std::string> DefinedFlags() {
  std::set<std::string> flags;
  const std::regex define(R"(DEFINE_[a-z0-9]+\(\s*([a-z_0-9]+),)");
  for (const auto& e : std::filesystem::directory_iterator(test::Source("calib/cli"))) {
    const std::string text = test::ReadText(e.path());
    for (auto it = std::sregex_iterator(text.begin(), text.end(), define); it != std::sregex_iterator(); ++it) {
      flags.insert((*it)[1]);
    }
  }
  return flags;
}

// `calib CMD --flag=VALUE` alone, in a scratch folder (nothing it could write lands elsewhere).
Output Probe(const std::filesystem::path& dir,
             const std::string& command,
             const std::string& flag,
             const std::string& value) {
  return test::RunShell("cd " + dir.string() + " && " + CALIB_BINARY + " " + command + " '--" + flag + "=" + value +
                        "'");
}

bool Refused(const Output& o, const std::string& command, const std::string& flag) {
  return o.text.find("unknown flag --" + flag + ";") != std::string::npos ||
         o.text.find("--" + flag + " is not a flag of " + command) != std::string::npos;
}

TEST(CliHelp, EveryCommandIsListedWithItsOwnUsageLine) {
  const std::map<std::string, std::string> commands = ListedCommands();
  ASSERT_GE(commands.size(), 10u);
  for (const auto& [command, usage] : commands) {
    EXPECT_EQ(HelpOf(command).usage, usage) << command;
  }
}

TEST(CliHelp, TheFlagsAHelpDocumentsAreExactlyThoseTheCommandTakes) {
  const auto dir = test::ScratchDir("probe");
  const std::map<std::string, std::string> commands = ListedCommands();
  std::set<std::string> universe = DefinedFlags();
  ASSERT_GE(universe.size(), 30u);
  std::map<std::string, Help> helps;
  for (const auto& [command, usage] : commands) {
    helps[command] = HelpOf(command);
    for (const auto& [flag, value] : helps[command].flags) universe.insert(flag);
  }
  universe.insert("no_such_flag");
  for (const auto& [command, help] : helps) {
    for (const std::string& flag : universe) {
      const auto documented = help.flags.find(flag);
      const bool is_documented = documented != help.flags.end();
      const Output o = Probe(dir, command, flag, is_documented ? documented->second : "1");
      EXPECT_EQ(o.code, 2) << command << " --" << flag << ": " << o.text;
      if (is_documented) {
        EXPECT_FALSE(Refused(o, command, flag)) << command << " --help documents --" << flag << ": " << o.text;
      } else {
        EXPECT_TRUE(Refused(o, command, flag))
            << command << " takes --" << flag << " but its --help does not document it: " << o.text;
      }
    }
    EXPECT_TRUE(std::filesystem::is_empty(dir)) << command << " wrote into " << dir;
  }
}

TEST(CliHelp, EveryFlagAHelpNamesIsOneTheCommandTakes) {
  for (const auto& [command, usage] : ListedCommands()) {
    const Help help = HelpOf(command);
    for (const std::string& flag : Mentioned(help.text, help.flags)) {
      EXPECT_TRUE(help.flags.count(flag))
          << "calib " << command << " --help names --" << flag << ", which the command does not take";
    }
  }
}

// The flags a command cannot run without, as its usage error names them
// ("missing --out DIR ..."), are in its usage line.
TEST(CliHelp, TheUsageLineNamesTheFlagsTheCommandNeeds) {
  const auto dir = test::ScratchDir("needs");
  for (const auto& [command, usage] : ListedCommands()) {
    const Output o = test::RunShell("cd " + dir.string() + " && " + CALIB_BINARY + " " + command);
    EXPECT_EQ(o.code, 2) << command << ": " << o.text;
    EXPECT_NE(o.text.find("error: calib " + command + ": "), std::string::npos) << o.text;
    EXPECT_NE(o.text.find("usage: " + usage), std::string::npos) << o.text;
    const size_t missing = o.text.find("missing ");
    if (missing == std::string::npos) continue;
    const std::string line = o.text.substr(missing, o.text.find('\n', missing) - missing);
    const std::regex flag(R"(--([a-z_0-9]+))");
    int named = 0;
    for (auto it = std::sregex_iterator(line.begin(), line.end(), flag); it != std::sregex_iterator(); ++it, ++named) {
      EXPECT_NE(usage.find("--" + (*it)[1].str() + " "), std::string::npos)
          << command << " needs --" << (*it)[1] << " but its usage line does not name it: " << usage;
    }
    EXPECT_GE(named, 1) << line;
  }
}

}  // namespace
}  // namespace calib
