// A dataset as the engine sees it: the kind's problem builder with its typed
// samples and noise, and what the dataset side adds: the file's metadata, the
// simulated true robot and held-out configurations (when the data were
// simulated), and how to write a subset of the samples back as files. Loaders
// register themselves by the kind name used in job files; a new kind adds a
// folder with its loader and touches nothing else.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "models/base/reporter.h"
#include "models/robot_model.h"
#include "problems/losses.h"
#include "problems/problem_builder.h"

namespace calib {

// What a job says about one dataset.
struct DatasetSpec {
  std::string name;               // label in results
  std::string kind;               // registered kind, e.g. "skin_touch"
  std::filesystem::path path;     // dataset metadata file
  std::optional<double> sigma_m;  // noise stated by the job [m]; overrides the dataset's
  LossOptions loss;               // robust loss for this dataset's blocks
  // Errors in variables: every sample's recorded angles corrected by
  // unknowns of its own with the encoder noise as their prior.
  bool joint_corrections = false;
  std::optional<double> encoder_sigma_rad;  // stated by the job; overrides the dataset's
  std::string entry;                        // where the job gives it ("job.json: datasets[0]"), for errors
};

// Where on the sensor a sample was taken, for its residual by region: a name
// ("l_forearm_lower 2/5": the patch and its stretch along its length) and
// the local axes the residual is split along (along the patch, its normal).
struct SampleRegion {
  std::string name;
  Eigen::Vector3d along = Eigen::Vector3d::UnitX();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

struct Dataset {
  DatasetSpec spec;
  std::shared_ptr<const ProblemBuilder> builder;
  nlohmann::json metadata = nlohmann::json::object();  // the metadata file, for result.json
  std::shared_ptr<const RobotModel> truth;             // simulated true robot, or null
  ParameterValues own_truth;                           // true values of the builder's own blocks, if known
  std::vector<std::vector<double>> held_out;           // configurations (all variables) to compare with the truth
  bool reads_encoder_noise = false;                    // the kind uses encoder_sigma_rad / joint_corrections
  double encoder_sigma_rad = 0;                        // the recorded angles' stated noise (0: none stated)
  std::vector<SampleRegion> sample_regions;            // per sample, when the kind knows its regions (else empty)
  // Writes the samples at `indices` as a dataset of this kind into `dir`
  // (unset for data made in memory).
  std::function<void(const RobotModel& model,
                     const std::vector<int>& indices,
                     const std::filesystem::path& dir,
                     const std::string& description)>
      write_subset;
};

// A dataset made in memory (tests, benches, studies): no file behind it.
Dataset InMemoryDataset(std::string name, std::shared_ptr<const ProblemBuilder> builder);

using DatasetLoader = std::function<Dataset(const DatasetSpec& spec, const RobotModel& model, Reporter& reporter)>;

// Registration by kind name; returns true so that it can initialise a static
// in the kind's own file (the libraries are linked whole, see CMakeLists.txt).
bool RegisterDatasetKind(const std::string& kind, DatasetLoader loader);
// Loads through the registered loader; throws InputError for an unknown kind
// (naming the known ones) or bad data.
Dataset LoadDataset(const DatasetSpec& spec, const RobotModel& model, Reporter& reporter);
std::vector<std::string> RegisteredKinds();
// InputError naming `where` ("job.json: datasets[0].kind") unless `kind` is registered.
void CheckKnownKind(const std::string& kind, const std::string& where);

// What a simulation wrote into `dir` (its dataset.json and those one folder
// down), read back by the readers a job uses, with the robot each names and
// its setup_frames: InputError when they refuse it, so that a writer keeps
// the readers' rules (names, ranges, stated noise) before its output moves
// into place.
void ReadBackDatasets(const std::filesystem::path& dir);

}  // namespace calib
