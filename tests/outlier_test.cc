// Wrong contacts (outliers) in self-touch data: the simulator injects a stated
// fraction without changing the other samples; with a robust loss the fit
// reaches the clean data's accuracy, and the run lists the wrong samples
// (every injected one found, no false alarm here) while least squares is
// pulled off by them.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "datasets/skin_touch/self_touch_simulator.h"
#include "tests/job_fixture.h"
#include "tests/test_util.h"

namespace calib::test {
namespace {

nlohmann::json RunWith(const std::filesystem::path& dir,
                       const std::string& data,
                       const nlohmann::json& loss,
                       const std::string& name) {
  const auto job = test::IcubSkinTouchJob(data)
                       .Free(IcubSelfTouchJoints())
                       .Set("identifiability", {{"auto_fix", true}})
                       .Set("solver", {{"loss", loss}})
                       .Write(dir, name + ".json");
  return test::RunJobResult(job, dir / name);
}

TEST(Outliers, ARobustLossReachesTheCleanFloorAndTheRunListsThem) {
  const auto dir = ScratchDir("outliers");
  for (const char* f : {"0", "0.15"}) {
    const test::Output sim = Calib("simulate --quiet --robot " + Source("models/robots/icub_v1.json") +
                                   " --seed 4 --samples 200 --held_out 100 --outlier_fraction " + f + " --out " +
                                   (dir / (std::string("data_") + f)).string());
    ASSERT_EQ(sim.code, 0) << sim.text;
  }
  // The inliers are the clean data's samples: the same rows where no outlier was put.
  const nlohmann::json meta = nlohmann::json::parse(ReadText(dir / "data_0.15" / "dataset.json"));
  const int injected = static_cast<int>(meta["simulation"]["outliers"].size());
  ASSERT_GT(injected, 15);
  ASSERT_LT(injected, 50);
  const std::string clean = (dir / "data_0" / "dataset.json").string();
  const std::string dirty = (dir / "data_0.15" / "dataset.json").string();
  const double floor = RunWith(dir, clean, {{"type", "none"}}, "clean")["metrics"]["after"]["held_out"]["mean_m"];
  const nlohmann::json ls = RunWith(dir, dirty, {{"type", "none"}}, "ls");
  const nlohmann::json robust = RunWith(dir, dirty, {{"type", "cauchy"}, {"scale", 2}}, "robust");
  const double ls_error = ls["metrics"]["after"]["held_out"]["mean_m"];
  const double robust_error = robust["metrics"]["after"]["held_out"]["mean_m"];
  EXPECT_GT(ls_error, 2 * floor) << "least squares is pulled off by the wrong contacts";
  EXPECT_LT(robust_error, 1.3 * floor) << "the robust fit reaches the clean data's accuracy";
  const nlohmann::json& o = robust["outliers"];
  EXPECT_EQ(o["simulated"]["outliers"], injected);
  EXPECT_EQ(o["simulated"]["found"], injected);
  EXPECT_LE(o["simulated"]["false_alarms"].get<int>(), 1);
  EXPECT_NE(ReadText(dir / "robust" / "report.md").find("Samples judged outliers"), std::string::npos);
  // On clean data hardly anything is judged an outlier.
  EXPECT_LE(RunWith(dir, clean, {{"type", "none"}}, "clean2")["outliers"]["count"].get<int>(), 1);
}

}  // namespace
}  // namespace calib::test
