#include "calib/engine/assembly.h"

#include <Eigen/QR>

namespace calib {

Eigen::MatrixXd EliminationProjector(const Eigen::MatrixXd& N) {
  const int rows = static_cast<int>(N.rows()), k = static_cast<int>(N.cols());
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(N);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(rows, rows);
  return Q.rightCols(rows - k).transpose();
}

Assembly Assemble(const CalibrationProblem& p,
                  const ParameterSet& set,
                  ParameterValues* values,
                  const AssemblyOptions& options) {
  Assembly a;
  ceres::Problem::Options problem_options;
  a.problem = std::make_unique<ceres::Problem>(problem_options);
  // Every builder's per-sample unknowns first, so that the storage does not
  // move once the problem points into it.
  std::vector<size_t> first_nuisance;
  for (const Dataset& d : p.datasets) {
    first_nuisance.push_back(a.nuisance_values.size());
    const int k = d.builder->NuisanceSize();
    if (k > 0) a.nuisance_values.insert(a.nuisance_values.end(), d.builder->num_samples(), std::vector<double>(k, 0.0));
  }
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    const size_t before = a.measurements.size();
    const ProblemBuilder& builder = *p.datasets[d].builder;
    MutableBlocks view = DatasetView(p, static_cast<int>(d), values);
    const int k = builder.NuisanceSize();
    for (int i = 0; k > 0 && i < builder.num_samples(); ++i) {
      view.nuisance.push_back(a.nuisance_values[first_nuisance[d] + i].data());
    }
    builder.AddResidualBlocks(view, a.problem.get(), &a.measurements, options.residuals);
    const size_t added = a.measurements.size() - before;
    a.dataset_of.insert(a.dataset_of.end(), added, static_cast<int>(d));
    for (size_t i = 0; i < added; ++i) {
      a.nuisance_of.push_back(k > 0 ? view.nuisance[i] : nullptr);
      a.nuisance_size.push_back(k);
    }
  }
  for (int b = 0; b < p.layout.size(); ++b) {
    a.observed.emplace_back(p.layout[b].TangentSize(), a.problem->HasParameterBlock((*values)[b].data()));
  }
  set.Apply(p.layout, values, a.problem.get(), options.constraints);
  return a;
}

}  // namespace calib
