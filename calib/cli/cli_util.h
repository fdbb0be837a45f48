// What the `calib` commands share: progress on stderr, argument and flag
// checks that end in a usage error (exit 2), the robots the program ships,
// and the flag parser main.cc runs before a command.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "calib/cli/command.h"
#include "models/base/reporter.h"

namespace calib::cli {

// Progress on stderr unless --quiet; warnings always.
class StderrReporter : public calib::Reporter {
 public:
  void Progress(const std::string& line) override;
  void Warning(const std::string& text) override;
};

// An output's notes (an earlier output replaced, ...), "note: ..." on stderr.
void PrintNotes(const std::vector<std::string>& notes);

// Arguments a command cannot run with: the message, the usage, exit 2.
int UsageError(const std::string& problem, const char* usage);

// What is wrong with a command's arguments (empty: nothing): the flags it
// needs, then the number of files named.
std::string ArgumentProblem(const std::vector<std::string>& args, const Arguments& expected);

// Whether a flag was given on the command line (rather than left at its default).
bool Given(const char* flag);

// Range check of a numeric flag: finite and in [lo, hi]; InputError naming it.
void RequireRange(const char* flag, double value, double lo, double hi, const char* unit);

// A robot the program ships (`relative` to the source tree's root), wherever
// calib is run from: the source tree it was built from, then the installed copy.
std::string BundledRobot(const std::filesystem::path& relative);

// Sets the command's flags from argv[2..] and returns the positional
// arguments. Unlike gflags' parser, a bad value or an unknown flag is an
// input error (exit 2) rather than an exit(1) from inside the library.
std::vector<std::string> ParseFlags(const std::string& name, const Command& command, int argc, char** argv);

}  // namespace calib::cli
