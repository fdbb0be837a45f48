#include "datasets/dataset.h"

#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "models/base/errors.h"
#include "models/base/registry.h"

namespace calib {
namespace {

Registry<DatasetLoader> g_loaders("dataset kind");

}  // namespace

Dataset InMemoryDataset(std::string name, std::shared_ptr<const ProblemBuilder> builder) {
  Dataset d;
  d.spec.name = std::move(name);
  d.spec.kind = builder->kind();
  d.builder = std::move(builder);
  return d;
}

bool RegisterDatasetKind(const std::string& kind, DatasetLoader loader) {
  return g_loaders.Add(kind, std::move(loader));
}

std::vector<std::string> RegisteredKinds() { return g_loaders.Names(); }

void CheckKnownKind(const std::string& kind, const std::string& where) {
  if (g_loaders.Find(kind)) return;
  std::string known;
  for (const std::string& k : RegisteredKinds()) known += (known.empty() ? "" : ", ") + k;
  throw InputError(where + ": unknown kind '" + kind + "' (known kinds: " + known + ")");
}

Dataset LoadDataset(const DatasetSpec& spec, const RobotModel& model, Reporter& reporter) {
  CheckKnownKind(spec.kind, spec.path.string() + ": dataset '" + spec.name + "'");
  Dataset d = (*g_loaders.Find(spec.kind))(spec, model, reporter);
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

void ReadBackDatasets(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    if (it.depth() > 1) it.disable_recursion_pending();
    if (it->is_regular_file() && it->path().filename() == "dataset.json") files.push_back(it->path());
  }
  for (const fs::path& file : files) {
    try {
      const nlohmann::json meta = ReadJsonFile(file);
      if (!meta.is_object() || !meta.contains("robot") || !meta["robot"].is_string() || !meta.contains("kind") ||
          !meta["kind"].is_string()) {
        continue;
      }
      RobotModel model = LoadRobotModel(file.parent_path() / meta["robot"].get<std::string>());
      if (meta.contains("setup_frames")) {  // what a job adds under "frames"
        JsonObject frames(meta, file.string(), "");
        AddFrames(frames, "setup_frames", &model);
        std::string error;
        if (!model.Finalize(&error)) frames.Fail("setup_frames", error);
      }
      DatasetSpec spec;
      spec.name = "check";
      spec.path = file;
      spec.kind = meta["kind"].get<std::string>();
      LoadDataset(spec, model, SilentReporter());
    } catch (const InputError& e) {
      throw InputError(std::string("the simulated dataset would not load (") + e.what() +
                              "): nothing was written; change what the message names");
    }
  }
}

}  // namespace calib
