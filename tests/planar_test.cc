// The planar-contact kind: its residual against numeric differences, what one
// plane cannot see (motion within it, rotation about its normal) and that
// three non-parallel planes see it all, planes estimated as parameter blocks
// with their covariance, Monte Carlo through the kind's own resampling, and
// its loader's errors.
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "calib/analysis/analysis.h"
#include "calib/analysis/monte_carlo.h"
#include "calib/engine/job.h"
#include "datasets/io/robot_io.h"
#include "datasets/planar/planar_simulator.h"
#include "models/base/errors.h"
#include "problems/point/point_kind.h"
#include "tests/monte_carlo_check.h"
#include "tests/path_costs.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Output;
using test::ScratchDir;
using test::Source;
using test::WriteFile;

RobotModel Ur5() { return LoadRobotModel(Source("models/robots/ur5_probe.json")); }

// The simulated touches of `sim` as an in-memory planar dataset `name`,
// measured by `nominal`'s probe, each with the simulation's noise.
Dataset TouchesOfThePlanes(const std::string& name, const RobotModel& nominal, const PlanarSimulation& sim) {
  std::vector<PlaneSample> data;
  for (const PlanarTouch& t : sim.samples) {
    data.push_back({t.q, t.plane, t.distance_m, t.weight, NoiseModel::Isotropic(sim.position_sigma_m, 1)});
  }
  return InMemoryDataset(
      name, MakePlanarBuilder(FramePath(nominal, "world", "probe"), sim.planes, std::move(data), LossOptions()));
}

// A simulated planar problem in memory: the robot's mounting ("world") free,
// the planes held at their (known) values.
CalibrationProblem PlanarProblem(const std::vector<std::string>& touch,
                                 int samples,
                                 uint64_t seed,
                                 const std::vector<std::string>& free) {
  const RobotModel nominal = Ur5();
  PlanarScenario s;
  s.seed = seed;
  s.samples = samples;
  s.held_out = 40;
  s.touch = touch;
  s.planes = {{"table", Eigen::Vector3d::UnitZ(), 0.0},
              {"front", Eigen::Vector3d::UnitX(), 0.5},
              {"side", Eigen::Vector3d::UnitY(), -0.45}};
  const PlanarSimulation sim = SimulatePlanar(nominal, s, SilentReporter());
  Dataset d = TouchesOfThePlanes("planes", nominal, sim);
  d.truth = std::make_shared<RobotModel>(sim.truth);
  for (const PlanarTouch& t : sim.held_out) d.held_out.push_back(t.q);
  for (const Plane& p : s.planes) {
    d.own_truth.push_back({p.normal.x(), p.normal.y(), p.normal.z()});
    d.own_truth.push_back({p.offset_m});
  }
  CalibrationProblem problem = MakeProblem(std::make_shared<RobotModel>(nominal), {d});
  for (const std::string& pattern : free) {
    for (const Coordinate& c : MatchParameters(problem.layout, pattern))
      problem.parameters.free[c.block][c.index] = true;
  }
  return problem;
}

bool OnlyTerms(const Combination& c, const std::vector<std::string>& allowed) {
  for (const Term& t : c.terms) {
    if (std::find(allowed.begin(), allowed.end(), t.name) == allowed.end() && std::abs(t.coefficient) > 1e-6) {
      return false;
    }
  }
  return true;
}

TEST(Planar, ResidualJacobianMatchesNumericDifferences) {
  const RobotModel m = Ur5();
  const auto path = FramePath(m, "world", "probe");
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-2.0, 2.0);
  const std::vector<double> normal = {0.6, 0.0, 0.8}, offset = {0.12};
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<double> q(m.variables.size());
    for (double& x : q) x = trial == 0 ? 0.0 : angle(rng);
    const auto cost = test::PlaneCost(path, q, 0.001, 1.0 / 5e-5, Derivatives::kChainAutodiff);
    std::vector<const double*> blocks;
    for (int b : path->blocks()) blocks.push_back(m.BlockData(b));
    blocks.push_back(normal.data());
    blocks.push_back(offset.data());
    double scale = 0, worst = 0;
    const ceres::GradientChecker::ProbeResults results = test::ProbeAgainstNumeric(*cost, blocks, &scale, &worst);
    EXPECT_GT(scale, 1.0);
    EXPECT_LT(worst, 1e-6 * scale) << results.error_log;
  }
}

TEST(Planar, OnePlaneCannotSeeMotionWithinItNorRotationAboutItsNormal) {
  const CalibrationProblem problem = PlanarProblem({"table"}, 80, 3, {"world"});
  const Identifiability id = AnalyzeAt(problem, problem.initial, problem.parameters).identifiability;
  ASSERT_EQ(id.columns.size(), 6u);
  EXPECT_EQ(id.rank, 3);
  ASSERT_EQ(id.unidentifiable.size(), 3u);
  // The table's normal is z: x, y and the rotation about z are unseen; z and
  // the tilts about x and y are seen.
  for (const Combination& c : id.unidentifiable) {
    EXPECT_TRUE(OnlyTerms(c, {"world.tx", "world.ty", "world.rz"})) << c.words;
  }
  std::vector<std::string> base;
  for (int b : id.base) base.push_back(id.columns[b].name);
  std::sort(base.begin(), base.end());
  EXPECT_EQ(base, (std::vector<std::string>{"world.rx", "world.ry", "world.tz"}));
}

TEST(Planar, ThreeNonParallelPlanesRecoverTheMounting) {
  const CalibrationProblem problem = PlanarProblem({}, 150, 4, {"world"});
  const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  EXPECT_EQ(run.at_solution.identifiability.rank, 6);
  EXPECT_TRUE(run.at_solution.identifiability.unidentifiable.empty());
  const CovarianceReport& cov = run.at_solution.covariance;
  ASSERT_TRUE(cov.ok) << cov.message;
  // The estimate lands on the true mounting within its std (a few sigma: the
  // arm's own small DH errors are not free, so a little bias remains).
  const ParameterValues truth = *TruthValues(problem);
  const std::vector<double> e = CoordinateValues(problem.layout, run.run.trials[run.run.best].final, truth);
  const std::vector<Coordinate> coords = Coordinates(problem.layout);
  for (size_t i = 0; i < cov.parameters.size(); ++i) {
    for (size_t k = 0; k < coords.size(); ++k) {
      if (coords[k].name != cov.parameters[i]) continue;
      const double truth_k = CoordinateValues(problem.layout, truth, truth)[k];
      EXPECT_LT(std::abs(e[k] - truth_k), std::max(6 * cov.std[i], coords[k].length ? 5e-4 : 1e-3))
          << cov.parameters[i];
    }
  }
  EXPECT_GT(run.run.trials[run.run.best].before.held_out.mean_m, 5e-3);
  EXPECT_LT(run.run.trials[run.run.best].after.held_out.mean_m, 2e-3);
}

TEST(Planar, PlanesAreEstimatedBlocksWithACovariance) {
  // The robot is known; the three planes start off by up to 1 cm.
  PlanarScenario s;
  s.seed = 5;
  s.samples = 150;
  s.held_out = 0;
  s.frame_translation_m = s.frame_rotation_rad = s.length_perturbation_m = s.angle_perturbation_rad = 0;
  s.plane_guess_error_m = 0.01;
  s.planes = {{"table", Eigen::Vector3d::UnitZ(), 0.0},
              {"front", Eigen::Vector3d::UnitX(), 0.5},
              {"side", Eigen::Vector3d::UnitY(), -0.45}};
  const RobotModel nominal = Ur5();
  const PlanarSimulation sim = SimulatePlanar(nominal, s, SilentReporter());
  Dataset d = TouchesOfThePlanes("fixture", nominal, sim);
  CalibrationProblem problem = MakeProblem(std::make_shared<RobotModel>(nominal), {d});
  for (const char* plane : {"table", "front", "side"}) {
    for (const Coordinate& c : MatchParameters(problem.layout, plane)) problem.parameters.free[c.block][c.index] = true;
  }
  EXPECT_EQ(problem.parameters.NumFree(), 9);  // two normal directions and an offset each
  const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  EXPECT_EQ(run.at_solution.identifiability.rank, 9);
  const CovarianceReport& cov = run.at_solution.covariance;
  ASSERT_TRUE(cov.ok) << cov.message;
  const ParameterValues& x = run.run.trials[run.run.best].final;
  for (size_t p = 0; p < s.planes.size(); ++p) {
    const int normal = problem.layout.Find(s.planes[p].name + ".normal");
    const int offset = problem.layout.Find(s.planes[p].name + ".offset");
    ASSERT_GE(normal, 0);
    EXPECT_NEAR(Eigen::Map<const Eigen::Vector3d>(x[normal].data()).norm(), 1.0, 1e-12);  // stays on the sphere
    const auto sd = std::find(cov.parameters.begin(), cov.parameters.end(), s.planes[p].name + ".d");
    ASSERT_NE(sd, cov.parameters.end());
    EXPECT_LT(std::abs(x[offset][0] - s.planes[p].offset_m), 5 * cov.std[sd - cov.parameters.begin()])
        << s.planes[p].name;
    EXPECT_GT(std::abs(sim.planes[p].offset_m - s.planes[p].offset_m), 1e-4) << "the start was off";
  }
}

TEST(Planar, MonteCarloResamplesThroughTheKind) {
  CalibrationProblem problem = PlanarProblem({}, 120, 6, {"world"});
  MonteCarloOptions o;
  o.draws = 60;
  o.seed = 2;
  const MonteCarloResult r = test::ExpectNeesInBand(problem, o, 6);
  EXPECT_NEAR(r.whitened_cost, 1.0, 0.1);
}

TEST(Planar, LoaderErrorsNameTheFileAndField) {
  const auto dir = ScratchDir("bad");
  const std::string meta = R"({"kind": "planar", "frame": "probe", "reference_frame": "world", "samples": "s.csv",
      "position_sigma_m": 1e-4, "planes": PLANES})";
  auto load = [&](const std::string& planes, const std::string& csv) {
    std::string m = meta;
    m.replace(m.find("PLANES"), 6, planes);
    WriteFile(dir / "dataset.json", m);
    WriteFile(dir / "s.csv", csv);
    DatasetSpec spec;
    spec.kind = "planar";
    spec.path = dir / "dataset.json";
    try {
      LoadDataset(spec, Ur5(), SilentReporter());
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string two =
      R"([{"name": "a", "normal": [0, 0, 1], "offset_m": 0}, {"name": "b", "normal": [1, 0, 0], "offset_m": 0.5}])";
  const std::string header = "shoulder_pan,shoulder_lift,elbow,wrist_1,wrist_2,wrist_3";
  EXPECT_NE(load(two, header + ",plane\n0,-1,1,0,0,0,c\n").find("s.csv: line 2, column 'plane': unknown plane 'c'"),
            std::string::npos);
  EXPECT_NE(load(two, header + "\n0,-1,1,0,0,0\n").find("missing column 'plane'"), std::string::npos);
  EXPECT_NE(load(R"([{"name": "a", "normal": [0, 0, 0], "offset_m": 0}])", header + "\n0,-1,1,0,0,0\n")
                .find("dataset.json: planes[0].normal: expected a nonzero vector"),
            std::string::npos);
  EXPECT_NE(
      load(R"([{"name": "a", "normal": [0, 0, 1], "offset_m": 0}, {"name": "a", "normal": [0, 0, 1], "offset_m": 1}])",
           header + "\n0,-1,1,0,0,0\n")
          .find("two planes are named 'a'"),
      std::string::npos);
  // One plane needs no plane column.
  EXPECT_EQ(load(R"([{"name": "a", "normal": [0, 0, 1], "offset_m": 0}])", header + "\n0,-1,1,0,0,0\n"), "");
}

TEST(Planar, ExampleJobsRunEndToEnd) {
  const auto dir = ScratchDir("examples");
  // Not --quiet: the warning on what the table cannot see is checked.
  const Output table = test::Calib("run " + Source("examples/planar/table.json") + " --out " + (dir / "table").string());
  ASSERT_EQ(table.code, 0) << table.text;
  EXPECT_NE(table.text.find("world.tx is not seen at all"), std::string::npos) << table.text;
  EXPECT_NE(table.text.find("rank 3 of 6"), std::string::npos) << table.text;
  const Output corner = test::Calib("run --quiet " + Source("examples/planar/corner.json") +
                                    " --out " + (dir / "corner").string());
  ASSERT_EQ(corner.code, 0) << corner.text;
  EXPECT_NE(corner.text.find("rank 6 of 6"), std::string::npos) << corner.text;
  EXPECT_NE(test::ReadText(dir / "corner" / "report.md").find("Covariance of the identifiable parameters"),
            std::string::npos);
}

}  // namespace
}  // namespace calib
