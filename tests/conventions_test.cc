// Parameterizations on a UR-type arm (joints 2-4 parallel), measured by a
// laser tracker: the true robot (examples/tracker/data_urdf, its joint
// origins perturbed in all six directions) has tilts between the parallel
// axes that standard DH cannot express; Hayati's beta on joints 2 and 3 can.
// Calibrated on the same data, DH stays far above the noise while Hayati
// reaches the floor of the complete URDF-origin model.
#include <gtest/gtest.h>

#include "tests/test_util.h"

namespace calib {
namespace {

using test::Source;

// The variance factor of a job on the URDF example's measurements (without
// their truth, which describes a robot of another structure).
double VarianceFactor(const std::filesystem::path& dir, const std::string& name, const nlohmann::json& robot) {
  const std::string robot_file = (dir / (name + ".json")).string();
  test::WriteFile(robot_file, robot.dump(1));
  const nlohmann::json job = {
      {"accept_implausible", true},  // standard DH cannot hold the tilted parallel axes: a misfit, on purpose
      {"robot", robot_file},
      {"frames",
       {{{"name", "reflector"}, {"parent", "wrist_3_joint"}, {"transform", {{"xyz", {0.03, 0.02, 0.05}}}}},
        {{"name", "tracker"}, {"parent", "root"}}}},
      {"datasets", {{{"name", "tracker"}, {"kind", "position"}, {"path", (dir / "data/dataset.json").string()}}}},
      {"parameters", {{"free", {"*_joint", "tracker", "reflector.tx", "reflector.ty", "reflector.tz"}}}},
      {"identifiability", {{"auto_fix", true}}},
      {"analysis", {{"prefer", {"tracker.*"}}}}};
  test::WriteFile(dir / (name + "_job.json"), job.dump(1));
  const nlohmann::json result = test::RunJobResult(dir / (name + "_job.json"), dir / name);
  return result["trials"][result["best_trial"].get<int>()]["variance_factor"].get<double>();
}

TEST(Conventions, HayatiFitsParallelAxesThatDhCannot) {
  const std::filesystem::path dir = test::ScratchDir("ur");
  std::filesystem::create_directories(dir / "data");
  nlohmann::json meta = nlohmann::json::parse(test::ReadText(Source("examples/tracker/data_urdf/dataset.json")));
  for (const char* key : {"truth", "held_out", "setup_frames", "robot"}) meta.erase(key);
  meta["samples"] = Source("examples/tracker/data_urdf/samples.csv");
  test::WriteFile(dir / "data/dataset.json", meta.dump(1));

  const nlohmann::json hayati = nlohmann::json::parse(test::ReadText(Source("models/robots/ur5_hayati.json")));
  nlohmann::json dh = hayati;
  for (nlohmann::json& j : dh["joints"]) {
    j.erase("convention");
    j.erase("beta");
  }
  // The complete model: the URDF itself.
  nlohmann::json origin_job = nlohmann::json::parse(test::ReadText(Source("examples/tracker/ur5_urdf.json")));
  origin_job["robot"] = Source("models/robots/ur5.urdf");
  origin_job["datasets"][0]["path"] = (dir / "data/dataset.json").string();
  test::WriteFile(dir / "origin_job.json", origin_job.dump(1));
  const nlohmann::json origin = test::RunJobResult(dir / "origin_job.json", dir / "origin");
  const double vf_origin = origin["trials"][0]["variance_factor"].get<double>();

  const double vf_hayati = VarianceFactor(dir, "hayati", hayati);
  const double vf_dh = VarianceFactor(dir, "dh", dh);
  std::printf("variance factor: URDF origins %.3f, Hayati %.3f, standard DH %.3f\n", vf_origin, vf_hayati, vf_dh);
  EXPECT_LT(vf_origin, 1.5);  // the noise and the compliance the simulation adds
  EXPECT_NEAR(vf_hayati, vf_origin, 0.02 * vf_origin);
  EXPECT_GT(vf_dh, 3 * vf_origin);
}

}  // namespace
}  // namespace calib
