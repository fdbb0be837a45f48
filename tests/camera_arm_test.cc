// The camera-arm cube-placement builder (seed 002): with geometric errors only
// it recovers the simulated truth (held-out predictions at the noise floor),
// through the head camera or a fixed external sensor.
#include <gtest/gtest.h>

#include <random>

#include "calib/analysis/analysis.h"
#include "calib/engine/job.h"
#include "datasets/camera_arm/camera_arm_dataset.h"
#include "datasets/io/robot_io.h"
#include "datasets/simulators/inverse_kinematics.h"
#include "datasets/skin_touch/self_touch_simulator.h"
#include "tests/job_fixture.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::ScratchDir;
using test::Source;
using test::WriteFile;

// Placements of the cube at table points (top-down hand), the camera pointed
// at it, measured in `sensor` of the true robot; the truth perturbs every DH
// value and frame of the nominal arms_robot.
std::filesystem::path Placements(const std::string& sensor, double pixel_sigma, const std::string& name) {
  const auto dir = ScratchDir(name);
  const RobotModel nominal = LoadRobotModel(Source("models/robots/arms_robot.json"));
  std::mt19937_64 rng(21);
  RobotModel truth = PerturbRobot(nominal, 0.003, 0.5 * M_PI / 180, &rng);
  for (Frame& f : truth.frames) {
    Eigen::Matrix4d T = f.T_parent_frame();
    T.topRightCorner<3, 1>() += Eigen::Vector3d(0.004, -0.003, 0.005);
    T.topLeftCorner<3, 3>() =
        T.topLeftCorner<3, 3>() * Eigen::AngleAxisd(0.02, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    f.SetTransform(T);
  }
  SaveRobotModel(truth, dir / "truth.json");
  Attachment hand, cam, ext;
  truth.FrameAttachment("hand", &hand);
  truth.FrameAttachment("camera", &cam);
  truth.FrameAttachment(sensor, &ext);
  const KinematicPath to_hand(truth, Attachment(), hand), to_cam(truth, Attachment(), cam), measure(truth, ext, hand);
  std::vector<int> arm = to_hand.Variables(), neck = to_cam.Variables();
  std::vector<double> rest(truth.variables.size(), 0.0);
  const double arm_rest[7] = {0.0, 0.8, 0.0, 1.8, 0.0, 0.5, 0.0};
  for (int k = 0; k < 7; ++k) rest[arm[k]] = arm_rest[k];
  rest[neck[1]] = -0.3;
  Eigen::Matrix3d down;
  down << -1, 0, 0, 0, 1, 0, 0, 0, -1;
  const StereoCamera stereo{1000.0, 0.12, pixel_sigma > 0 ? pixel_sigma : 0.2};
  std::uniform_real_distribution<double> ux(0.4, 0.8), uy(-0.4, 0.4), uz(-0.19, 0.1), uyaw(-0.8, 0.8);
  std::vector<CameraArmSample> samples, held_out;
  IkOptions o;
  while (samples.size() + held_out.size() < 80) {
    const Eigen::Vector3d target(ux(rng), uy(rng), uz(rng));
    std::vector<double> r = rest;
    r[arm[0]] = std::atan2(target.y(), target.x());
    const Eigen::Matrix3d R = Eigen::AngleAxisd(uyaw(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix() * down;
    const IkResult a = SolvePose(truth, {to_hand, arm, r}, target, R, o);
    if (!a.success) continue;
    const IkResult g = SolveGaze(truth, {to_cam, neck, a.q}, target, o);
    if (!g.success) continue;
    CameraArmSample s;
    s.q = g.q;
    const Eigen::Vector3d p = measure.Evaluate(truth, s.q.data()).topRightCorner<3, 1>();
    s.p_camera = pixel_sigma > 0 ? stereo.Sense(p, &rng) : p;
    (samples.size() < 60 ? samples : held_out).push_back(s);
  }
  WriteSampleCsv(dir / "samples.csv", nominal, CameraArmColumns(), samples, "test placements");
  WriteSampleCsv(dir / "held_out.csv", nominal, CameraArmColumns(), held_out, "test placements");
  nlohmann::json meta = {{"kind", "camera_arm"},
                         {"camera_frame", sensor},
                         {"samples", "samples.csv"},
                         {"held_out", "held_out.csv"},
                         {"truth", "truth.json"},
                         {"stereo", StereoJson(stereo)}};
  WriteFile(dir / "dataset.json", meta.dump());
  return dir;
}

AnalyzedRun Calibrate(const std::filesystem::path& dir, const std::vector<std::string>& free) {
  const auto job = test::JobBuilder(Source("models/robots/arms_robot.json"))
                       .Dataset("camera_arm", "dataset.json")
                       .Free(free)
                       .Set("identifiability", {{"auto_fix", true}})
                       .Set("solver",
                            {{"max_iterations", 20000},
                             {"trust_region_strategy", "levenberg_marquardt"},
                             {"function_tolerance", 1e-14},
                             {"parameter_tolerance", 1e-14}})
                       .Write(dir);
  return RunAndAnalyze(LoadJob(job, SilentReporter()), SilentReporter(), false);
}

TEST(CameraArm, HeadCameraPlacementsRecoverTheGeometricTruth) {
  const auto dir = Placements("camera", 0, "head_exact");
  const AnalyzedRun run = Calibrate(dir, {"camera", "neck_*", "wam_*"});
  ASSERT_GE(run.run.best, 0) << run.run.trials[0].termination << " after " << run.run.trials[0].iterations << ": "
                             << run.run.trials[0].message << " " << run.run.trials[0].diagnosis;
  const TrialResult& t = run.run.trials[run.run.best];
  EXPECT_GT(t.before.held_out.mean_m, 0.01);  // centimetres off before
  // Noise-free data are fitted to ~20 um, not to round-off: auto_fix decides at
  // the nominal values, where the exact zeros and right angles of the CAD model
  // make two more directions singular than at the (perturbed) truth, and holds
  // those values at their wrong nominal values (which ones: the base set
  // prefers the camera's and the hand's set-up values). 50 um is 40x below
  // the stereo pair's depth noise at these ranges.
  EXPECT_LT(t.after.all.max_m, 5e-5);
  EXPECT_LT(t.after.held_out.max_m, 5e-5);  // the truth's predictions elsewhere
  EXPECT_FALSE(run.auto_fixed.empty());     // placements cannot see every DH value
}

TEST(CameraArm, StereoNoiseIsWhitenedToTheRightScale) {
  const auto dir = Placements("camera", 0.2, "head_noisy");
  const AnalyzedRun run = Calibrate(dir, {"camera", "neck_*", "wam_*"});
  ASSERT_GE(run.run.best, 0) << run.run.trials[0].termination << " after " << run.run.trials[0].iterations << ": "
                             << run.run.trials[0].message;
  ASSERT_TRUE(run.at_solution.covariance.ok);
  // 2 cost / (m - n) is about 1 when the stereo covariance describes the noise.
  EXPECT_NEAR(run.at_solution.covariance.variance_factor, 1.0, 0.35);
  EXPECT_LT(run.run.trials[run.run.best].after.held_out.mean_m, 0.004);
}

TEST(CameraArm, FixedExternalSensorWorksWithoutANeck) {
  const auto dir = Placements("tracker", 0, "tracker");
  const AnalyzedRun run = Calibrate(dir, {"tracker", "wam_*"});
  ASSERT_GE(run.run.best, 0);
  const TrialResult& t = run.run.trials[run.run.best];
  EXPECT_GT(t.before.held_out.mean_m, 0.005);
  EXPECT_LT(t.after.held_out.max_m, 1e-5);
}

}  // namespace
}  // namespace calib
