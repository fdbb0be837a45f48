#include "calib/cli/run_extension.h"

#include <map>
#include <stdexcept>

namespace calib::cli {
namespace {

std::map<std::string, RunExtension>& Registry() {
  static std::map<std::string, RunExtension> registry;
  return registry;
}

}  // namespace

bool RegisterRunExtension(RunExtension extension) {
  const std::string block = extension.block;
  if (!extension.before_fit) throw std::logic_error("run extension of job block '" + block + "' has no before_fit");
  if (Registry().count(block)) throw std::logic_error("run extension of job block '" + block + "' is registered twice");
  if (extension.register_block) extension.register_block();
  Registry().emplace(block, std::move(extension));
  return true;
}

std::vector<AfterFit> PrepareRunExtensions(const calib::CalibrationProblem& job) {
  std::vector<AfterFit> steps;
  for (const auto& [block, extension] : Registry()) {
    if (AfterFit step = extension.before_fit(job)) steps.push_back(std::move(step));
  }
  return steps;
}

}  // namespace calib::cli
