// Is the reported covariance honest on datasets nobody tuned it on? Whole
// self-touch datasets drawn from the simulator (truth, touches, skin
// activation, encoders) with seeds this test chooses, each calibrated by the
// seed-000 jobs as shipped (examples/seed1/exp1.json: per-sample skin noise,
// propagated encoder noise, bias correction; exp1_eiv.json: joint
// corrections), each estimate compared with its truth-equivalent by the std
// the run reports. Labelled slow: twenty simulations of 500 self-touches.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "calib/analysis/region_bias.h"
#include "calib/analysis/simulator_draws.h"
#include "calib/engine/job.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "datasets/scenario.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::ReadText;
using test::ScratchDir;
using test::Source;

// Seeds no figure in the README or the code was tuned on.
constexpr uint64_t kBaseSeed = 4242;
constexpr uint64_t kFirstDrawSeed = 7001;
constexpr int kDraws = 20;

// The job as shipped, reading `dataset` instead of the bundled one.
std::filesystem::path JobOn(const std::string& example, const std::filesystem::path& dataset,
                            const std::filesystem::path& dir) {
  nlohmann::json job = nlohmann::json::parse(ReadText(Source("examples/seed1/" + example)));
  job["robot"] = Source("models/robots/icub_v1.json");
  job["datasets"][0]["path"] = dataset.string();
  const std::filesystem::path file = dir / example;
  test::WriteFile(file, job.dump(1));
  return file;
}

TEST(Honesty, SelfTouchCovarianceHoldsOnFreshSimulatedDatasets) {
  const std::filesystem::path dir = ScratchDir("draws");
  ScenarioOptions o;
  o.seed = kBaseSeed;
  o.robot_file = Source("models/robots/icub_v1.json");
  const SimulatedData base = RunScenario("self_touch", LoadRobotModel(o.robot_file), o, SilentReporter());
  std::filesystem::create_directories(dir / "base");
  base.write(dir / "base", dir / "base");
  const std::vector<std::filesystem::path> jobs = {JobOn("exp1.json", dir / "base" / "dataset.json", dir),
                                                   JobOn("exp1_eiv.json", dir / "base" / "dataset.json", dir)};
  SimulatorDrawOptions options;
  options.draws = kDraws;
  options.first_seed = kFirstDrawSeed;
  options.threads = 2;
  struct : Reporter {
    void Progress(const std::string& line) override { std::fprintf(stderr, "%s\n", line.c_str()); }
    void Warning(const std::string& text) override { std::fprintf(stderr, "%s\n", text.c_str()); }
  } progress;
  const SimulatorDrawResult r = RunSimulatorDraws(jobs, options, progress);
  std::printf("%s", SimulatorDrawTable(r).c_str());
  ASSERT_EQ(r.jobs.size(), 2u);
  for (const JobHonesty& h : r.jobs) {
    SCOPED_TRACE(h.job);
    EXPECT_EQ(h.runs, kDraws);
    EXPECT_EQ(h.values, h.runs * 47);  // the 47 identifiable values of the 48 (rank 47)
    EXPECT_LE(h.pooled_rms_z, 1.2);
    EXPECT_GE(h.pooled_rms_z, 0.8);  // not honest either: error bars far too wide
    EXPECT_LE(h.beyond_3_sigma, 3 * h.gaussian_beyond_3_sigma);
    // The base set's pivot may hold another value of the unseen combination
    // from one draw to the next (r_wrist_yaw.d or .alpha): counts differ there.
    for (const JobHonesty::Value& v : h.per_value) {
      EXPECT_LE(std::abs(v.mean_z), 1.0) << v.name << " biased by " << v.mean_z << " sigma on average";
    }
  }
}

// The skin's bias by region, against the truth: the taxels' mean is pulled
// inwards at both ends of a patch (opposite signs along it); the contact
// model's estimate is not biased in any region.
TEST(Honesty, ThePatchEndBiasShowsByRegionAndTheContactModelRemovesIt) {
  const std::filesystem::path dir = ScratchDir("regions");
  ScenarioOptions o;
  o.seed = 31;
  o.samples = 2000;
  o.held_out = 1;
  o.options = {{"encoder_sigma_rad", 0.0}};  // the skin's error alone
  o.robot_file = Source("models/robots/icub_v1.json");
  const SimulatedData data = RunScenario("self_touch", LoadRobotModel(o.robot_file), o, SilentReporter());
  std::filesystem::create_directories(dir / "model");
  data.write(dir / "model", dir / "model");
  // The same touches read as the taxels' mean: no activation radius stated.
  std::filesystem::copy(dir / "model", dir / "mean", std::filesystem::copy_options::recursive);
  nlohmann::json meta = ReadJsonFile(dir / "mean" / "dataset.json");
  meta["taxel_noise"].erase("activation_radius_m");
  meta["taxel_noise"].erase("contact_offset_m");
  WriteJsonFile(dir / "mean" / "dataset.json", meta);
  std::map<std::string, std::vector<RegionResidual>> by;
  for (const char* variant : {"model", "mean"}) {
    const CalibrationProblem job =
        LoadJob(JobOn("exp1.json", dir / variant / "dataset.json", dir / variant), SilentReporter());
    by[variant] = ResidualsByRegion(job, *TruthValues(job), job.parameters);
    ASSERT_EQ(by[variant].size(), 10u);  // two patches, five stretches each
    for (const RegionResidual& g : by[variant]) {
      std::printf("%s %-22s %4d along %+6.0f +- %3.0f um, normal %+5.0f +- %3.0f um, |z| %.1f\n",
                  variant, g.region.c_str(), g.samples, g.mean_m[0] * 1e6, g.standard_error_m[0] * 1e6,
                  g.mean_m[2] * 1e6, g.standard_error_m[2] * 1e6, g.max_abs_z);
    }
  }
  auto find = [](const std::vector<RegionResidual>& v, const std::string& name) {
    for (const RegionResidual& g : v) {
      if (g.region == name) return g;
    }
    ADD_FAILURE() << "no region " << name;
    return RegionResidual{};
  };
  const RegionResidual first = find(by["mean"], "l_forearm_lower 1/5"), last = find(by["mean"], "l_forearm_lower 5/5");
  EXPECT_GT(std::abs(first.mean_m[0]), 4 * first.standard_error_m[0]) << first.mean_m.transpose();
  EXPECT_GT(std::abs(last.mean_m[0]), 4 * last.standard_error_m[0]) << last.mean_m.transpose();
  EXPECT_LT(first.mean_m[0] * last.mean_m[0], 0) << "both ends pulled the same way, not inwards";
  for (const RegionResidual& g : by["model"]) EXPECT_LT(g.max_abs_z, 4.0) << g.region << ": " << g.mean_m.transpose();
}

// A dataset that does not say how it was simulated cannot be drawn again.
TEST(Honesty, ADatasetWithoutItsRecipeIsRefusedByName) {
  const std::filesystem::path dir = ScratchDir("norecipe");
  const std::filesystem::path job = JobOn("exp1.json", Source("datasets/data/icub_selftouch/dataset.json"), dir);
  SimulatorDrawOptions options;
  options.draws = 2;
  try {
    RunSimulatorDraws({job}, options, SilentReporter());
    FAIL() << "a measured-style dataset was drawn again";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("simulation.recipe"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("icub_selftouch/dataset.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace calib
