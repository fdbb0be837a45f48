#include "calib/cli/cli_util.h"

#include <gflags/gflags.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>

#include "calib/cli/cli_flags.h"
#include "datasets/io/csv.h"
#include "models/base/errors.h"

namespace calib::cli {

bool Quiet() { return FLAGS_quiet; }

void StderrReporter::Progress(const std::string& line) {
  if (!Quiet()) std::fprintf(stderr, "%s\n", line.c_str());
}

void StderrReporter::Warning(const std::string& text) {
  if (!Quiet()) std::fprintf(stderr, "%s\n", text.c_str());
}

void PrintNotes(const std::vector<std::string>& notes) {
  if (Quiet()) return;
  for (const std::string& n : notes) std::fprintf(stderr, "note: %s\n", n.c_str());
}

void PrintDetail(const std::string& line) {
  if (!Quiet()) std::printf("%s\n", line.c_str());
}

void PrintError(const std::string& text) { std::fprintf(stderr, "%s\n", text.c_str()); }

namespace {

// "calib NAME" of a usage line.
std::string CommandOf(const char* usage) {
  const std::string u = usage;
  const size_t second = u.find(' ', u.find(' ') + 1);
  return u.substr(0, second);
}

// 'a', 'b' (or "none").
std::string Quoted(const std::vector<std::string>& args) {
  std::string given;
  for (const std::string& a : args) given += (given.empty() ? "'" : ", '") + a + "'";
  return given.empty() ? "none" : given;
}

}  // namespace

int UsageError(const std::string& problem, const char* usage) {
  std::fprintf(stderr, "error: %s: %s\nusage: %s\n", CommandOf(usage).c_str(), problem.c_str(), usage);
  return 2;
}

std::string ArgumentProblem(const std::vector<std::string>& args, const Arguments& expected) {
  const auto& [min, max, what, required] = expected;
  std::string missing;
  for (const char* label : required) {
    const std::string flag = label;
    const std::string name = flag.substr(2, flag.find(' ') - 2);
    if (gflags::GetCommandLineFlagInfoOrDie(name.c_str()).current_value.empty()) {
      missing += (missing.empty() ? "" : ", ") + flag;
    }
  }
  std::string problem = missing.empty() ? "" : "missing " + missing;
  if (args.size() < min || args.size() > max) {
    const std::string count = max == 0     ? "no"
                              : min == max ? std::to_string(min)
                              : max > 1000 ? std::to_string(min) + " or more"
                                           : std::to_string(min) + " to " + std::to_string(max);
    problem += (problem.empty() ? "" : "; ") + ("expected " + count + " " + what + ", got ") +
               std::to_string(args.size()) + (args.empty() ? "" : ": " + Quoted(args));
  }
  return problem;
}

bool Given(const char* flag) { return !gflags::GetCommandLineFlagInfoOrDie(flag).is_default; }

void RequireRange(const char* flag, double value, double lo, double hi, const char* unit) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    char msg[200];
    std::snprintf(msg,
                  sizeof msg,
                  "--%s: expected a number in [%.10g, %.10g]%s%s, got %.10g",
                  flag,
                  lo,
                  hi,
                  *unit ? " " : "",
                  unit,
                  value);
    throw calib::InputError(msg);
  }
}

std::string BundledRobot(const std::filesystem::path& relative) {
  for (const char* root_dir : {CALIB_SOURCE_DIR, CALIB_DATA_DIR}) {
    const std::filesystem::path root(root_dir);
    std::error_code ec;
    if (std::filesystem::is_regular_file(root / relative, ec)) return (root / relative).string();
  }
  throw calib::InputError("the default robot " + relative.string() + " is in neither " + CALIB_SOURCE_DIR + " nor " +
                          CALIB_DATA_DIR + ": give one with --robot FILE");
}

namespace {

// One `--flag`, `--flag=value` or `--noflag` of the command line, its name
// checked against the command's flags.
struct FlagArgument {
  std::string flag;
  std::string value;
  bool has_value = false;
  bool negated = false;  // --noflag
};

// A flag `name` does not take: which commands do, if any.
std::string NotAFlagOf(const std::string& name, const std::string& flag) {
  std::string others;
  for (const auto& [other, command] : Commands().Entries()) {
    for (const char* f : command.flags) {
      if (flag == f) others += (others.empty() ? "" : ", ") + other;
    }
  }
  const std::string what = others.empty() ? "unknown flag --" + flag
                                          : "--" + flag + " is not a flag of " + name + " (" + others + " takes it)";
  return what + "; see calib " + name + " --help";
}

FlagArgument SplitFlag(const std::string& name, const Command& command, const std::string& arg) {
  FlagArgument a;
  a.flag = arg.substr(2);
  const size_t eq = a.flag.find('=');
  a.has_value = eq != std::string::npos;
  if (a.has_value) {
    a.value = a.flag.substr(eq + 1);
    a.flag = a.flag.substr(0, eq);
  }
  const auto known = [&](const std::string& f) {
    return std::any_of(command.flags.begin(), command.flags.end(), [&](const char* c) { return f == c; });
  };
  if (!known(a.flag) && a.flag.rfind("no", 0) == 0 && known(a.flag.substr(2))) {
    a.flag = a.flag.substr(2);
    a.negated = true;
  }
  if (!known(a.flag)) throw calib::InputError(NotAFlagOf(name, a.flag));
  return a;
}

// Numbers as the readers take them everywhere: plain decimals, no blanks, no
// hex (gflags alone takes "0x10" and " 5"); then gflags' own check of the value.
void SetFlag(const std::string& flag, const std::string& value) {
  const std::string type = gflags::GetCommandLineFlagInfoOrDie(flag.c_str()).type;
  double number = 0;
  long long integer = 0;
  const bool bad_number = (type == "double" && !calib::ParseDecimal(value, &number)) ||
                          ((type == "int32" || type == "int64" || type == "uint32" || type == "uint64") &&
                           !calib::ParseInteger(value, LLONG_MIN, LLONG_MAX, &integer));
  if (bad_number) {
    throw calib::InputError("--" + flag + ": invalid value '" + value + "' (expected " +
                            (type == "double" ? "a plain decimal number" : "a whole number in decimal digits") + ")");
  }
  if (gflags::SetCommandLineOption(flag.c_str(), value.c_str()).empty()) {
    throw calib::InputError("--" + flag + ": invalid value '" + value + "' (expected " + type + ")");
  }
}

}  // namespace

std::vector<std::string> ParseFlags(const std::string& name, const Command& command, int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0 || arg == "--") {
      args.push_back(arg);
      continue;
    }
    FlagArgument a = SplitFlag(name, command, arg);
    const bool is_bool = gflags::GetCommandLineFlagInfoOrDie(a.flag.c_str()).type == "bool";
    if (a.negated) {
      if (!is_bool || a.has_value) throw calib::InputError("--no" + a.flag + ": only boolean flags can be negated");
      a.value = "false";
    } else if (!a.has_value) {
      if (is_bool) {
        a.value = "true";
      } else if (i + 1 < argc) {
        a.value = argv[++i];
      } else {
        throw calib::InputError("--" + a.flag + ": missing value (the last argument; a value follows the flag)");
      }
    }
    SetFlag(a.flag, a.value);
  }
  return args;
}

}  // namespace calib::cli
