// Shared parts of sample datasets on disk: the joint-angle and weight columns of
// sample CSVs, and the metadata fields every dataset kind has (robot, noise,
// samples, truth, held-out set).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <functional>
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

// A sample of row r: its angles and weight, the rest for the kind to fill.
template <class Sample>
Sample JointSample(const JointRows& rows, size_t r) {
  Sample s;
  s.q = rows.q[r];
  s.weight = rows.weight[r];
  return s;
}
// Row r's point from columns x, y, z [m], each within the plausible length.
Eigen::Vector3d PointAt(const CsvTable& table, size_t r, int x, int y, int z);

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

// What a loaded dataset has when its samples are rows of a CSV, one sample a
// row (every kind but closed_loop): the common metadata, the samples of the
// samples file and those of the held-out file.
template <class Sample>
struct SampleFiles {
  DatasetCommon common;
  std::vector<Sample> samples;
  std::vector<Sample> held_out;
};

// A reader of a kind's sample files: the samples in one CSV file.
template <class Sample>
using SampleReader = std::function<std::vector<Sample>(const std::filesystem::path& csv)>;

// Reads the metadata file `file` of a dataset of `kind`: the common keys
// (ReadDatasetCommon), then the kind's own with read_own(meta); any other key
// is an error.
template <class ReadOwn>
DatasetCommon ReadDatasetMetadata(const std::filesystem::path& file, const std::string& kind, ReadOwn read_own) {
  const nlohmann::json json = ReadJsonFile(file);
  JsonObject meta(json, file.string(), "");
  DatasetCommon common = ReadDatasetCommon(meta, kind);
  read_own(meta);
  meta.Finish();
  return common;
}

// Reads a dataset of `kind` (a SampleFiles<Sample>): its metadata, the kind's
// own keys with read_own(meta, model, &ds), which checks them against `model`
// and returns the reader of the kind's sample files (a path -> the samples
// in it), then the samples file and the held-out file with that reader.
template <class Loaded, class ReadOwn>
Loaded ReadDatasetFile(const std::filesystem::path& file,
                       const std::string& kind,
                       const RobotModel& model,
                       ReadOwn read_own) {
  Loaded ds;
  SampleReader<typename decltype(ds.samples)::value_type> read_samples;
  ds.common = ReadDatasetMetadata(file, kind, [&](JsonObject& meta) { read_samples = read_own(meta, model, &ds); });
  ds.samples = read_samples(ds.common.samples_file);
  if (!ds.common.held_out_file.empty()) ds.held_out = read_samples(ds.common.held_out_file);
  return ds;
}

// A kind's columns of a samples CSV, between the joint columns and `weight`:
// their names and how a sample fills them.
template <class Sample>
struct SampleColumns {
  std::vector<std::string> names;
  std::function<void(const Sample& s, std::vector<std::string>* row)> cells;
};

// Writes `samples` as CSV: a column per model variable, the kind's `columns`,
// `weight`.
template <class Sample>
void WriteSampleCsv(const std::filesystem::path& file,
                    const RobotModel& model,
                    const SampleColumns<Sample>& columns,
                    const std::vector<Sample>& samples,
                    const std::string& comment) {
  std::vector<std::string> header = JointHeader(model);
  header.insert(header.end(), columns.names.begin(), columns.names.end());
  header.push_back("weight");
  std::vector<std::vector<std::string>> rows;
  for (const Sample& s : samples) {
    std::vector<std::string> row;
    AppendJointCells(s.q, &row);
    columns.cells(s, &row);
    row.push_back(FormatNumber(s.weight, "%g"));
    rows.push_back(std::move(row));
  }
  WriteCsv(file, header, rows, comment);
}

// The samples at `indices`, in that order.
template <typename Sample>
std::vector<Sample> Pick(const std::vector<Sample>& samples, const std::vector<int>& indices) {
  std::vector<Sample> out;
  for (int i : indices) out.push_back(samples[i]);
  return out;
}

// What a loader fills alike for every dataset read from files: the builder,
// the file's metadata and simulated truth.
Dataset FileDataset(const DatasetCommon& common,
                    const RobotModel& model,
                    std::shared_ptr<const ProblemBuilder> builder);

// What the loader of every such kind fills alike from its loaded file `ds`
// (a SampleFiles<Sample>): FileDataset, the held-out configurations, and the
// subset writer: the samples at the indices as dir/samples.csv in the kind's
// `columns`, and dir/dataset.json with the kind's keys `own_keys` ("kind" and
// its own fields) and the common ones.
template <class Loaded, class Sample>
Dataset LoadedDataset(std::shared_ptr<const Loaded> ds,
                      const RobotModel& model,
                      std::shared_ptr<const ProblemBuilder> builder,
                      const nlohmann::json& own_keys,
                      const SampleColumns<Sample>& columns) {
  Dataset d = FileDataset(ds->common, model, std::move(builder));
  for (const auto& s : ds->held_out) d.held_out.push_back(s.q);
  d.write_subset = [ds, own_keys, columns](const RobotModel& m,
                                           const std::vector<int>& indices,
                                           const std::filesystem::path& dir,
                                           const std::string& description) {
    WriteSampleCsv(dir / "samples.csv", m, columns, Pick(ds->samples, indices), description);
    nlohmann::json meta = own_keys;
    meta["samples"] = "samples.csv";
    WriteSubsetMetadata(ds->common, dir, meta, description);
  };
  return d;
}

}  // namespace calib
