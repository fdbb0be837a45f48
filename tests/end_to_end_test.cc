// End to end: truth -> simulate -> perturb -> solve -> compare. Fixed seeds.
#include <gtest/gtest.h>

#include "calib/engine/job.h"
#include "calib/engine/solve.h"
#include "datasets/io/robot_io.h"
#include "datasets/skin_touch/self_touch_simulator.h"
#include "tests/job_fixture.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::ScratchDir;
using test::Source;

// The seed's 12 joints plus the two torso-yaw links between the shoulders, so
// that the model can represent the (fully perturbed) truth exactly.
std::vector<std::string> SeedChain() {
  std::vector<std::string> joints = {"l_torso_yaw", "r_torso_yaw"};
  joints.insert(joints.end(), IcubSelfTouchJoints().begin(), IcubSelfTouchJoints().end());
  return joints;
}
const std::vector<std::string> kSeedChain = SeedChain();

std::filesystem::path Simulate(const SelfTouchOptions& o, const std::string& name) {
  const std::filesystem::path dir = ScratchDir(name);
  const RobotModel nominal = LoadRobotModel(Source("models/robots/icub_v1.json"));
  const SelfTouchSimulation sim = SimulateSelfTouch(nominal, o);
  EXPECT_EQ(static_cast<int>(sim.samples.size()), o.num_samples);
  EXPECT_EQ(static_cast<int>(sim.held_out.size()), o.num_held_out);
  WriteSelfTouchDataset({dir, dir, Source("models/robots/icub_v1.json")}, nominal, o, sim);
  return dir;
}

// 150 touches and 60 held out, at the simulator's default noise, from seed 5.
SelfTouchOptions NoisyTouches() {
  SelfTouchOptions o;
  o.num_samples = 150;
  o.num_held_out = 60;
  o.seed = 5;
  return o;
}

// The seed chain calibrated from `robot` on the dataset in `data`, with the
// top-level keys of `extra` added.
RunResult RunJob(const std::filesystem::path& data,
                 const std::string& robot,
                 const nlohmann::json& extra = nlohmann::json::object(),
                 const nlohmann::json& solver = {{"max_iterations", 500}}) {
  nlohmann::json job =
      test::JobBuilder(robot).Dataset("skin_touch", "dataset.json").Free(kSeedChain).Set("solver", solver).json();
  job.update(extra);
  const std::filesystem::path file =
      test::WriteJson(data / ("job" + std::to_string(std::hash<std::string>()(job.dump())) + ".json"), job);
  const CalibrationProblem problem = LoadJob(file, SilentReporter());
  return Run(problem, problem.parameters, SilentReporter());
}

TEST(EndToEnd, PerturbedStartsReachTheNoiseFloorOnHeldOutTouches) {
  const auto data = Simulate(NoisyTouches(), "noisy");
  // The floor: the same estimator started at the true parameters.
  const RunResult floor = RunJob(data, (data / "truth.json").string());
  ASSERT_GE(floor.best, 0);
  const double floor_m = floor.trials[0].after.held_out.mean_m;
  EXPECT_LT(floor_m, 1.2e-3);  // below the per-sample noise (~1.2 mm per axis)

  const RunResult run = RunJob(
      data, Source("models/robots/icub_v1.json"), {{"perturbation", {{"fraction", 0.1}, {"trials", 3}, {"seed", 9}}}});
  ASSERT_EQ(run.trials.size(), 3u);
  for (const TrialResult& t : run.trials) {
    EXPECT_TRUE(t.converged) << t.message;
    EXPECT_GT(t.before.held_out.mean_m, 0.02);  // 10 % perturbation: centimetres off
    EXPECT_NEAR(t.after.held_out.mean_m, floor_m, 0.05 * floor_m);
    EXPECT_NEAR(t.after.all.mean_m, floor.trials[0].after.all.mean_m, 1e-3 * floor_m + 1e-6);
  }
}

TEST(EndToEnd, NoiseFreeDataIsFittedExactly) {
  SelfTouchOptions o;
  o.num_samples = 120;
  o.num_held_out = 40;
  o.seed = 6;
  o.encoder_sigma_rad = 0;
  o.contact_offset_m = 0;        // touch exactly at a taxel ...
  o.activation_radius_m = 1e-4;  // ... and only that taxel fires
  const auto data = Simulate(o, "exact");
  const RunResult run = RunJob(data, Source("models/robots/icub_v1.json"));
  ASSERT_GE(run.best, 0);
  const TrialResult& t = run.trials[run.best];
  EXPECT_GT(t.before.held_out.mean_m, 5e-3);
  EXPECT_LT(t.after.all.max_m, 1e-6);
  EXPECT_LT(t.after.held_out.max_m, 1e-5);
}

TEST(EndToEnd, SumOfNormsLossOfTheSeedConvergesToo) {
  const auto data = Simulate(NoisyTouches(), "l1");
  const RunResult l2 = RunJob(data, Source("models/robots/icub_v1.json"));
  const RunResult l1 = RunJob(data,
                              Source("models/robots/icub_v1.json"),
                              nlohmann::json::object(),
                              {{"max_iterations", 500}, {"loss", {{"type", "sum_of_norms"}}}});
  ASSERT_GE(l1.best, 0);
  ASSERT_GE(l2.best, 0);
  // Eq. (3) minimises the sum of distances, so its mean sample error is not
  // above the least-squares one; both land near the same floor held-out.
  EXPECT_LE(l1.trials[0].after.all.mean_m, l2.trials[0].after.all.mean_m + 1e-9);
  EXPECT_LT(l1.trials[0].after.held_out.mean_m, 1.5 * l2.trials[0].after.held_out.mean_m);
}

}  // namespace
}  // namespace calib
