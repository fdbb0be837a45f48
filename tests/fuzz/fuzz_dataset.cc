// libFuzzer target: a dataset of any kind. The first byte picks the kind and
// whether the fuzzed bytes are its metadata (dataset.json) or its samples CSV;
// the other file is the corpus's valid one. Loading must end in a dataset or
// in InputError.
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

#include "datasets/dataset.h"
#include "datasets/io/robot_io.h"
#include "models/base/errors.h"
#include "tests/fuzz/fuzz_common.h"

namespace {

struct Kind {
  const char* name;
  const char* meta;  // the valid metadata file in tests/bad_inputs/common
  const char* csv;
};
constexpr Kind kKinds[] = {{"position", "position.json", "position.csv"},
                           {"skin_touch", "skin.json", "skin.csv"},
                           {"closed_loop", "closed.json", "closed.csv"},
                           {"planar", "planar.json", "planar.csv"},
                           {"camera_arm", "camera.json", "camera.csv"}};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const calib::RobotModel model = calib::LoadRobotModel(calib::fuzz::WorkDir() / "robot.json");
  if (size == 0) return 0;
  const Kind& kind = kKinds[(data[0] >> 1) % 5];
  const bool fuzz_meta = data[0] & 1;
  calib::DatasetSpec spec;
  spec.kind = kind.name;
  spec.name = "fuzzed";
  if (fuzz_meta) {
    spec.path = calib::fuzz::WriteInput(std::string("fuzzed_") + kind.meta, data + 1, size - 1);
  } else {
    // The valid metadata, pointing at the fuzzed CSV.
    std::ifstream in(calib::fuzz::WorkDir() / kind.meta);
    std::string meta((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string from = std::string("\"") + kind.csv + "\"";
    meta.replace(meta.find(from), from.size(), "\"fuzzed.csv\"");
    const std::string meta_name = std::string("fuzzed_meta_") + kind.meta;
    std::ofstream(calib::fuzz::WorkDir() / meta_name) << meta;
    calib::fuzz::WriteInput("fuzzed.csv", data + 1, size - 1);
    spec.path = calib::fuzz::WorkDir() / meta_name;
  }
  try {
    calib::Dataset d = calib::LoadDataset(spec, model, calib::SilentReporter());
  } catch (const calib::InputError&) {
  }
  return 0;
}
