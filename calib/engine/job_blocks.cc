#include "calib/engine/job_blocks.h"

#include <map>
#include <mutex>
#include <stdexcept>

#include "datasets/io/json_reader.h"

namespace calib {
namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, JobBlockCheck> checks;
};

Registry& Blocks() {
  static Registry registry;
  return registry;
}

}  // namespace

void RegisterJobBlock(const std::string& key, JobBlockCheck check) {
  Registry& r = Blocks();
  std::lock_guard<std::mutex> lock(r.mutex);
  if (!r.checks.emplace(key, std::move(check)).second) {
    throw std::logic_error("job block '" + key + "' is registered twice");
  }
}

std::vector<std::string> RegisteredJobBlocks() {
  Registry& r = Blocks();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> keys;
  for (const auto& [key, check] : r.checks) keys.push_back(key);
  return keys;
}

void CheckJobBlocks(const CalibrationProblem& problem, const nlohmann::json& job) {
  std::map<std::string, JobBlockCheck> checks;
  {
    Registry& r = Blocks();
    std::lock_guard<std::mutex> lock(r.mutex);
    checks = r.checks;
  }
  for (const auto& [key, check] : checks) {
    if (job.is_object() && job.contains(key)) check(problem, job.at(key));
  }
}

nlohmann::json JobBlock(const CalibrationProblem& problem, const std::string& key) {
  if (problem.file.empty()) return nullptr;
  const nlohmann::json job = ReadJsonFile(problem.file);
  return job.is_object() && job.contains(key) ? job.at(key) : nlohmann::json(nullptr);
}

}  // namespace calib
