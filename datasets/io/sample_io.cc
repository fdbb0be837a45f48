#include "datasets/io/sample_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "datasets/io/robot_io.h"
#include "models/base/format.h"
#include "models/base/plausible.h"

namespace calib {

Eigen::Vector3d PointAt(const CsvTable& table, size_t r, int x, int y, int z) {
  return Eigen::Vector3d(table.NumberIn(r, x, -plausible::kLength_m, plausible::kLength_m, "m"),
                         table.NumberIn(r, y, -plausible::kLength_m, plausible::kLength_m, "m"),
                         table.NumberIn(r, z, -plausible::kLength_m, plausible::kLength_m, "m"));
}

JointRows ReadJointRows(const CsvTable& table,
                        const RobotModel& model,
                        const std::vector<int>& required,
                        const std::vector<std::string>& data_columns) {
  for (int v : required) {
    if (table.Column(model.variables[v].name) < 0) {
      throw InputError(table.file + ": missing joint column '" + model.variables[v].name +
                       "' (the measured chain uses it)");
    }
  }
  for (const std::string& c : data_columns) {
    if (table.Column(c) < 0) throw InputError(table.file + ": missing column '" + c + "'");
  }
  const int weight_col = table.Column("weight");
  std::vector<int> var_of_col(table.header.size(), -1);
  for (size_t c = 0; c < table.header.size(); ++c) {
    const std::string& name = table.header[c];
    if (name == "weight" || std::find(data_columns.begin(), data_columns.end(), name) != data_columns.end()) {
      continue;
    }
    var_of_col[c] = model.VariableIndex(name);
    if (var_of_col[c] < 0) {
      throw InputError(table.file + ": unknown column '" + name + "' (not a joint variable of robot '" + model.name +
                       "')");
    }
  }
  if (table.rows.empty()) throw InputError(table.file + ": no samples");
  JointRows out;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    std::vector<double> q(model.variables.size(), 0.0);
    for (size_t c = 0; c < table.header.size(); ++c) {
      const int v = var_of_col[c];
      if (v < 0) continue;
      const double x = table.Number(r, static_cast<int>(c));
      const Variable& var = model.variables[v];
      if (x < var.lower || x > var.upper) {
        char msg[200];
        std::snprintf(msg,
                      sizeof msg,
                      "%.6g rad is outside the joint limits [%.6g, %.6g] rad%s",
                      x,
                      var.lower,
                      var.upper,
                      std::abs(x) > 2 * M_PI ? " (angles must be in radians)" : "");
        table.Fail(r, static_cast<int>(c), msg);
      }
      q[v] = x;
    }
    double w = 1.0;
    if (weight_col >= 0) {
      w = table.Number(r, weight_col);
      if (!(w > 0 && w <= 1e6))
        table.Fail(r, weight_col, "expected a weight in (0, 1e6], got '" + table.rows[r][weight_col] + "'");
    }
    out.q.push_back(std::move(q));
    out.weight.push_back(w);
    out.line.push_back(table.lines[r]);
  }
  return out;
}

std::vector<std::string> JointHeader(const RobotModel& model) {
  std::vector<std::string> header;
  for (const Variable& v : model.variables) header.push_back(v.name);
  return header;
}

std::string FormatNumber(double x, const char* format) { return Fmt(format, x); }

void AppendJointCells(const std::vector<double>& q, std::vector<std::string>* row) {
  for (double x : q) row->push_back(FormatNumber(x));
}

DatasetCommon ReadDatasetCommon(JsonObject& meta, const std::string& expected_kind) {
  DatasetCommon c;
  c.file = meta.file();
  c.metadata = meta.value();
  const std::filesystem::path dir = c.file.parent_path();
  const std::string kind = meta.String("kind");
  if (kind != expected_kind) meta.Fail("kind", "expected \"" + expected_kind + "\", got \"" + kind + "\"");
  if (meta.Has("robot")) c.robot_file = dir / meta.String("robot");
  c.samples_file = dir / meta.String("samples");
  if (meta.Has("position_sigma_m")) c.position_sigma_m = meta.Sigma("position_sigma_m", 1, "m");
  if (meta.Has("truth")) c.truth_file = dir / meta.String("truth");
  if (meta.Has("held_out")) {
    c.held_out_file = dir / meta.String("held_out");
    if (c.truth_file.empty()) meta.Fail("held_out", "held-out configurations need a truth file (\"truth\")");
  }
  meta.Has("description");
  meta.Has("simulation");  // free-form record of how the data were made
  return c;
}

NoiseModel ChooseNoise(const DatasetSpec& spec, const DatasetCommon& common, Reporter& reporter) {
  if (spec.sigma_m) return NoiseModel::Isotropic(*spec.sigma_m);
  if (common.position_sigma_m) return NoiseModel::Isotropic(*common.position_sigma_m);
  reporter.Warning("warning: " + spec.path.string() +
                   ": no measurement noise stated (position_sigma_m in the dataset or sigma_m in the job): "
                   "residuals are in metres and covariances are scaled by the fitted variance");
  return NoiseModel::Unstated();
}

std::shared_ptr<const RobotModel> LoadTruth(const DatasetCommon& common, const RobotModel& model) {
  if (common.truth_file.empty()) return nullptr;
  auto truth = std::make_shared<RobotModel>(LoadRobotModel(common.truth_file));
  // The truth must describe the same robot, block for block: the same joints
  // (names, conventions, types) and frames in the same order; a truth of
  // another structure would be compared value by value with unrelated values.
  const std::string where = common.truth_file.string() + ": the truth robot '" + truth->name + "' ";
  bool same = model.joints.size() == truth->joints.size() && model.chains.size() == truth->chains.size();
  for (size_t j = 0; same && j < model.joints.size(); ++j) same = model.joints[j].name == truth->joints[j].name;
  if (!same) throw InputError(where + "does not have the same joints as the job's robot '" + model.name + "'");
  for (size_t j = 0; j < model.joints.size(); ++j) {
    const Joint &a = model.joints[j], &b = truth->joints[j];
    if (a.convention != b.convention || a.type != b.type) {
      throw InputError(where + "has joint '" + a.name + "' as a " + JointTypeName(b.type) + " " +
                       ConventionName(b.convention) + " joint, the job's robot as a " + JointTypeName(a.type) + " " +
                       ConventionName(a.convention) +
                       " one: the truth compares only with a model of its own structure (leave the truth out of "
                       "the dataset to calibrate another)");
    }
  }
  std::string frames_model, frames_truth;
  for (const Frame& f : model.frames) frames_model += (frames_model.empty() ? "" : ", ") + f.name;
  for (const Frame& f : truth->frames) frames_truth += (frames_truth.empty() ? "" : ", ") + f.name;
  if (frames_model != frames_truth) {
    throw InputError(where + "has the frames [" + frames_truth + "], the job's robot [" + frames_model +
                     "]: they must be the same, in the same order (a job's \"frames\" come after the robot's own)");
  }
  RechartOrigins(model, truth.get());  // its origin rotations in the job robot's chart
  return truth;
}

Dataset FileDataset(const DatasetCommon& common,
                    const RobotModel& model,
                    std::shared_ptr<const ProblemBuilder> builder) {
  Dataset d;
  d.builder = std::move(builder);
  d.metadata = common.metadata;
  d.truth = LoadTruth(common, model);
  return d;
}

void WriteDatasetCommon(const DatasetCommon& c, const std::filesystem::path& dir, nlohmann::json* meta) {
  namespace fs = std::filesystem;
  auto rel = [&](const fs::path& p) { return fs::relative(fs::absolute(p), fs::absolute(dir)).string(); };
  for (const char* key : {"description", "simulation"}) {
    if (c.metadata.contains(key)) (*meta)[key] = c.metadata[key];
  }
  if (!c.robot_file.empty()) (*meta)["robot"] = rel(c.robot_file);
  if (c.position_sigma_m) (*meta)["position_sigma_m"] = *c.position_sigma_m;
  if (!c.truth_file.empty()) (*meta)["truth"] = rel(c.truth_file);
  if (!c.held_out_file.empty()) (*meta)["held_out"] = rel(c.held_out_file);
}

void WriteSubsetMetadata(const DatasetCommon& common,
                         const std::filesystem::path& dir,
                         nlohmann::json meta,
                         const std::string& description) {
  WriteDatasetCommon(common, dir, &meta);
  meta["description"] = description;
  WriteJsonFile(dir / "dataset.json", meta);
}

void PutStatedSigma(nlohmann::json* meta, const std::string& key, double sigma) {
  if (sigma >= plausible::kMinSigma) {
    (*meta)[key] = sigma;
  } else {
    meta->erase(key);
  }
}

}  // namespace calib
