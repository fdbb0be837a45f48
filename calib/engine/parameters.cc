#include "calib/engine/parameters.h"

#include <ceres/manifold.h>
#include <ceres/normal_prior.h>
#include <fnmatch.h>

#include <algorithm>
#include <cmath>

namespace calib {

std::vector<Coordinate> Coordinates(const ParameterLayout& layout) {
  std::vector<Coordinate> out;
  for (int b = 0; b < layout.size(); ++b) {
    const BlockInfo& info = layout[b];
    for (int c = 0; c < info.TangentSize(); ++c) {
      Coordinate x;
      x.block = b;
      x.index = c;
      x.name = info.coordinates[c];
      x.length = info.units[c] == Unit::kMetre;
      x.on_manifold = !info.euclidean;
      out.push_back(x);
    }
  }
  return out;
}

ParameterSet::ParameterSet(const ParameterLayout& layout) {
  for (int b = 0; b < layout.size(); ++b) {
    const size_t n = layout[b].TangentSize();
    free.emplace_back(n, layout[b].free_by_default);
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

std::vector<Coordinate> MatchParameters(const ParameterLayout& layout, const std::string& pattern) {
  const std::string full = pattern.find('.') == std::string::npos ? pattern + ".*" : pattern;
  std::vector<Coordinate> out;
  for (const Coordinate& c : Coordinates(layout)) {
    if (fnmatch(full.c_str(), c.name.c_str(), 0) == 0) out.push_back(c);
  }
  return out;
}

void ParameterSet::Apply(const ParameterLayout& layout,
                         ParameterValues* values,
                         ceres::Problem* problem,
                         bool constraints) const {
  for (int b = 0; b < layout.size(); ++b) {
    double* block = (*values)[b].data();
    if (!problem->HasParameterBlock(block)) continue;
    if (!AnyFree(b)) {
      problem->SetParameterBlockConstant(block);
      continue;
    }
    const BlockInfo& info = layout[b];
    std::vector<int> fixed;
    for (int c = 0; c < info.TangentSize(); ++c) {
      if (!free[b][c]) fixed.push_back(c);
    }
    if (!info.euclidean) {
      problem->SetManifold(block, info.manifold(fixed));
      continue;
    }
    const int n = info.size;
    if (!fixed.empty()) problem->SetManifold(block, new ceres::SubsetManifold(n, fixed));
    if (!constraints) continue;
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

std::vector<double> CoordinateValues(const ParameterLayout& layout,
                                     const ParameterValues& values,
                                     const ParameterValues& reference) {
  std::vector<double> out;
  for (int b = 0; b < layout.size(); ++b) {
    const std::vector<double> v = TangentValues(layout[b], values[b].data(), reference[b].data());
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

void PerturbFree(const ParameterLayout& layout,
                 const ParameterSet& set,
                 const PerCoordinate<bool>& used,
                 double fraction,
                 std::mt19937_64* rng,
                 ParameterValues* values) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int b = 0; b < layout.size(); ++b) {
    if (!layout[b].euclidean) continue;
    std::vector<double>& x = (*values)[b];
    for (int c = 0; c < layout[b].size; ++c) {
      const double draw = u(*rng);  // drawn for every value: stable streams
      if (set.free[b][c] && used[b][c]) x[c] += fraction * draw * x[c];
    }
  }
}

}  // namespace calib
