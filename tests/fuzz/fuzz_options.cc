// libFuzzer target: the option files (calib simulate --options for the
// tracker and planar scenarios, the "plan" block of a plan file, calib bench
// --settings). The first byte picks which; the rest is the file's text. Reading
// must end in options or in InputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "calib/analysis/plan.h"
#include "calib/engine/bench_settings.h"
#include "calib/engine/job.h"
#include "datasets/io/json_reader.h"
#include "datasets/planar/planar_simulator.h"
#include "datasets/position/tracker_simulator.h"
#include "models/base/errors.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const calib::CalibrationProblem job =
      calib::LoadJob(calib::fuzz::WorkDir() / "job.json", calib::SilentReporter());
  if (size == 0) return 0;
  const int which = data[0] % 4;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    const nlohmann::json json = calib::ParseJsonText(text, "fuzzed_options.json");
    calib::ScenarioOptions o;
    o.options = json;
    o.options_file = "fuzzed_options.json";
    switch (which) {
      case 0:
        calib::TrackerScenario::FromOptions(o);
        break;
      case 1:
        calib::PlanarScenario::FromOptions(o);
        break;
      case 2:
        calib::ReadPlanOptions(calib::JsonObject(json, "fuzzed_plan.json", "plan"),
                               calib::fuzz::WorkDir() / "fuzzed_plan.json");
        break;
      default:
        calib::ReadBenchOptions(job, json, "fuzzed_settings.json", "");
        break;
    }
  } catch (const calib::InputError&) {
  }
  return 0;
}
