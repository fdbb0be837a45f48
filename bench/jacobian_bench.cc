// Cost of one residual + Jacobian evaluation per sample on the seed-1 problem
// (300 self-touches, 12 links, 48 DH values), in one run, interleaved: the
// hand-derived analytic DH Jacobian (the floor, bench/analytic_dh.h), the
// engine's chain-rule cost (PointCost), autodiff of the whole chain
// (DynamicAutoDiffCostFunction, the engine before) and central numeric
// differences. Prints a table and the ratios to the floor.
//   build/bin/jacobian_bench [--job FILE] [--repeats 21]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <vector>

#include <gflags/gflags.h>

#include "bench/analytic_dh.h"
#include "calib/engine/job.h"
#include "models/base/errors.h"
#include "problems/point/point_path_builder.h"
#include "problems/point/point_residual.h"

DEFINE_string(job, "examples/seed1/exp1.json", "Job whose first dataset is a point-path kind (skin_touch, position).");
DEFINE_int32(repeats, 21, "Timed passes over the samples per method (interleaved; the median is reported).");

namespace {

using Clock = std::chrono::steady_clock;

struct Method {
  const char* name;
  std::function<void()> pass;  // one evaluation of every sample
  std::vector<double> seconds;
};

double Median(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return x[x.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  try {
    const calib::CalibrationProblem problem = calib::LoadJob(FLAGS_job, calib::SilentReporter());
    const auto* builder = dynamic_cast<const calib::PointPathBuilder*>(problem.datasets.at(0).builder.get());
    if (!builder) throw calib::InputError(FLAGS_job + ": the first dataset must be a point-path kind");
    const calib::KinematicPath& path = builder->kinematic_path();
    auto shared = std::make_shared<calib::KinematicPath>(path);
    // Values and Jacobian buffers of the path's blocks; frames held (as in the seed's job).
    std::vector<std::vector<double>> values;
    std::vector<const double*> params;
    for (int b : path.blocks()) values.push_back(problem.initial[b]);
    for (const auto& v : values) params.push_back(v.data());
    std::vector<std::vector<double>> jac(values.size());
    std::vector<double*> wanted;
    for (size_t k = 0; k < values.size(); ++k) {
      const bool link = problem.model->Block(path.blocks()[k]).kind == calib::ParameterBlock::kDh;
      jac[k].assign(3 * values[k].size(), 0.0);
      wanted.push_back(link ? jac[k].data() : nullptr);
    }
    const std::vector<calib::PointSample>& samples = builder->samples();
    std::vector<std::vector<double>> q_local;
    for (const calib::PointSample& s : samples) q_local.push_back(path.LocalAngles(s.q));
    const Eigen::Matrix3d W = Eigen::Matrix3d::Identity() * 833.0;
    std::vector<std::unique_ptr<ceres::CostFunction>> engine, autodiff, numeric;
    for (const calib::PointSample& s : samples) {
      engine.emplace_back(new calib::PointCost(shared, s.q, s.target, W));
      autodiff.emplace_back(calib::PointResidual::Create(shared, s.q, s.target, W));
      numeric.emplace_back(calib::PointResidual::CreateNumeric(shared, s.q, s.target, W));
    }
    double sink = 0, residual[3];
    auto run = [&](std::vector<std::unique_ptr<ceres::CostFunction>>& costs) {
      for (auto& c : costs) {
        c->Evaluate(params.data(), residual, wanted.data());
        sink += residual[0] + jac[0][0];
      }
    };
    std::vector<Method> methods = {
        {"analytic DH (floor)",
         [&] {
           for (const auto& q : q_local) sink += calib::bench::AnalyticDhJacobians(path, params.data(), q.data(), wanted.data())[0];
         },
         {}},
        {"engine (chain rule, jets per link)", [&] { run(engine); }, {}},
        {"autodiff of the whole chain", [&] { run(autodiff); }, {}},
        {"numeric central differences", [&] { run(numeric); }, {}},
    };
    for (Method& m : methods) m.pass();  // warm-up
    for (int r = 0; r < FLAGS_repeats; ++r) {
      for (Method& m : methods) {
        const auto t0 = Clock::now();
        m.pass();
        m.seconds.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      }
    }
    const double floor = Median(methods[0].seconds) / samples.size();
    std::printf("Residual + Jacobian per sample, %zu samples, %zu path blocks (%s), median of %d interleaved passes\n\n",
                samples.size(), values.size(), FLAGS_job.c_str(), FLAGS_repeats);
    std::printf("| method | per sample [us] | ratio to the floor |\n|---|---|---|\n");
    for (const Method& m : methods) {
      const double per = Median(m.seconds) / samples.size();
      std::printf("| %s | %.3f | %.2f |\n", m.name, per * 1e6, per / floor);
    }
    std::fprintf(stderr, "(checksum %g)\n", sink);
  } catch (const calib::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
