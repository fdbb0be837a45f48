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

// --quiet: the console shows only errors and a command's final lines (its
// result and the "wrote ..." line); progress, warnings, notes and detail
// lines are left out (the warnings stay in the files the command writes).
bool Quiet();

// Progress and warnings on stderr, both left out with --quiet.
class StderrReporter : public calib::Reporter {
 public:
  void Progress(const std::string& line) override;
  void Warning(const std::string& text) override;
};

// An output's notes (an earlier output replaced, ...), "note: ..." on stderr
// unless --quiet.
void PrintNotes(const std::vector<std::string>& notes);

// A line of a command's result that is not one of its final lines (per-frame
// accuracy, a table the files hold too): on stdout unless --quiet.
void PrintDetail(const std::string& line);

// An error that does not end the command at once (an implausible result):
// on stderr, --quiet or not.
void PrintError(const std::string& text);

// How a usage error names a missing --out folder.
inline constexpr const char* kOutFolder = "--out DIR (the output folder)";

// Arguments a command cannot run with: "error: calib NAME: " and the
// problem, the usage, exit 2.
int UsageError(const std::string& problem, const char* usage);

// What is wrong with a command's arguments (empty: nothing): the flags it
// needs ("missing --out DIR (the output folder)"), then the number of
// positional arguments, expected and given, naming them.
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
