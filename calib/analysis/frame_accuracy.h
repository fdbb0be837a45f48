// The accuracy of every frame of a calibrated model, judged from outside the
// fit: whether the data determine its pose (its pose Jacobian lies in the
// row space of the measured one), the pose uncertainty the covariance
// predicts over the configurations measured and over a workspace, which
// combinations the data cannot see move it (its calibrated pose is then the
// nominal one plus a part the data cannot see), and, on simulated data, its
// actual error against the truth beside the nominal model's.
#pragma once

#include <Eigen/Core>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/analysis/analysis.h"
#include "calib/engine/calibration_problem.h"
#include "models/kinematic_path.h"

namespace calib {

// The layout's tangent coordinates as pose Jacobian columns: block b's
// coordinates start at offset[b].
struct LayoutColumns {
  std::vector<Coordinate> coords;
  std::vector<int> offset;
  int columns = 0;
  std::map<std::string, int> column_of;  // by coordinate name
};

LayoutColumns ColumnsOf(const ParameterLayout& layout);

// The pose of the end of `path` at configuration `q` (all model variables)
// and its derivative by every tangent coordinate of the layout (column
// columns.offset[b] + c for coordinate c of block b): rows 0-2 the
// position in the path's start frame [m], rows 3-5 the rotation vector of a
// small turn in the start frame [rad].
Eigen::MatrixXd PoseJacobian(const KinematicPath& path,
                             const ParameterLayout& layout,
                             const ParameterValues& values,
                             const std::vector<double>& q,
                             const LayoutColumns& columns,
                             Eigen::Matrix4d* pose);

// Over a set of configurations: what the covariance predicts (rms over the
// configurations of the 1-sigma position sqrt(trace C_p) and orientation
// sqrt(trace C_r)) and, on simulated data, the rms error of the nominal and
// the calibrated model against the truth there.
struct RegionAccuracy {
  int configurations = 0;
  bool predicted = false;  // the covariance exists (else no prediction: null in result.json)
  double position_std_m = 0;
  double orientation_std_rad = 0;
  bool has_truth = false;
  int truth_configurations = 0;
  double nominal_position_m = 0, nominal_orientation_rad = 0;
  double calibrated_position_m = 0, calibrated_orientation_rad = 0;
};

// A combination the data cannot see that moves the frame: per unit of it
// (1 m or 1 rad of its largest term, as its words give it) the frame moves
// by up to these.
struct UnseenMotion {
  std::string words;
  double position_m = 0;
  double orientation_rad = 0;
};

// A frame's pose as seen from one frame of reference.
struct FrameView {
  bool position_determined = true;
  bool orientation_determined = true;
  std::vector<UnseenMotion> unseen;
  // The covariance covers every unseen combination that moves the frame
  // (each is decided by a prior): the prediction is then of the whole error;
  // else of the part the data see, the rest being the nominal's.
  bool prediction_complete = true;
  RegionAccuracy measured;   // the samples' configurations (truth: the held-out ones)
  RegionAccuracy workspace;  // the workspace's configurations
};

// In the report's reference frame (the members of FrameView), and in the
// robot's root frame (`root`, where the robot is commanded; the same when
// the reference is the root).
struct FrameAccuracy : FrameView {
  std::string name;   // the frame's name, or a joint's frame by its link (URDF) or joint name
  std::string joint;  // the joint whose frame it is, or that it hangs on ("" for the root)
  bool setup = false;  // a frame of the measurement set-up
  bool point = false;  // a set-up frame used as a point (its rotation not calibrated): orientation not judged
  bool moved = false;  // some free value moves it (else it keeps its nominal pose)
  FrameView root;
};

struct FrameAccuracyReport {
  // The frame the poses are compared in: a set-up frame at the root that
  // the first dataset measures from (a tracker: the robot's base then sits
  // where the data put it, as the instrument sees the cell), else "root".
  std::string reference = "root";
  std::string workspace_source;  // how the workspace's configurations were drawn
  std::vector<FrameAccuracy> frames;
  // Frames whose pose the data do not determine though free values move them.
  int undetermined = 0;
  // The measured frames whose predicted error over the workspace is more
  // than kExtrapolation times that over the configurations measured: the
  // data determine the model only near where they were taken (a sentence each).
  std::vector<std::string> extrapolation;
};
inline constexpr double kExtrapolation = 3.0;

// `workspace`: configurations (every model variable) over which the user
// will command the robot. Relative tolerance of "determined": the unseen
// part of a frame's scaled pose Jacobian below 1e-6 of the whole.
FrameAccuracyReport AnalyzeFrameAccuracy(const CalibrationProblem& problem,
                                         const AnalyzedRun& run,
                                         const std::vector<std::vector<double>>& workspace,
                                         const std::string& workspace_source);

nlohmann::json FrameAccuracyJson(const FrameAccuracyReport& report);

// Per configuration of a workspace, where a frame the datasets measure (a
// reflector, a fingertip, a probe) sits in the robot's root frame under the
// calibrated values, and the covariance's 1-sigma position there,
// sqrt(trace C_p): what RegionAccuracy::position_std_m is the rms of (the
// root view of FrameAccuracy::workspace), for a picture of where the
// calibrated robot is how accurate.
struct WorkspacePrediction {
  std::string frame;
  bool predicted = false;  // the covariance exists (else no sigma)
  // The data determine the frame's position and the covariance covers every
  // unseen combination that moves it: else sigma is the part the data see.
  bool complete = true;
  std::vector<Eigen::Vector3d> position_m;
  std::vector<double> position_std_m;
};
// One per distinct frame at the end of a dataset's measured path, in dataset order.
std::vector<WorkspacePrediction> PredictMeasuredFrames(const CalibrationProblem& problem,
                                                       const AnalyzedRun& run,
                                                       const FrameAccuracyReport& report,
                                                       const std::vector<std::vector<double>>& workspace);

// One line per frame that is not determined (the report), and all of them
// in one line (the console; empty when every frame is determined).
std::vector<std::string> UndeterminedFrameWarnings(const FrameAccuracyReport& report);
std::string UndeterminedFramesLine(const FrameAccuracyReport& report);
// A line per frame for the console: determined or not, the predicted
// workspace accuracy and, on simulated data, nominal and calibrated against
// the truth.
std::vector<std::string> FrameAccuracyLines(const FrameAccuracyReport& report);

}  // namespace calib
