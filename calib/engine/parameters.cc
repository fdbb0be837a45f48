#include "calib/engine/parameters.h"

#include <fnmatch.h>

#include <algorithm>
#include <cmath>

#include <ceres/manifold.h>
#include <ceres/normal_prior.h>
#include <Eigen/Geometry>

namespace calib {

std::vector<Coordinate> Coordinates(const RobotModel& model) {
  std::vector<Coordinate> out;
  for (int b = 0; b < model.NumBlocks(); ++b) {
    const ParameterBlock k = model.Block(b);
    for (int c = 0; c < model.TangentSize(b); ++c) {
      Coordinate x;
      x.block = b;
      x.index = c;
      x.name = model.CoordinateName(b, c);
      x.rotation = k.kind == ParameterBlock::kRotation;
      x.length = k.kind == ParameterBlock::kTranslation || (k.kind == ParameterBlock::kDh && ParameterSet::IsLength(c));
      out.push_back(x);
    }
  }
  return out;
}

ParameterSet::ParameterSet(const RobotModel& model) {
  for (int b = 0; b < model.NumBlocks(); ++b) {
    const size_t n = model.TangentSize(b);
    free.emplace_back(n, false);
    lower.emplace_back(n, -std::numeric_limits<double>::infinity());
    upper.emplace_back(n, std::numeric_limits<double>::infinity());
    prior.emplace_back(n);
  }
}

int ParameterSet::NumFree() const {
  int n = 0;
  for (const auto& f : free) n += static_cast<int>(std::count(f.begin(), f.end(), true));
  return n;
}

bool ParameterSet::AnyFree(int block) const {
  return std::find(free[block].begin(), free[block].end(), true) != free[block].end();
}

std::vector<Coordinate> MatchParameters(const RobotModel& model, const std::string& pattern) {
  const std::string full = pattern.find('.') == std::string::npos ? pattern + ".*" : pattern;
  std::vector<Coordinate> out;
  for (const Coordinate& c : Coordinates(model)) {
    if (fnmatch(full.c_str(), c.name.c_str(), 0) == 0) out.push_back(c);
  }
  return out;
}

void ParameterSet::Apply(RobotModel* model, ceres::Problem* problem) const {
  for (int b = 0; b < model->NumBlocks(); ++b) {
    double* block = model->BlockData(b);
    if (!problem->HasParameterBlock(block)) continue;
    if (!AnyFree(b)) {
      problem->SetParameterBlockConstant(block);
      continue;
    }
    if (model->Block(b).kind == ParameterBlock::kRotation) {
      std::vector<int> fixed;
      for (int c = 0; c < 3; ++c) {
        if (!free[b][c]) fixed.push_back(c);
      }
      problem->SetManifold(block, new RotationManifold(fixed));
      continue;
    }
    const int n = model->BlockSize(b);
    std::vector<int> fixed;
    for (int c = 0; c < n; ++c) {
      if (!free[b][c]) fixed.push_back(c);
    }
    if (!fixed.empty()) problem->SetManifold(block, new ceres::SubsetManifold(n, fixed));
    // Gaussian priors: r = (x_c - mean) / sigma for each coordinate with one.
    std::vector<int> rows;
    for (int c = 0; c < n; ++c) {
      if (free[b][c] && prior[b][c].active) rows.push_back(c);
    }
    if (!rows.empty()) {
      ceres::Matrix A = ceres::Matrix::Zero(static_cast<int>(rows.size()), n);
      ceres::Vector mean = Eigen::Map<const Eigen::VectorXd>(block, n);
      for (size_t r = 0; r < rows.size(); ++r) {
        A(static_cast<int>(r), rows[r]) = 1.0 / prior[b][rows[r]].sigma;
        mean[rows[r]] = prior[b][rows[r]].mean;
      }
      problem->AddResidualBlock(new ceres::NormalPrior(A, mean), nullptr, block);
    }
    for (int c = 0; c < n; ++c) {
      if (!free[b][c]) continue;
      if (std::isfinite(lower[b][c])) problem->SetParameterLowerBound(block, c, lower[b][c]);
      if (std::isfinite(upper[b][c])) problem->SetParameterUpperBound(block, c, upper[b][c]);
    }
  }
}

RotationManifold::RotationManifold(const std::vector<int>& fixed) {
  for (int c = 0; c < 3; ++c) {
    if (std::find(fixed.begin(), fixed.end(), c) == fixed.end()) free_.push_back(c);
  }
}

bool RotationManifold::Plus(const double* x, const double* delta, double* out) const {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < free_.size(); ++k) d[free_[k]] = delta[k];
  const double angle = d.norm();
  Eigen::Quaterniond q_d = Eigen::Quaterniond::Identity();
  if (angle > 0) q_d = Eigen::Quaterniond(Eigen::AngleAxisd(angle, d / angle));
  const Eigen::Quaterniond q = (q_d * Eigen::Quaterniond(x[3], x[0], x[1], x[2])).normalized();
  out[0] = q.x();
  out[1] = q.y();
  out[2] = q.z();
  out[3] = q.w();
  return true;
}

// d(exp(d) * x)/dd at d = 0, column i: 1/2 (e_i, 0) * x, in (x, y, z, w) order.
static Eigen::Matrix<double, 4, 3> FullPlusJacobian(const double* x) {
  const Eigen::Vector3d v(x[0], x[1], x[2]);
  const double w = x[3];
  Eigen::Matrix<double, 4, 3> J;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(i);
    J.block<3, 1>(0, i) = 0.5 * (w * e + e.cross(v));
    J(3, i) = -0.5 * v[i];
  }
  return J;
}

bool RotationManifold::PlusJacobian(const double* x, double* jacobian) const {
  const Eigen::Matrix<double, 4, 3> J = FullPlusJacobian(x);
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> out(jacobian, 4, free_.size());
  for (size_t k = 0; k < free_.size(); ++k) out.col(k) = J.col(free_[k]);
  return true;
}

bool RotationManifold::Minus(const double* y, const double* x, double* out) const {
  const Eigen::Quaterniond qy(y[3], y[0], y[1], y[2]), qx(x[3], x[0], x[1], x[2]);
  const Eigen::AngleAxisd aa(qy * qx.conjugate());
  const double angle = aa.angle() > M_PI ? aa.angle() - 2 * M_PI : aa.angle();
  const Eigen::Vector3d d = angle * aa.axis();
  for (size_t k = 0; k < free_.size(); ++k) out[k] = d[free_[k]];
  return true;
}

bool RotationManifold::MinusJacobian(const double* x, double* jacobian) const {
  // The columns of the full Plus Jacobian are orthogonal with norm 1/2 for a
  // unit quaternion: its pseudo-inverse is 4 J^T.
  const Eigen::Matrix<double, 4, 3> J = FullPlusJacobian(x);
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> out(jacobian, free_.size(), 4);
  for (size_t k = 0; k < free_.size(); ++k) out.row(k) = 4.0 * J.col(free_[k]).transpose();
  return true;
}

std::vector<double> CoordinateValues(const RobotModel& model, const RobotModel& reference) {
  std::vector<double> out;
  for (int b = 0; b < model.NumBlocks(); ++b) {
    const double* x = model.BlockData(b);
    if (model.Block(b).kind != ParameterBlock::kRotation) {
      out.insert(out.end(), x, x + model.BlockSize(b));
      continue;
    }
    const double* r = reference.BlockData(b);
    const Eigen::Quaterniond q(x[3], x[0], x[1], x[2]), q_ref(r[3], r[0], r[1], r[2]);
    const Eigen::AngleAxisd aa(q * q_ref.conjugate());
    const Eigen::Vector3d v = aa.angle() > M_PI ? Eigen::Vector3d((aa.angle() - 2 * M_PI) * aa.axis())
                                                : Eigen::Vector3d(aa.angle() * aa.axis());
    out.insert(out.end(), v.data(), v.data() + 3);
  }
  return out;
}

void PerturbFree(const ParameterSet& set,
                 const PerCoordinate<bool>& used,
                 double fraction,
                 std::mt19937_64* rng,
                 RobotModel* model) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int b = 0; b < model->NumBlocks(); ++b) {
    if (model->Block(b).kind == ParameterBlock::kRotation) continue;
    double* x = model->BlockData(b);
    for (int c = 0; c < model->BlockSize(b); ++c) {
      const double draw = u(*rng);  // drawn for every value: stable streams
      if (set.free[b][c] && used[b][c]) x[c] += fraction * draw * x[c];
    }
  }
}

std::vector<std::vector<double>> BlockValues(const RobotModel& model) {
  std::vector<std::vector<double>> v;
  for (int b = 0; b < model.NumBlocks(); ++b) {
    const double* x = model.BlockData(b);
    v.emplace_back(x, x + model.BlockSize(b));
  }
  return v;
}

void SetBlockValues(const std::vector<std::vector<double>>& values, RobotModel* model) {
  for (int b = 0; b < model->NumBlocks(); ++b) std::copy(values[b].begin(), values[b].end(), model->BlockData(b));
}

}  // namespace calib
