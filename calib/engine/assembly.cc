#include "calib/engine/assembly.h"

#include <Eigen/QR>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "models/base/eigen_decompositions.h"

namespace calib {

Eigen::MatrixXd EliminationProjector(const Eigen::MatrixXd& N) {
  const int rows = static_cast<int>(N.rows()), k = static_cast<int>(N.cols());
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(N);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(rows, rows);
  return Q.rightCols(rows - k).transpose();
}

namespace {

// The builders' parameter blocks in an order that does not depend on where
// the blocks sit in memory: as the residual blocks (in the order they were
// added) first use them, then those no residual reads, in `known` order.
// Problem::GetParameterBlocks lists them by address (Ceres keeps a
// std::map<double*, ...>), and the columns of the Jacobian follow the order
// they are added in: by address, the last bits of a solve changed with the
// lengths of the file names given to the program.
std::vector<double*> ParameterBlocksInUseOrder(const ceres::Problem& problem, const std::vector<double*>& known) {
  std::vector<double*> order;
  std::unordered_set<double*> seen;
  std::vector<ceres::ResidualBlockId> ids;
  problem.GetResidualBlocks(&ids);
  std::vector<double*> blocks;
  for (ceres::ResidualBlockId id : ids) {
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    for (double* block : blocks) {
      if (seen.insert(block).second) order.push_back(block);
    }
  }
  for (double* block : known) {
    if (problem.HasParameterBlock(block) && seen.insert(block).second) order.push_back(block);
  }
  if (static_cast<int>(order.size()) != problem.NumParameterBlocks()) {
    throw std::logic_error(
        "Assemble: a builder added a parameter block that is neither read nor a model or nuisance block");
  }
  return order;
}

// Moves the builders' residual blocks into a problem whose cost functions
// answer from a cache filled on `threads` threads (same blocks, losses,
// manifolds and constant blocks; the builders' problem keeps owning them).
void Parallelize(int threads, const std::vector<double*>& known, Assembly* a) {
  a->staging = std::move(a->problem);
  a->evaluation = std::make_unique<ParallelEvaluation>(threads);
  ceres::Problem::Options o;
  o.evaluation_callback = a->evaluation.get();
  o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  a->problem = std::make_unique<ceres::Problem>(o);
  for (double* block : ParameterBlocksInUseOrder(*a->staging, known)) {
    // Builders add blocks and residuals only; manifolds, bounds and constant
    // blocks come after, from the parameter set, on the final problem.
    if (a->staging->HasManifold(block) || a->staging->IsParameterBlockConstant(block)) {
      throw std::logic_error("Assemble: a builder set a manifold or a constant block; move it to ParameterSet::Apply");
    }
    a->problem->AddParameterBlock(block, a->staging->ParameterBlockSize(block));
  }
  std::vector<ceres::ResidualBlockId> ids;
  a->staging->GetResidualBlocks(&ids);
  std::unordered_map<ceres::ResidualBlockId, ceres::ResidualBlockId> moved;
  for (ceres::ResidualBlockId id : ids) {
    std::vector<double*> blocks;
    a->staging->GetParameterBlocksForResidualBlock(id, &blocks);
    auto* cost = new CachedCost(a->staging->GetCostFunctionForResidualBlock(id), blocks);
    a->evaluation->Add(cost);
    moved[id] = a->problem->AddResidualBlock(
        cost, const_cast<ceres::LossFunction*>(a->staging->GetLossFunctionForResidualBlock(id)), blocks);
  }
  for (ceres::ResidualBlockId& id : a->measurements) id = moved.at(id);
}

}  // namespace

Assembly Assemble(const CalibrationProblem& p,
                  const ParameterSet& set,
                  ParameterValues* values,
                  const AssemblyOptions& options) {
  Assembly a;
  const int threads = options.threads > 0 ? options.threads : p.solver.num_threads;
  a.problem = std::make_unique<ceres::Problem>();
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
  if (threads > 1) {
    std::vector<double*> known;
    for (std::vector<double>& block : *values) known.push_back(block.data());
    for (std::vector<double>& block : a.nuisance_values) known.push_back(block.data());
    Parallelize(threads, known, &a);
  }
  for (int b = 0; b < p.layout.size(); ++b) {
    a.observed.emplace_back(p.layout[b].TangentSize(), a.problem->HasParameterBlock((*values)[b].data()));
  }
  set.Apply(p.layout, values, a.problem.get(), options.constraints);
  if (a.evaluation) a.evaluation->MatchConstantBlocks(*a.problem);
  return a;
}

}  // namespace calib
