#include "problems/problem_builder.h"

#include <map>

#include "datasets/io/json_reader.h"

namespace calib {
namespace {

std::map<std::string, BuilderFactory>& Registry() {
  static std::map<std::string, BuilderFactory> registry;
  return registry;
}

}  // namespace

bool RegisterBuilder(const std::string& kind, BuilderFactory factory) {
  Registry()[kind] = std::move(factory);
  return true;
}

std::vector<std::string> RegisteredKinds() {
  std::vector<std::string> kinds;
  for (const auto& [kind, factory] : Registry()) kinds.push_back(kind);
  return kinds;
}

std::unique_ptr<ProblemBuilder> MakeBuilder(const DatasetSpec& spec, const RobotModel& model) {
  auto it = Registry().find(spec.kind);
  if (it == Registry().end()) {
    std::string known;
    for (const std::string& k : RegisteredKinds()) known += (known.empty() ? "" : ", ") + k;
    throw InputError("dataset '" + spec.name + "': unknown kind '" + spec.kind +
                     "' (known kinds: " + known + ")");
  }
  return it->second(spec, model);
}

}  // namespace calib
