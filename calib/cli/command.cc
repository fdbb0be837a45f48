#include "calib/cli/command.h"

#include <utility>

namespace calib::cli {
namespace {

Registry<Command> g_commands("calib command");

}  // namespace

bool RegisterCommand(const std::string& name, Command command) { return g_commands.Add(name, std::move(command)); }

const Registry<Command>& Commands() { return g_commands; }

}  // namespace calib::cli
