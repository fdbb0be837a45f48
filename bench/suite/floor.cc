#include "bench/suite/floor.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>

#include "bench/analytic_dh.h"
#include "calib/engine/solve.h"
#include "models/base/errors.h"
#include "problems/point/point_kind.h"

namespace calib::bench {
namespace {

using Clock = std::chrono::steady_clock;

double Median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return x[x.size() / 2];
}

// r = W (p - target), p the path's end point, with the analytic Jacobian.
class AnalyticCost : public ceres::CostFunction {
 public:
  AnalyticCost(const KinematicPath* path,
               std::vector<double> q_local,
               const Eigen::Vector3d& target,
               const Eigen::Matrix3d& W)
      : path_(path), q_(std::move(q_local)), target_(target), W_(W) {
    set_num_residuals(3);
    *mutable_parameter_block_sizes() = path->block_sizes();
  }
  bool Evaluate(double const* const* values, double* residuals, double** jacobians) const override {
    const Eigen::Vector3d p = AnalyticDhJacobians(*path_, values, q_.data(), jacobians);
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = W_ * (p - target_);
    if (jacobians) {
      for (size_t b = 0; b < path_->block_sizes().size(); ++b) {
        if (!jacobians[b]) continue;
        Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> J(jacobians[b]);
        J = W_ * J;
      }
    }
    return true;
  }

 private:
  const KinematicPath* path_;
  std::vector<double> q_;
  Eigen::Vector3d target_;
  Eigen::Matrix3d W_;
};

}  // namespace

FloorSolve SolveWithFloor(const CalibrationProblem& problem, int repeats, int threads) {
  const auto* builder = dynamic_cast<const PointPathBuilder*>(problem.datasets.at(0).builder.get());
  if (!builder || problem.datasets.size() != 1) {
    throw InputError(problem.file.string() + ": the floor solve takes one point-path dataset");
  }
  const KinematicPath& path = builder->kinematic_path();
  std::vector<bool> free_block;
  for (int b : path.blocks()) {
    const bool link = problem.model->Block(b).kind == ParameterBlock::kJoint;
    const auto& f = problem.parameters.free[b];
    const bool all = std::all_of(f.begin(), f.end(), [](bool x) { return x; });
    const bool none = std::none_of(f.begin(), f.end(), [](bool x) { return x; });
    if (!(all || none) || (!link && !none)) {
      throw InputError(problem.file.string() + ": the floor solve takes wholly free DH blocks and fixed frames");
    }
    free_block.push_back(all);
  }
  FloorSolve out;
  for (int r = 0; r < repeats + 1; ++r) {  // the first solve warms up
    std::vector<std::vector<double>> values;
    for (int b : path.blocks()) values.push_back(problem.initial[b]);
    ceres::Problem::Options po;
    ceres::Problem ceres_problem(po);
    std::vector<double*> params;
    for (auto& v : values) params.push_back(v.data());
    for (size_t i = 0; i < builder->samples().size(); ++i) {
      const PointSample& s = builder->samples()[i];
      const Eigen::Matrix3d W = builder->ResidualToMetres(static_cast<int>(i)).inverse();
      ceres_problem.AddResidualBlock(new AnalyticCost(&path, path.LocalAngles(s.q), s.target, W), nullptr, params);
    }
    for (size_t k = 0; k < params.size(); ++k) {
      if (!free_block[k]) ceres_problem.SetParameterBlockConstant(params[k]);
    }
    ceres::Solver::Options o = ToCeresOptions(problem.solver);
    o.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    o.num_threads = threads;
    ceres::Solver::Summary summary;
    ceres::Solve(o, &ceres_problem, &summary);
    if (r == 0) continue;
    out.times_s.push_back(summary.total_time_in_seconds);
    static_cast<SolveSummary&>(out) = Summarize(summary);
  }
  return out;
}

FloorResult MeasureJacobianFloor(const CalibrationProblem& problem, int passes) {
  const auto* builder = dynamic_cast<const PointPathBuilder*>(problem.datasets.at(0).builder.get());
  if (!builder) throw InputError(problem.file.string() + ": the first dataset must be a point-path kind");
  const KinematicPath& path = builder->kinematic_path();
  auto shared = std::make_shared<KinematicPath>(path);
  // Values and Jacobian buffers of the path's blocks; frames held (as in the seed's job).
  std::vector<std::vector<double>> values;
  std::vector<const double*> params;
  for (int b : path.blocks()) values.push_back(problem.initial[b]);
  for (const auto& v : values) params.push_back(v.data());
  std::vector<std::vector<double>> jac(values.size());
  std::vector<double*> wanted;
  for (size_t k = 0; k < values.size(); ++k) {
    const bool link = problem.model->Block(path.blocks()[k]).kind == ParameterBlock::kJoint;
    jac[k].assign(3 * values[k].size(), 0.0);
    wanted.push_back(link ? jac[k].data() : nullptr);
  }
  const std::vector<PointSample>& samples = builder->samples();
  std::vector<std::vector<double>> q_local;
  for (const PointSample& s : samples) q_local.push_back(path.LocalAngles(s.q));
  const Eigen::Matrix3d W = Eigen::Matrix3d::Identity() * 833.0;
  std::vector<std::unique_ptr<ceres::CostFunction>> engine, autodiff, numeric;
  const auto kind = std::make_shared<const PointKind>();
  for (const PointSample& s : samples) {
    engine.emplace_back(MakePathCost(SampleResidualData(kind, shared, s, W), Derivatives::kChainRule));
    autodiff.emplace_back(MakePathCost(SampleResidualData(kind, shared, s, W), Derivatives::kChainAutodiff));
    numeric.emplace_back(MakePathCost(SampleResidualData(kind, shared, s, W), Derivatives::kNumeric));
  }
  double sink = 0, residual[3];
  auto run = [&](std::vector<std::unique_ptr<ceres::CostFunction>>& costs) {
    for (auto& c : costs) {
      c->Evaluate(params.data(), residual, wanted.data());
      sink += residual[0] + jac[0][0];
    }
  };
  struct Method {
    const char* name;
    std::function<void()> pass;  // one evaluation of every sample
    std::vector<double> seconds;
  };
  std::vector<Method> methods = {
      {"analytic DH (floor)",
       [&] {
         for (const auto& q : q_local) sink += AnalyticDhJacobians(path, params.data(), q.data(), wanted.data())[0];
       },
       {}},
      {"engine (chain rule, jets per link)", [&] { run(engine); }, {}},
      {"autodiff of the whole chain", [&] { run(autodiff); }, {}},
      {"numeric central differences", [&] { run(numeric); }, {}},
  };
  for (Method& m : methods) m.pass();  // warm-up
  for (int r = 0; r < passes; ++r) {
    for (Method& m : methods) {
      const auto t0 = Clock::now();
      m.pass();
      m.seconds.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
  }
  if (!std::isfinite(sink)) std::fprintf(stderr, "(non-finite checksum)\n");
  FloorResult out;
  out.samples = static_cast<int>(samples.size());
  out.path_blocks = static_cast<int>(values.size());
  out.passes = passes;
  const double floor = Median(methods[0].seconds) / samples.size();
  for (const Method& m : methods) {
    const double per = Median(m.seconds) / samples.size();
    out.rows.push_back({m.name, per, per / floor});
  }
  return out;
}

std::string FloorTable(const FloorResult& r) {
  std::string t = "| method | per sample [µs] | ratio to the floor |\n|---|---|---|\n";
  char line[200];
  for (const FloorRow& row : r.rows) {
    std::snprintf(
        line, sizeof line, "| %s | %.3f | %.2f |\n", row.method.c_str(), row.per_sample_s * 1e6, row.ratio_to_floor);
    t += line;
  }
  return t;
}

}  // namespace calib::bench
