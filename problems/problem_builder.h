// The problem-builder interface: one builder per measurement kind turns a
// dataset's samples into Ceres residual blocks whose parameter blocks are the
// DH values stored in a working RobotModel. Builders register themselves by the
// kind name used in job files, so adding a kind touches only problems/.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "models/robot_model.h"
#include "problems/losses.h"

namespace calib {

// What a job says about one dataset.
struct DatasetSpec {
  std::string name;                // label in results
  std::string kind;                // registered builder name, e.g. "skin_touch"
  std::filesystem::path path;      // dataset metadata file
  double sigma_m = -1;             // stated measurement noise; <= 0: from the dataset
  LossOptions loss;                // robust loss for this dataset's blocks
};

// A path through the model that a builder reads, for reports (e.g. the seed's
// Table I lists the reversed links with negated parameters).
struct PathJoint {
  int joint = -1;
  bool reversed = false;
};

class ProblemBuilder {
 public:
  virtual ~ProblemBuilder() = default;
  virtual const std::string& kind() const = 0;
  virtual int num_samples() const = 0;
  // Measurement noise used for whitening [m], and whether it was stated (by
  // the dataset or the job) rather than assumed to be 1 m.
  virtual double sigma_m() const = 0;
  virtual bool sigma_stated() const = 0;
  // Adds one residual block per sample, in sample order, and returns their ids;
  // parameter blocks point into model->joints[j].dh, which must outlive the
  // problem.
  virtual std::vector<ceres::ResidualBlockId> AddResidualBlocks(RobotModel* model,
                                                                ceres::Problem* problem) const = 0;
  // Matrix that turns sample i's whitened residual back into metres: the
  // inverse of its square-root information (sigma / sqrt(w) I for isotropic noise).
  virtual Eigen::MatrixXd ResidualToMetres(int sample) const = 0;
  // Writes the samples `indices` as a dataset of this kind into `dir`.
  virtual void WriteSubset(const RobotModel& model,
                           const std::vector<int>& indices,
                           const std::filesystem::path& dir,
                           const std::string& description) const = 0;
  // Euclidean error per sample [m] under `model`.
  virtual std::vector<double> SampleErrors(const RobotModel& model) const = 0;
  // The simulated true robot, when the dataset has one (else nullptr), and the
  // error of `model` against it on held-out configurations [m].
  virtual const RobotModel* truth() const = 0;
  virtual std::vector<double> HeldOutErrors(const RobotModel& model) const = 0;
  // Joints whose DH values the residuals read.
  virtual std::vector<PathJoint> path() const = 0;
  // Free-form description of the dataset (its metadata) for result.json.
  virtual nlohmann::json metadata() const = 0;
};

using BuilderFactory =
    std::function<std::unique_ptr<ProblemBuilder>(const DatasetSpec&, const RobotModel&)>;

// Registration by kind name; returns true so it can initialise a static.
bool RegisterBuilder(const std::string& kind, BuilderFactory factory);
// Loads the dataset through the registered builder; throws InputError for an
// unknown kind (naming the known ones) or bad data.
std::unique_ptr<ProblemBuilder> MakeBuilder(const DatasetSpec& spec, const RobotModel& model);
std::vector<std::string> RegisteredKinds();

}  // namespace calib
