#include "calib/engine/job_blocks.h"

#include "datasets/io/json_reader.h"
#include "models/base/registry.h"

namespace calib {
namespace {

Registry<JobBlockCheck> g_blocks("job block");

}  // namespace

void RegisterJobBlock(const std::string& key, JobBlockCheck check) { g_blocks.Add(key, std::move(check)); }

std::vector<std::string> RegisteredJobBlocks() { return g_blocks.Names(); }

// On a copy of the checks: a check may load what registers further blocks.
void CheckJobBlocks(const CalibrationProblem& problem, const nlohmann::json& job) {
  for (const auto& [key, check] : g_blocks.Entries()) {
    if (job.is_object() && job.contains(key)) check(problem, job.at(key));
  }
}

nlohmann::json JobBlock(const CalibrationProblem& problem, const std::string& key) {
  if (problem.file.empty()) return nullptr;
  const nlohmann::json job = ReadJsonFile(problem.file);
  return job.is_object() && job.contains(key) ? job.at(key) : nlohmann::json(nullptr);
}

}  // namespace calib
