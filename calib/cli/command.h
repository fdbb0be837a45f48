// The `calib` commands: each lives in a file of its own under calib/cli/ and
// registers itself here by name from a static initialiser, so that adding a
// command touches no central list; main.cc dispatches through this registry.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "models/base/registry.h"

namespace calib::cli {

// What a command must be given: how many positional arguments (`what` they
// are, for the error) and the flags it cannot run without.
struct Arguments {
  size_t min = 0;
  size_t max = 0;  // above 1000: no limit ("N or more")
  const char* what = "files";
  // The string flags it cannot run without (empty: missing), as the error
  // names them: "--flag", perhaps followed by a note ("--points (or --targets)").
  // By name, not FLAGS_name: a command may register before gflags makes the flag.
  std::vector<const char*> required;
};

struct Command {
  const char* usage;               // `calib NAME ARGS [flags]`, one line of `calib --help`
  const char* summary;             // what `calib NAME --help` says the command does
  std::vector<const char*> flags;  // the flags it takes, in the order its --help lists them
  // Runs on the positional arguments (the flags are set); returns the exit code.
  int (*run)(const std::vector<std::string>& args);
  // Checked before `run` (a usage error, exit 2, when they are off); none: `run` checks them itself.
  std::optional<Arguments> arguments;
  // What a shared flag means for this command, where its own description
  // (written for every command that takes it) says less: flag, text.
  std::vector<std::pair<const char*, const char*>> flag_help = {};
};

// Registers `command` as `name` (a second registration of a name is a
// programming error: std::logic_error). Returns true, so that it can
// initialise a static in the command's own file.
bool RegisterCommand(const std::string& name, Command command);

// Every registered command by name (the order `calib --help` lists them in).
const Registry<Command>& Commands();

}  // namespace calib::cli
