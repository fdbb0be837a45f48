#include "calib/parameters.h"

#include <fnmatch.h>

#include <ceres/manifold.h>
#include <ceres/normal_prior.h>

namespace calib {

ParameterSet::ParameterSet(const RobotModel& model)
    : free(model.joints.size(), {false, false, false, false}),
      lower(model.joints.size()),
      upper(model.joints.size()),
      prior(model.joints.size()) {
  for (auto& l : lower) l.fill(-std::numeric_limits<double>::infinity());
  for (auto& u : upper) u.fill(std::numeric_limits<double>::infinity());
}

int ParameterSet::NumFree() const {
  int n = 0;
  for (const auto& f : free) {
    for (bool b : f) n += b;
  }
  return n;
}

std::string ParameterSet::Name(const RobotModel& model, int joint, int coord) {
  return model.joints[joint].name + "." + kDhNames[coord];
}

std::vector<std::pair<int, int>> MatchParameters(const RobotModel& model, const std::string& pattern) {
  const std::string full = pattern.find('.') == std::string::npos ? pattern + ".*" : pattern;
  std::vector<std::pair<int, int>> out;
  for (size_t j = 0; j < model.joints.size(); ++j) {
    for (int c = 0; c < kDhSize; ++c) {
      const std::string name = ParameterSet::Name(model, static_cast<int>(j), c);
      if (fnmatch(full.c_str(), name.c_str(), 0) == 0) out.emplace_back(static_cast<int>(j), c);
    }
  }
  return out;
}

void ParameterSet::Apply(RobotModel* model, ceres::Problem* problem) const {
  for (size_t j = 0; j < model->joints.size(); ++j) {
    double* block = model->joints[j].dh.data();
    if (!problem->HasParameterBlock(block)) continue;
    std::vector<int> fixed;
    for (int c = 0; c < kDhSize; ++c) {
      if (!free[j][c]) fixed.push_back(c);
    }
    if (fixed.size() == kDhSize) {
      problem->SetParameterBlockConstant(block);
      continue;
    }
    if (!fixed.empty()) problem->SetManifold(block, new ceres::SubsetManifold(kDhSize, fixed));
    // Gaussian priors: r = (x_c - mean) / sigma for each coordinate with one.
    std::vector<int> rows;
    for (int c = 0; c < kDhSize; ++c) {
      if (free[j][c] && prior[j][c].active) rows.push_back(c);
    }
    if (!rows.empty()) {
      ceres::Matrix A = ceres::Matrix::Zero(static_cast<int>(rows.size()), kDhSize);
      ceres::Vector b = ceres::Vector::Zero(kDhSize);
      for (size_t r = 0; r < rows.size(); ++r) {
        A(static_cast<int>(r), rows[r]) = 1.0 / prior[j][rows[r]].sigma;
        b[rows[r]] = prior[j][rows[r]].mean;
      }
      for (int c = 0; c < kDhSize; ++c) {
        if (std::find(rows.begin(), rows.end(), c) == rows.end()) b[c] = block[c];
      }
      problem->AddResidualBlock(new ceres::NormalPrior(A, b), nullptr, block);
    }
    for (int c = 0; c < kDhSize; ++c) {
      if (!free[j][c]) continue;
      if (std::isfinite(lower[j][c])) problem->SetParameterLowerBound(block, c, lower[j][c]);
      if (std::isfinite(upper[j][c])) problem->SetParameterUpperBound(block, c, upper[j][c]);
    }
  }
}

void PerturbFree(const ParameterSet& set,
                 const std::vector<std::array<bool, kDhSize>>& used,
                 double fraction,
                 std::mt19937_64* rng,
                 RobotModel* model) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (size_t j = 0; j < model->joints.size(); ++j) {
    for (int c = 0; c < kDhSize; ++c) {
      const double draw = u(*rng);  // drawn for every value: stable streams
      if (set.free[j][c] && used[j][c]) model->joints[j].dh[c] += fraction * draw * model->joints[j].dh[c];
    }
  }
}

}  // namespace calib
