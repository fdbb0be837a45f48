// The settings `calib bench` times a job's solve under, and how a "bench"
// block (in the job, or a file of its own) names them. Read when a job is
// loaded, so that a mistake in the block is an error for every command.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"

namespace calib {

struct BenchSetting {
  std::string name;  // what differs from the reference ("reference" for it)
  LinearSolver linear_solver = LinearSolver::kDenseQr;
  Backend backend = Backend::kEigen;
  TrustRegion trust_region = TrustRegion::kLevenbergMarquardt;
  bool jacobi_scaling = true;
  int threads = 1;
  std::optional<LossOptions> loss;  // every dataset's loss; none: each dataset's own
  Derivatives derivatives = Derivatives::kChainRule;
};

// The reference setting: the problem's own solver options, chain-rule
// derivatives, each dataset's own loss.
BenchSetting ReferenceSetting(const CalibrationProblem& problem);

struct BenchOptions {
  int repeats = 5;
  int warmup = 1;
  double cost_tolerance = 1e-9;        // relative difference of the final cost to the reference's
  std::vector<BenchSetting> settings;  // settings[0] is the reference
  // After the settings: the fastest agreeing value of each dimension
  // (linear solver with its backend, trust region, Jacobi scaling, threads)
  // combined into one more setting, when that combination was not timed yet
  // (one_at_a_time; a product has tried its combinations).
  bool combine_winners = true;
};

// The settings to time, from a "bench" block (null: the defaults): the job's
// own, or a settings file given on the command line, which replaces it;
// `file` and `path` ("bench" in a job, "" for a file of its own) name it in
// errors. "combine": "one_at_a_time" (the
// default) varies each listed dimension alone around the reference;
// "product" takes every combination of the listed values (dimensions not
// listed stay at the reference). Throws InputError naming the file and key.
BenchOptions ReadBenchOptions(const CalibrationProblem& problem,
                              const nlohmann::json& block,
                              const std::string& file,
                              const std::string& path);

// Makes "bench" a block job files may hold (calib/engine/job_blocks.h),
// checked by ReadBenchOptions when the job loads. Idempotent.
void RegisterBenchJobBlock();

nlohmann::json ToJson(const BenchSetting& setting);
// What differs from the reference ("reference" when nothing does).
std::string DescribeSetting(const BenchSetting& setting, const BenchSetting& reference);

}  // namespace calib
