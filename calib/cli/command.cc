#include "calib/cli/command.h"

#include <stdexcept>

namespace calib::cli {
namespace {

std::map<std::string, Command>& Registry() {
  static std::map<std::string, Command> registry;
  return registry;
}

}  // namespace

bool RegisterCommand(const std::string& name, Command command) {
  if (!Registry().emplace(name, std::move(command)).second) {
    throw std::logic_error("calib command '" + name + "' is registered twice");
  }
  return true;
}

const std::map<std::string, Command>& Commands() { return Registry(); }

}  // namespace calib::cli
