#include "datasets/scenario.h"

#include <map>

namespace calib {
namespace {

std::map<std::string, Scenario>& Registry() {
  static std::map<std::string, Scenario> registry;
  return registry;
}

}  // namespace

bool RegisterScenario(const std::string& name, Scenario scenario) {
  Registry()[name] = std::move(scenario);
  return true;
}

const Scenario* FindScenario(const std::string& name) {
  auto it = Registry().find(name);
  return it == Registry().end() ? nullptr : &it->second;
}

std::vector<std::string> RegisteredScenarios() {
  std::vector<std::string> names;
  for (const auto& [name, s] : Registry()) names.push_back(name);
  return names;
}

}  // namespace calib
