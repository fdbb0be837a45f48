// libFuzzer target: a job file (beside a valid robot and datasets). A bad job
// must end in InputError; anything else (a crash, a sanitizer report, another
// exception escaping) is a finding.
#include <cstddef>
#include <cstdint>

#include "calib/engine/job.h"
#include "models/base/errors.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path file = calib::fuzz::WriteInput("fuzzed_job.json", data, size);
  try {
    calib::CalibrationProblem problem = calib::LoadJob(file, calib::SilentReporter());
  } catch (const calib::InputError&) {
  }
  return 0;
}
