// The `calib` commands: each lives in a file of its own under calib/cli/ and
// registers itself here by name from a static initialiser, so that adding a
// command touches no central list; main.cc dispatches through this registry.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace calib::cli {

struct Command {
  const char* usage;               // `calib NAME ARGS [flags]`, one line of `calib --help`
  const char* summary;             // what `calib NAME --help` says the command does
  std::vector<const char*> flags;  // the flags it takes, in the order its --help lists them
  // Runs on the positional arguments (the flags are set); returns the exit code.
  int (*run)(const std::vector<std::string>& args);
};

// Registers `command` as `name` (a second registration of a name is a
// programming error: std::logic_error). Returns true, so that it can
// initialise a static in the command's own file.
bool RegisterCommand(const std::string& name, Command command);

// Every registered command by name (the order `calib --help` lists them in).
const std::map<std::string, Command>& Commands();

}  // namespace calib::cli
