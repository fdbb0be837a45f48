#include "datasets/dataset.h"

#include <map>

#include "models/base/errors.h"

namespace calib {
namespace {

std::map<std::string, DatasetLoader>& Registry() {
  static std::map<std::string, DatasetLoader> registry;
  return registry;
}

}  // namespace

Dataset InMemoryDataset(std::string name, std::shared_ptr<const ProblemBuilder> builder) {
  Dataset d;
  d.spec.name = std::move(name);
  d.spec.kind = builder->kind();
  d.builder = std::move(builder);
  return d;
}

bool RegisterDatasetKind(const std::string& kind, DatasetLoader loader) {
  Registry()[kind] = std::move(loader);
  return true;
}

std::vector<std::string> RegisteredKinds() {
  std::vector<std::string> kinds;
  for (const auto& [kind, loader] : Registry()) kinds.push_back(kind);
  return kinds;
}

void CheckKnownKind(const std::string& kind, const std::string& where) {
  if (Registry().count(kind)) return;
  std::string known;
  for (const std::string& k : RegisteredKinds()) known += (known.empty() ? "" : ", ") + k;
  throw InputError(where + ": unknown kind '" + kind + "' (known kinds: " + known + ")");
}

Dataset LoadDataset(const DatasetSpec& spec, const RobotModel& model, Reporter& reporter) {
  CheckKnownKind(spec.kind, spec.path.string() + ": dataset '" + spec.name + "'");
  auto it = Registry().find(spec.kind);
  Dataset d = it->second(spec, model, reporter);
  if ((spec.joint_corrections || spec.encoder_sigma_rad) && !d.reads_encoder_noise) {
    const std::string key = spec.joint_corrections ? "joint_corrections" : "encoder_sigma_rad";
    throw InputError((spec.entry.empty() ? spec.path.string() : spec.entry + "." + key) + ": dataset '" + spec.name +
                     "': kind '" + spec.kind +
                     "' does not model errors in the joint angles (joint_corrections and encoder_sigma_rad "
                     "apply to skin_touch)");
  }
  d.spec = spec;
  return d;
}

}  // namespace calib
