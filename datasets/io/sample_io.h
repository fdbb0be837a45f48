// Shared parts of sample datasets on disk: the joint-angle and weight columns of
// sample CSVs, and the metadata fields every dataset kind has (robot, noise,
// samples, truth, held-out set).
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "datasets/dataset.h"
#include "datasets/io/csv.h"
#include "datasets/io/json_reader.h"
#include "models/base/reporter.h"
#include "models/robot_model.h"
#include "problems/noise_model.h"

namespace calib {

struct JointRows {
  std::vector<std::vector<double>> q;  // every model variable [rad]; absent columns are 0
  std::vector<double> weight;          // 1 without a weight column
  std::vector<int> line;
};

// Joint columns must be model variables within their limits; `required` must
// be present; besides them only `data_columns` (read by the caller) and
// `weight` may appear.
JointRows ReadJointRows(const CsvTable& table,
                        const RobotModel& model,
                        const std::vector<int>& required,
                        const std::vector<std::string>& data_columns);

std::vector<std::string> JointHeader(const RobotModel& model);
void AppendJointCells(const std::vector<double>& q, std::vector<std::string>* row);
std::string FormatNumber(double x, const char* format = "%.10f");
// Sets meta[key] = sigma when an instrument could state it (at least
// plausible::kMinSigma, what the readers take); a noise-free simulation
// states none, and an earlier meta[key] is removed.
void PutStatedSigma(nlohmann::json* meta, const std::string& key, double sigma);

struct DatasetCommon {
  std::filesystem::path file;        // the metadata file
  std::filesystem::path robot_file;  // informational (may be empty)
  std::filesystem::path samples_file;
  std::filesystem::path held_out_file;     // may be empty
  std::filesystem::path truth_file;        // may be empty
  std::optional<double> position_sigma_m;  // stated noise per axis [m]
  nlohmann::json metadata;
};

// Reads the common keys of `meta` (kind, description, robot, samples,
// position_sigma_m, truth, held_out, simulation); the caller reads its own and
// calls meta.Finish().
DatasetCommon ReadDatasetCommon(JsonObject& meta, const std::string& expected_kind);

// Writes the common keys back (paths relative to the metadata's folder).
void WriteDatasetCommon(const DatasetCommon& common, const std::filesystem::path& dir, nlohmann::json* meta);

// dir/dataset.json of a subset: the kind's own keys in `meta`, the common keys
// of the original (truth and held-out set referenced where they are), and
// `description`.
void WriteSubsetMetadata(const DatasetCommon& common,
                         const std::filesystem::path& dir,
                         nlohmann::json meta,
                         const std::string& description);

// The noise of a dataset's points: the job's sigma_m, else the dataset's
// position_sigma_m, else unstated (with a warning: residuals in metres,
// covariances scaled by the fitted variance).
NoiseModel ChooseNoise(const DatasetSpec& spec, const DatasetCommon& common, Reporter& reporter);

// The simulated true robot of `common` (null without one); it must have the
// same joints as `model`.
std::shared_ptr<const RobotModel> LoadTruth(const DatasetCommon& common, const RobotModel& model);

// What every kind's loader fills alike from its loaded file `ds` (a struct
// with `common` (DatasetCommon) and `held_out` (samples with `q`)): the
// builder, the file's metadata and simulated truth, the held-out
// configurations, and the subset writer write(*ds, model, indices, dir,
// description).
template <class Loaded, class WriteSubset>
Dataset LoadedDataset(std::shared_ptr<const Loaded> ds,
                      const RobotModel& model,
                      std::shared_ptr<const ProblemBuilder> builder,
                      WriteSubset write) {
  Dataset d;
  d.builder = std::move(builder);
  d.metadata = ds->common.metadata;
  d.truth = LoadTruth(ds->common, model);
  for (const auto& s : ds->held_out) d.held_out.push_back(s.q);
  d.write_subset = [ds, write](const RobotModel& m,
                               const std::vector<int>& indices,
                               const std::filesystem::path& dir,
                               const std::string& description) { write(*ds, m, indices, dir, description); };
  return d;
}

// The samples at `indices`, in that order.
template <typename Sample>
std::vector<Sample> Pick(const std::vector<Sample>& samples, const std::vector<int>& indices) {
  std::vector<Sample> out;
  for (int i : indices) out.push_back(samples[i]);
  return out;
}

}  // namespace calib
