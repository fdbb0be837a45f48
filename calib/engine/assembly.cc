#include "calib/engine/assembly.h"

namespace calib {

Assembly Assemble(const CalibrationProblem& p,
                  const ParameterSet& set,
                  ParameterValues* values,
                  const AssemblyOptions& options) {
  Assembly a;
  ceres::Problem::Options problem_options;
  a.problem = std::make_unique<ceres::Problem>(problem_options);
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    const size_t before = a.measurements.size();
    p.datasets[d].builder->AddResidualBlocks(
        DatasetView(p, static_cast<int>(d), values), a.problem.get(), &a.measurements, options.residuals);
    a.dataset_of.insert(a.dataset_of.end(), a.measurements.size() - before, static_cast<int>(d));
  }
  for (int b = 0; b < p.layout.size(); ++b) {
    a.observed.emplace_back(p.layout[b].TangentSize(), a.problem->HasParameterBlock((*values)[b].data()));
  }
  set.Apply(p.layout, values, a.problem.get(), options.constraints);
  return a;
}

}  // namespace calib
