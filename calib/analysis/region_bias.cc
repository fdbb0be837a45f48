#include "calib/analysis/region_bias.h"

#include <cmath>
#include <map>

#include "calib/analysis/analysis.h"

namespace calib {

std::vector<RegionResidual> ResidualsByRegion(const CalibrationProblem& problem,
                                              const ParameterValues& values,
                                              const ParameterSet& set) {
  std::vector<RegionResidual> out;
  bool any = false;
  for (const Dataset& d : problem.datasets) {
    any |= !d.sample_regions.empty() && static_cast<int>(d.sample_regions.size()) == d.builder->num_samples();
  }
  if (!any) return out;
  const IdentificationJacobian jac = ComputeIdentificationJacobian(problem, values, set);
  // Each sample's whitened rows, by global sample index.
  std::vector<std::vector<int>> rows(jac.num_samples);
  for (int i = 0; i < static_cast<int>(jac.sample_of_row.size()); ++i) rows[jac.sample_of_row[i]].push_back(i);
  int first = 0;
  for (const Dataset& d : problem.datasets) {
    const int n = d.builder->num_samples();
    if (static_cast<int>(d.sample_regions.size()) == n) {
      struct Sum {
        Eigen::Vector3d s = Eigen::Vector3d::Zero(), s2 = Eigen::Vector3d::Zero();
        int n = 0;
      };
      std::map<std::string, Sum> sums;
      for (int i = 0; i < n; ++i) {
        const std::vector<int>& r = rows[first + i];
        const Eigen::MatrixXd& to_metres = jac.sample_to_metres[first + i];
        if (static_cast<int>(r.size()) != to_metres.cols() || to_metres.rows() != 3) continue;
        Eigen::VectorXd whitened(r.size());
        for (size_t k = 0; k < r.size(); ++k) whitened[k] = jac.r[r[k]];
        const Eigen::Vector3d e = to_metres * whitened;
        const SampleRegion& g = d.sample_regions[i];
        const Eigen::Vector3d n_hat = g.normal.normalized();
        const Eigen::Vector3d along = (g.along - g.along.dot(n_hat) * n_hat).normalized();
        const Eigen::Vector3d c(e.dot(along), e.dot(n_hat.cross(along)), e.dot(n_hat));
        Sum& s = sums[g.name];
        s.s += c;
        s.s2 += c.cwiseProduct(c);
        ++s.n;
      }
      for (const auto& [name, s] : sums) {
        if (s.n < 3) continue;
        RegionResidual g;
        g.dataset = d.spec.name;
        g.region = name;
        g.samples = s.n;
        g.mean_m = s.s / s.n;
        const Eigen::Vector3d variance = (s.s2 / s.n - g.mean_m.cwiseProduct(g.mean_m)) * (s.n / (s.n - 1.0));
        g.standard_error_m = (variance.cwiseMax(0.0) / s.n).cwiseSqrt();
        for (int k = 0; k < 3; ++k) {
          if (g.standard_error_m[k] > 0) g.max_abs_z = std::max(g.max_abs_z, std::abs(g.mean_m[k]) / g.standard_error_m[k]);
        }
        out.push_back(g);
      }
    }
    first += n;
  }
  return out;
}

}  // namespace calib
