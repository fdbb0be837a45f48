// Seed 002's test touches after the fit (calib/seeds/hand_eye_evaluation.h),
// as an extension of `calib run`: a job with an "evaluation" block is judged
// on the seed's protocol; the result goes into result.json ("evaluation") and
// the kNN maps into knn_map.json and hybrid_map.json (for calib correct --map).
#include <cstdio>
#include <optional>

#include "calib/cli/run_extension.h"
#include "calib/seeds/hand_eye_evaluation.h"
#include "datasets/camera_arm/camera_arm_dataset.h"
#include "models/base/quantity.h"

namespace calib::cli {
namespace {

void Evaluate(const calib::HandEyeEvaluationOptions& options,
              const calib::CalibrationProblem& job,
              const calib::ParameterValues& solution,
              calib::Reporter& reporter,
              RunAdditions* additions) {
  const calib::CameraArmDataset placements = calib::LoadCameraArmDataset(job.datasets[0].spec.path, *job.model);
  const calib::HandEyeEvaluation e =
      calib::EvaluateHandEye(placements, *job.model, calib::ModelWithValues(job, solution), options, reporter);
  additions->extra["evaluation"] = calib::ToJson(e);
  additions->files.emplace_back("knn_map.json", e.knn_map);
  additions->files.emplace_back("hybrid_map.json", e.hybrid_map);
  // One of the run's final lines (kept with --quiet): the protocol's verdict.
  std::printf(
      "%s: mean touch error over %d tests (%d dropped): uncalibrated %s, kNN map %s, parametric %s, hybrid %s\n",
      calib::HandEyeProtocolNames().Name(options.protocol),
      e.tests,
      e.failures,
      calib::Length(e.uncalibrated_m).c_str(),
      calib::Length(e.knn_m).c_str(),
      calib::Length(e.parametric_m).c_str(),
      calib::Length(e.hybrid_m).c_str());
}

AfterFit BeforeFit(const calib::CalibrationProblem& job) {
  const std::optional<calib::HandEyeEvaluationOptions> options = calib::JobHandEyeEvaluation(job);
  if (!options) return nullptr;
  return [options = *options](const calib::CalibrationProblem& fitted,
                              const calib::ParameterValues& solution,
                              calib::Reporter& reporter,
                              RunAdditions* additions) { Evaluate(options, fitted, solution, reporter, additions); };
}

const bool kHandEyeProtocolRegistered =
    RegisterRunExtension({"evaluation", calib::RegisterHandEyeEvaluationJobBlock, BeforeFit});

}  // namespace
}  // namespace calib::cli
