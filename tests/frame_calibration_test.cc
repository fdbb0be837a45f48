// Frames as parameters: the unknown 6-DOF pose of a fixed external sensor
// (a laser tracker watching a point on the tool) is recovered together with
// the arm's DH values, through the rotation manifold and the inverse frame
// step of the kinematic path.
#include <gtest/gtest.h>

#include <random>

#include "calib/analysis/analysis.h"
#include "calib/engine/job.h"
#include "datasets/io/robot_io.h"
#include "datasets/position/position_dataset.h"
#include "models/kinematic_path.h"
#include "tests/job_fixture.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::ScratchDir;
using test::WriteFile;

nlohmann::json Arm(const std::vector<double>& tracker_xyz, const std::vector<double>& tracker_rpy, double a2) {
  return {{"name", "tracked_arm"},
          {"joints",
           {{{"name", "j1"}, {"a", 0.05}, {"d", 0.3}, {"alpha", M_PI / 2}, {"offset", 0.1}, {"limits", {-3, 3}}},
            {{"name", "j2"}, {"a", a2}, {"d", 0.02}, {"alpha", 0.0}, {"offset", 0.3}, {"limits", {-3, 3}}},
            {{"name", "j3"}, {"a", 0.2}, {"d", -0.01}, {"alpha", -M_PI / 2}, {"offset", -0.2}, {"limits", {-3, 3}}}}},
          {"chains", {{{"name", "arm"}, {"joints", {"j1", "j2", "j3"}}}}},
          {"frames",
           {{{"name", "reflector"}, {"parent", "j3"}, {"transform", {{"xyz", {0.05, 0.02, 0.03}}}}},
            {{"name", "tracker"}, {"parent", "root"}, {"transform", {{"xyz", tracker_xyz}, {"rpy", tracker_rpy}}}}}}};
}

TEST(FrameCalibration, FixedExternalSensorPoseIsRecovered) {
  const auto dir = ScratchDir("tracker");
  // Truth: tracker 1.5 m away, turned; the nominal guess is 2 cm and ~3 deg off,
  // and the arm's second link is 3 mm long.
  WriteFile(dir / "truth.json", Arm({1.5, 0.2, 0.3}, {0.1, -0.2, 2.8}, 0.253).dump());
  WriteFile(dir / "robot.json", Arm({1.52, 0.19, 0.31}, {0.13, -0.17, 2.85}, 0.25).dump());
  const RobotModel truth = LoadRobotModel(dir / "truth.json");
  Attachment tracker, reflector;
  ASSERT_TRUE(truth.FrameAttachment("tracker", &tracker));
  ASSERT_TRUE(truth.FrameAttachment("reflector", &reflector));
  const KinematicPath path(truth, tracker, reflector);  // inverse tracker pose, then the arm
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(-2.5, 2.5);
  std::vector<PositionSample> samples;
  for (int s = 0; s < 60; ++s) {
    PositionSample p;
    for (size_t v = 0; v < truth.variables.size(); ++v) p.q.push_back(angle(rng));
    p.p = path.Evaluate(truth, p.q.data()).topRightCorner<3, 1>();
    samples.push_back(p);
  }
  WriteSampleCsv(dir / "samples.csv", truth, PositionColumns(), samples, "tracker test");
  // From the rough nominal tracker pose, not the registration the data give.
  const auto file =
      test::JobBuilder("robot.json")
          .Set("initial_guess", false)
          .Dataset("position", "dataset.json")
          .JsonFile("dataset.json",
                    nlohmann::json{{"kind", "position"},
                                   {"frame", "reflector"},
                                   {"reference_frame", "tracker"},
                                   {"samples", "samples.csv"},
                                   {"position_sigma_m", 1e-4},
                                   {"truth", "truth.json"}})
          .Free({"tracker", "j2.a", "j3"})
          .Set("identifiability", {{"auto_fix", true}})
          .Set("solver", {{"max_iterations", 200}, {"function_tolerance", 1e-14}, {"parameter_tolerance", 1e-14}})
          .Write(dir);
  const CalibrationProblem job = LoadJob(file, SilentReporter());
  EXPECT_EQ(job.parameters.NumFree(), 6 + 1 + 4);
  const AnalyzedRun run = RunAndAnalyze(job, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  const TrialResult& best = run.run.trials[run.run.best];
  EXPECT_GT(best.before.all.mean_m, 0.01);
  EXPECT_LT(best.after.all.max_m, 1e-7);
  // A point on the last link leaves one of j3's values unseen (auto-fixed);
  // the tracker pose and j2.a are identifiable and recovered.
  EXPECT_EQ(run.auto_fixed.size(), 1u);
  const std::vector<Coordinate> coords = Coordinates(job.layout);
  const std::vector<double> error = CoordinateValues(job.layout, best.final, truth.Values());
  const std::vector<double> zero = CoordinateValues(job.layout, truth.Values(), truth.Values());
  for (size_t k = 0; k < coords.size(); ++k) {
    if (coords[k].name.rfind("tracker.", 0) == 0 || coords[k].name == "j2.a") {
      EXPECT_NEAR(error[k], zero[k], 1e-6) << coords[k].name;
    }
  }
  // The covariance covers the tracker rotation in its tangent coordinates (rad).
  ASSERT_TRUE(run.at_solution.covariance.ok) << run.at_solution.covariance.message;
  bool has_rx = false;
  for (const std::string& p : run.at_solution.covariance.parameters) has_rx |= p == "tracker.rx";
  EXPECT_TRUE(has_rx);
}

TEST(FrameCalibration, BoundsOnRotationsAreRejected) {
  const auto dir = ScratchDir("reject");
  WriteFile(dir / "robot.json", Arm({1.5, 0.2, 0.3}, {0.1, -0.2, 2.8}, 0.25).dump());
  WriteFile(dir / "samples.csv", "j1,j2,j3,x,y,z\n0,0,0,1,1,1\n");
  const auto file =
      test::JobBuilder("robot.json")
          .Dataset("position", "dataset.json")
          .JsonFile("dataset.json",
                    nlohmann::json{{"kind", "position"}, {"frame", "reflector"}, {"samples", "samples.csv"}})
          .Free({"tracker"})
          .Parameter("bounds", {{"tracker.rx", {-0.1, 0.1}}})
          .Write(dir);
  try {
    LoadJob(file, SilentReporter());
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tracker.rx is a rotation"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace calib
