// Seed 002 end to end on the simulator: cube placements -> camera_arm
// calibration -> test touches. Every method beats the uncalibrated system in
// both experiments, and with the non-geometric effects switched off the
// parametric model reaches the sensing noise floor.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/job_fixture.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Calib;
using test::Output;
using test::ScratchDir;
using test::Source;
using test::WriteFile;

nlohmann::json RunExperiment(const std::filesystem::path& dir, const std::string& protocol) {
  const auto job = test::OneDatasetJob(Source("models/robots/arms_robot.json"), "camera_arm", "data/dataset.json")
                       .Free({"camera", "neck_*", "wam_*"})
                       .Set("identifiability", {{"auto_fix", true}})
                       .Set("solver", {{"max_iterations", 3000}})
                       .Set("evaluation", {{"protocol", protocol}, {"scenario", "data/scenario.json"}})
                       .Write(dir, protocol + ".json");
  nlohmann::json r = test::RunJobResult(job, dir / protocol);
  EXPECT_TRUE(std::filesystem::exists(dir / protocol / "knn_map.json"));
  return r["evaluation"];
}

TEST(HandEye, EveryMethodBeatsTheUncalibratedSystem) {
  const auto dir = ScratchDir("full");
  const Output sim = Calib("simulate --quiet --scenario hand_eye --seed 3 --robot " +
                           Source("models/robots/arms_robot.json") + " --out " + (dir / "data").string());
  ASSERT_EQ(sim.code, 0) << sim.text;
  for (const char* protocol : {"seed2_top_down", "seed2_side"}) {
    const nlohmann::json e = RunExperiment(dir, protocol);
    ASSERT_GE(e["tests"].get<int>(), 7) << protocol;
    const double uncal = e["uncalibrated_m"];
    EXPECT_GT(uncal, 0.03) << protocol;  // centimetres, as in the seed
    for (const char* m : {"knn_m", "parametric_m", "hybrid_m"}) {
      EXPECT_LT(e[m].get<double>(), 0.5 * uncal) << protocol << " " << m;
    }
  }
}

TEST(HandEye, WithoutNonGeometricErrorsTheModelReachesTheNoiseFloor) {
  const auto dir = ScratchDir("geometric");
  const Output sim =
      Calib("simulate --quiet --scenario hand_eye --seed 4 --compliance_factor 0 --stretch_factor 0 --robot " +
            Source("models/robots/arms_robot.json") + " --out " + (dir / "data").string());
  ASSERT_EQ(sim.code, 0) << sim.text;
  const nlohmann::json e = RunExperiment(dir, "seed2_top_down");
  // Stereo noise at ~1.2 m is ~3-4 mm in depth; geometry alone is what the
  // parametric model describes, so it lands at that level, below the map.
  EXPECT_LT(e["parametric_m"].get<double>(), 0.006);
  EXPECT_LE(e["parametric_m"].get<double>(), e["knn_m"].get<double>());
}

TEST(HandEye, CorrectAppliesTheSavedMap) {
  const auto dir = ScratchDir("correct");
  ASSERT_EQ(Calib("simulate --quiet --scenario hand_eye --seed 5 --robot " + Source("models/robots/arms_robot.json") +
                  " --out " + (dir / "data").string())
                .code,
            0);
  RunExperiment(dir, "seed2_top_down");
  nlohmann::json map;
  std::ifstream(dir / "seed2_top_down" / "knn_map.json") >> map;
  // A point sensed exactly where a calibration sample was sensed goes (almost
  // entirely, by the 1/(d + eps) weights) to that sample's arm position.
  const nlohmann::json& s = map["samples"][0];
  WriteFile(dir / "points.csv",
            "x,y,z,grasp,yaw_rad\n" + std::to_string(s["sensed"][0].get<double>()) + "," +
                std::to_string(s["sensed"][1].get<double>()) + "," + std::to_string(s["sensed"][2].get<double>()) +
                ",top,0\n");
  const Output out = Calib("correct --points " + (dir / "points.csv").string() + " --map " +
                           (dir / "seed2_top_down" / "knn_map.json").string() + " --out " + (dir / "out.csv").string());
  ASSERT_EQ(out.code, 0) << out.text;
  std::ifstream in(dir / "out.csv");
  std::string line, last;
  while (std::getline(in, line)) last = line;
  double c[3];
  ASSERT_EQ(std::sscanf(last.c_str() + last.find(",top,0,") + 7, "%lf,%lf,%lf", &c[0], &c[1], &c[2]), 3) << last;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(c[i], s["arm"][i].get<double>(), 2e-4);
  // Bad input: a points file without the columns fails and writes nothing.
  WriteFile(dir / "bad.csv", "a,b\n1,2\n");
  EXPECT_EQ(Calib("correct --points " + (dir / "bad.csv").string() + " --map " +
                  (dir / "seed2_top_down" / "knn_map.json").string() + " --out " + (dir / "bad_out.csv").string())
                .code,
            2);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad_out.csv"));
}

TEST(HandEye, BadEvaluationBlockIsRejectedBeforeTheFit) {
  const auto dir = ScratchDir("bad");
  test::OneDatasetJob(
      Source("models/robots/arms_robot.json"), "camera_arm", Source("datasets/data/arms_cube/dataset.json"))
      .Free({"camera"})
      .Set("evaluation", {{"protocol", "seed2_diagonal"}, {"scenario", "s.json"}})
      .Write(dir);
  const Output out = Calib("run " + (dir / "job.json").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(out.code, 2);
  EXPECT_NE(out.text.find("evaluation.protocol"), std::string::npos) << out.text;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

}  // namespace
}  // namespace calib
