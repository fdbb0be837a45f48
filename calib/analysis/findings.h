// What a run's numbers say, judged once, here (the report only words and
// formats them): samples the stated noise cannot explain (outliers),
// estimates beyond physical sense (implausible), a variance factor the model
// or the stated noise cannot explain (misfit), every frame's accuracy, the
// residuals by region of the sensor, and on simulated data each base
// parameter's truth-equivalent value. result.json, residuals.csv, the plots
// and the report of a run all read one RunFindings.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "calib/analysis/analysis.h"
#include "calib/analysis/frame_accuracy.h"
#include "calib/analysis/plausibility.h"
#include "calib/analysis/region_bias.h"
#include "calib/analysis/validation.h"
#include "calib/engine/solve.h"

namespace calib {

// Limits past which an estimate is flagged as implausible: a change from
// nominal beyond physical sense, or beyond this many prior sigmas.
constexpr double kImplausibleLengthM = 0.1;
constexpr double kImplausibleAngleRad = 0.5;
constexpr double kImplausiblePriorSigmas = 5.0;

// |W r| above which a sample of `dimension` residuals is judged an outlier:
// the 1-in-1000 level of sqrt(chi^2_dimension) under the stated noise.
double OutlierThreshold(int dimension);

struct OutlierList {
  std::vector<size_t> judged;  // indices into the residuals, largest first
  // Simulated data name their wrong samples (dataset metadata simulation.outliers).
  bool known = false;
  int known_count = 0, found = 0;
};
OutlierList JudgeOutliers(const CalibrationProblem& problem, const std::vector<SampleResidual>& residuals);

// The variance factor of stated noise against the residuals: above
// kMisfitAbove the model or the stated noise misses something, below
// kMisfitBelow the noise is stated too large (or the model fits the noise).
// Judged only where the noise is stated (the covariance not scaled).
constexpr double kMisfitAbove = 2.0;
constexpr double kMisfitBelow = 0.5;
struct Misfit {
  enum Kind { kNone, kTooLarge, kTooSmall } kind = kNone;
  double variance_factor = 1;
};
Misfit JudgeMisfit(const CovarianceReport& covariance);

// Every coordinate's values in the convention of CoordinateValues(., nominal):
// plain values as they are, rotations and directions relative to the nominal.
struct CoordinateTable {
  CoordinateTable() = default;
  CoordinateTable(const CalibrationProblem& problem, const TrialResult& trial);
  std::vector<Coordinate> coords;
  std::vector<double> nominal, initial, final, truth;
};

// On simulated data: every estimate against its truth-equivalent value, in
// units of its reported std, over the coordinates that have both (a std > 0):
// about 1 rms when the error bars are honest.
struct TruthCheck {
  std::map<std::string, double> z_scores;  // (estimate - truth-equivalent) / std, by coordinate name
  int count = 0, beyond_3_sigma = 0;
  double z_rms = 0, z_max_abs = 0;
};

// Where a sample was taken: the frame at the end of its dataset's measured
// path (a reflector, a fingertip, a probe) in the robot's root frame at the
// sample's configuration under the calibrated values [m]; not located for a
// kind without a frame at the end of a path.
struct SamplePlace {
  bool located = false;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};

// A sensing surface with each sample's place on it in the surface's own 2-D
// coordinates [m] and its error there: a skin patch (the touched taxels' mean
// along the patch's two principal axes, from its centre; the error the
// sample's distance) or a plane (the probe point along two axes within the
// plane, from the foot of the root's origin; the error the signed distance
// from the plane, + on the normal's side).
struct SurfaceMap {
  std::string dataset, name;
  bool plane = false;                    // else a skin patch
  std::vector<Eigen::Vector2d> taxels;   // a patch's taxels (its outline); none for a plane
  std::vector<int> samples;              // indices into RunFindings::residuals
  std::vector<Eigen::Vector2d> place_m;  // per sample
  std::vector<double> before_m, after_m;
};

struct RunFindings {
  std::vector<SampleResidual> residuals;  // the best start's, per sample
  std::vector<DatasetContribution> contributions;
  // On simulated data: each base parameter's truth-equivalent value
  // (TruthEquivalent) by name, and the noise-free fit's model error.
  std::map<std::string, double> truth_equivalent;
  std::optional<double> model_error_rms_m;
  // The best start's value of every coordinate, and the truth check (none without a truth).
  CoordinateTable coordinates;
  std::optional<TruthCheck> truth_check;
  std::optional<ValidationResult> validation;  // the job's split / cross-validation, when it has one
  // Estimates flagged as implausible, (coordinate name, why), in coordinate order.
  std::vector<std::pair<std::string, std::string>> implausible;
  OutlierList outliers;
  Misfit misfit;
  // Every frame's accuracy over the measured region and the job's workspace.
  FrameAccuracyReport frames;
  // Whether the result may go on a robot (exit 1 and no robot.urdf if not, unless accepted).
  PlausibilityCheck plausibility;
  // Residuals by region of the sensor (the skin's patches), after the fit
  // and, on simulated data, against the truth: the sensor's own bias.
  std::vector<RegionResidual> regions, regions_truth;
  // Per sample (as `residuals`): where it was taken, and its leverage on the
  // identifiable set at the solution (calib/analysis/leverage.h; they sum to the rank).
  std::vector<SamplePlace> places;
  std::vector<double> leverage;
  // The measured frames' predicted accuracy over the job's workspace (in the root frame).
  std::vector<WorkspacePrediction> workspace;
  // The skin patches and the planes the samples touched, with their errors there.
  std::vector<SurfaceMap> surfaces;
};

RunFindings ComputeFindings(const CalibrationProblem& problem,
                            const AnalyzedRun& run,
                            const ValidationResult* validation = nullptr);

}  // namespace calib
