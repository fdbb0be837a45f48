#include "calib/cli/run_extension.h"

#include <stdexcept>

#include "models/base/registry.h"

namespace calib::cli {
namespace {

Registry<RunExtension> g_extensions("run extension of job block");

}  // namespace

bool RegisterRunExtension(RunExtension extension) {
  const std::string block = extension.block;
  if (!extension.before_fit) throw std::logic_error("run extension of job block '" + block + "' has no before_fit");
  const std::function<void()> register_block = extension.register_block;
  g_extensions.Add(block, std::move(extension));  // a second one throws before its block registers
  if (register_block) register_block();
  return true;
}

std::vector<AfterFit> PrepareRunExtensions(const calib::CalibrationProblem& job) {
  std::vector<AfterFit> steps;
  for (const auto& [block, extension] : g_extensions.Entries()) {
    if (AfterFit step = extension.before_fit(job)) steps.push_back(std::move(step));
  }
  return steps;
}

}  // namespace calib::cli
