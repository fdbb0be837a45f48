// A user's program: a two-link arm measured by a tracker, built in memory
// from the installed headers, calibrated and analysed. Exits 0 when the
// calibration recovers the true link lengths and every dataset kind of the
// library is registered (the libraries were linked whole).
#include <cmath>
#include <cstdio>
#include <random>

#include "calib/analysis/analysis.h"
#include "datasets/dataset.h"
#include "datasets/io/robot_io.h"
#include "problems/position/position_builder.h"

int main() {
  using namespace calib;
  auto arm = [](double a2) {
    nlohmann::json robot = {
        {"name", "two_link"},
        {"joints",
         {{{"name", "j1"}, {"a", 0.3}, {"d", 0.0}, {"alpha", 0.0}, {"offset", 0.0}, {"limits", {-3, 3}}},
          {{"name", "j2"}, {"a", a2}, {"d", 0.0}, {"alpha", 0.0}, {"offset", 0.0}, {"limits", {-3, 3}}}}},
        {"chains", {{{"name", "arm"}, {"joints", {"j1", "j2"}}}}},
        {"frames", {{{"name", "tip"}, {"parent", "j2"}, {"transform", {{"xyz", {0, 0, 0}}}}}}}};
    return RobotModelFromJson(robot, "two_link");
  };
  const RobotModel nominal = arm(0.2), truth = arm(0.205);
  const auto path = FramePath(truth, "root", "tip");
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> angle(-2.5, 2.5);
  std::vector<PointSample> samples;
  for (int i = 0; i < 30; ++i) {
    PointSample s;
    s.q = {angle(rng), angle(rng)};
    s.target = path->Evaluate(truth, s.q.data()).topRightCorner<3, 1>();
    s.noise = NoiseModel::Isotropic(1e-5);
    samples.push_back(s);
  }
  CalibrationProblem problem =
      MakeProblem(std::make_shared<RobotModel>(nominal),
                  {InMemoryDataset("tracker", MakePositionBuilder(nominal, "tip", "root", samples))});
  for (const char* name : {"j1.a", "j2.a"}) {
    const Coordinate c = MatchParameters(problem.layout, name).at(0);
    problem.parameters.free[c.block][c.index] = true;
  }
  const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter());
  const double a2 = run.run.trials.at(run.run.best).final[1][kDhA];
  const std::vector<std::string> kinds = RegisteredKinds();
  std::printf("j2.a %.6f (truth 0.205), rank %d, %zu dataset kinds registered\n",
              a2,
              run.at_solution.identifiability.rank,
              kinds.size());
  return std::abs(a2 - 0.205) < 1e-6 && kinds.size() >= 4 ? 0 : 1;
}
