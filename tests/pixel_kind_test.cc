// The pixel kind on an eye-in-hand UR5: a camera on the flange sees a 9 x 6
// board lying on the table. Its residual against autodiff of the whole chain
// and numeric differences (with the board's corners off the end frame's
// origin and the intrinsics free); what one view determines (only the
// camera's pose relative to the board: 6 of the 12 values of the mount and
// the board); the mount and the board recovered exactly from exact pixels,
// within their predicted std from noisy ones, and spread over redrawn noise
// as the covariance predicts; and the points that do not project, named.
// The scene is tests/eye_in_hand_scene.h.
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <random>

#include "calib/analysis/analysis.h"
#include "calib/analysis/monte_carlo.h"
#include "calib/engine/job.h"
#include "models/base/errors.h"
#include "problems/camera/pixel_kind.h"
#include "tests/eye_in_hand_scene.h"
#include "tests/monte_carlo_check.h"
#include "tests/path_costs.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::EyeInHandUr5;
using test::HandEyeProblem;
using test::Intrinsics;
using test::Observe;
using test::Views;

std::unique_ptr<ceres::CostFunction> PixelCost(std::shared_ptr<const KinematicPath> path,
                                               const PixelSample& s,
                                               Derivatives derivatives) {
  PixelKind kind;
  kind.camera = "cam";
  kind.intrinsics = Intrinsics();
  return std::unique_ptr<ceres::CostFunction>(MakePathCost(
      SampleResidualData(std::make_shared<const PixelKind>(kind), std::move(path), s, s.noise.SqrtInformation()),
      derivatives));
}

TEST(PixelKind, ResidualMatchesAutodiffOfTheWholeChainAndNumericDifferences) {
  const RobotModel truth = EyeInHandUr5(0.01);
  const std::vector<std::vector<double>> views = Views(truth, 3, 7);
  const std::shared_ptr<const KinematicPath> path = FramePath(truth, "camera", "board");
  const std::vector<std::vector<double>> values = path->BlockValues(truth);
  std::vector<double> focal = Intrinsics().Focal(), distortion = Intrinsics().Distortion();
  distortion[5] = 0.03;  // the rational terms too
  distortion[7] = -0.02;
  int checked = 0;
  for (const PixelSample& s : Observe(truth, views, 0.3, 8)) {
    if (checked++ % 17 != 0) continue;  // a few corners of each view
    std::vector<const double*> blocks;
    for (const auto& v : values) blocks.push_back(v.data());
    blocks.push_back(focal.data());
    blocks.push_back(distortion.data());
    auto chain = PixelCost(path, s, Derivatives::kChainRule);
    auto autodiff = PixelCost(path, s, Derivatives::kChainAutodiff);
    std::vector<std::vector<double>> jc, ja;
    std::vector<double*> pc, pa;
    for (int size : chain->parameter_block_sizes()) {
      jc.emplace_back(2 * size);
      ja.emplace_back(2 * size);
      pc.push_back(jc.back().data());
      pa.push_back(ja.back().data());
    }
    double rc[2], ra[2];
    ASSERT_TRUE(chain->Evaluate(blocks.data(), rc, pc.data()));
    ASSERT_TRUE(autodiff->Evaluate(blocks.data(), ra, pa.data()));
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(rc[i], ra[i], 1e-9);
    for (size_t b = 0; b < jc.size(); ++b) {
      for (size_t k = 0; k < jc[b].size(); ++k) {
        EXPECT_NEAR(jc[b][k], ja[b][k], 1e-7 * std::max(1.0, std::abs(ja[b][k]))) << "block " << b << " entry " << k;
      }
    }
    // Ridders' extrapolation from its default first step (1 % of each value)
    // lands 0.4 % off the depth derivatives here, where central differences
    // from 1e-8 to 1e-4 m and Ridders from 1e-4 agree with both analytic
    // Jacobians to 1e-9: it starts from 1e-4.
    ceres::NumericDiffOptions numeric;
    numeric.ridders_relative_initial_step_size = 1e-4;
    double scale = 0, worst = 0;
    const ceres::GradientChecker::ProbeResults r =
        test::ProbeAgainstNumeric(*chain, blocks, &scale, &worst, numeric);
    EXPECT_GT(scale, 1.0);
    EXPECT_LT(worst, 1e-5 * scale) << r.error_log;
  }
  EXPECT_GE(checked, 30);
}

TEST(PixelKind, OneViewDeterminesOnlyTheCameraRelativeToTheBoard) {
  const CalibrationProblem problem = HandEyeProblem(1, 0.3, 11);
  const Identifiability id = AnalyzeAt(problem, problem.initial, problem.parameters).identifiability;
  ASSERT_EQ(id.columns.size(), 12u);
  EXPECT_EQ(id.rank, 6);
  EXPECT_EQ(id.unidentifiable.size(), 6u);
}

TEST(PixelKind, ExactPixelsGiveTheExactMountAndBoard) {
  const CalibrationProblem problem = HandEyeProblem(15, 0.0, 21);
  const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  EXPECT_EQ(run.at_solution.identifiability.rank, 12);
  const ParameterValues truth = *TruthValues(problem);
  const ParameterValues& x = run.run.trials[run.run.best].final;
  const std::vector<double> e = CoordinateValues(problem.layout, x, truth), t = CoordinateValues(problem.layout, truth, truth);
  double start = 0;
  const std::vector<double> s0 = CoordinateValues(problem.layout, problem.initial, truth);
  const std::vector<Coordinate> coords = Coordinates(problem.layout);
  for (size_t k = 0; k < coords.size(); ++k) {
    if (!problem.parameters.free[coords[k].block][coords[k].index]) continue;
    start = std::max(start, std::abs(s0[k] - t[k]));
    EXPECT_NEAR(e[k], t[k], 1e-9) << coords[k].name;
  }
  EXPECT_GT(start, 5e-3) << "the start was off";
}

TEST(PixelKind, NoisyPixelsGiveTheMountWithinItsPredictedStd) {
  for (uint64_t seed : {31u, 41u}) {
    const CalibrationProblem problem = HandEyeProblem(25, 0.3, seed);
    const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter(), false);
    ASSERT_GE(run.run.best, 0);
    const CovarianceReport& cov = run.at_solution.covariance;
    ASSERT_TRUE(cov.ok) << cov.message;
    const ParameterValues truth = *TruthValues(problem);
    const std::vector<double> e = CoordinateValues(problem.layout, run.run.trials[run.run.best].final, truth);
    const std::vector<double> t = CoordinateValues(problem.layout, truth, truth);
    const std::vector<Coordinate> coords = Coordinates(problem.layout);
    int checked = 0;
    for (size_t i = 0; i < cov.parameters.size(); ++i) {
      for (size_t k = 0; k < coords.size(); ++k) {
        if (coords[k].name != cov.parameters[i] || coords[k].name.rfind("camera.", 0) != 0) continue;
        EXPECT_LT(std::abs(e[k] - t[k]), 4.5 * cov.std[i]) << coords[k].name << " seed " << seed;
        // 25 views of 0.3 px: the mount to a fraction of a millimetre and of a degree.
        EXPECT_LT(cov.std[i], coords[k].length ? 2e-4 : 1e-3) << coords[k].name;
        ++checked;
      }
    }
    EXPECT_EQ(checked, 6);
  }
}

// The covariance against the spread of 200 calibrations from redrawn pixel
// noise (the kind's own resampling): the NEES in its band, and each value of
// the mount with a Monte Carlo std within 25 % of the predicted one (the
// sampling error of a std from 200 draws is 5 %).
TEST(PixelKind, MonteCarloSpreadIsThePredictedOne) {
  for (uint64_t seed : {51u, 61u}) {
    const CalibrationProblem problem = HandEyeProblem(25, 0.3, seed);
    MonteCarloOptions o;
    o.draws = 200;
    o.seed = seed;
    const MonteCarloResult r = test::ExpectNeesInBand(problem, o, 12);
    int mount = 0;
    for (const ParameterStats& p : r.parameters) {
      if (p.name.rfind("camera.", 0) != 0) continue;
      EXPECT_NEAR(p.sample_std / p.crlb_std, 1.0, 0.25) << p.name << " seed " << seed;
      ++mount;
    }
    EXPECT_EQ(mount, 6);
  }
}

TEST(PixelKind, PointsThatDoNotProjectAreNamedAndFailTheEvaluation) {
  const RobotModel truth = EyeInHandUr5(0.01);
  std::vector<PixelSample> samples = Observe(truth, Views(truth, 2, 5), 0.3, 6);
  ASSERT_GT(samples.size(), 10u);
  samples[3].point = Eigen::Vector3d(0.0, 0.0, 2.0);  // 2 m above the board: behind the camera
  const std::shared_ptr<const KinematicPath> path = FramePath(truth, "camera", "board");
  auto builder = MakePixelBuilder(path, "cam", Intrinsics(), samples, LossOptions());
  const ParameterValues model = truth.Values(), own = builder->OwnInitialValues();
  ConstBlocks values;
  for (const auto& v : model) values.model.push_back(v.data());
  for (const auto& v : own) values.own.push_back(v.data());
  EXPECT_EQ(UnprojectedSamples(*builder, values), std::vector<int>{3});
  EXPECT_TRUE(std::isnan(builder->SampleErrors(values)[3]));
  for (Derivatives d : {Derivatives::kChainRule, Derivatives::kChainAutodiff}) {
    auto cost = PixelCost(path, samples[3], d);
    const std::vector<std::vector<double>> v = path->BlockValues(truth);
    std::vector<const double*> blocks;
    for (const auto& b : v) blocks.push_back(b.data());
    blocks.push_back(own[0].data());
    blocks.push_back(own[1].data());
    double r[2];
    EXPECT_FALSE(cost->Evaluate(blocks.data(), r, nullptr));
  }
}

TEST(PixelKind, BadSamplesAreRefusedWithTheCameraAndSample) {
  const RobotModel truth = EyeInHandUr5(0.0);
  const std::shared_ptr<const KinematicPath> path = FramePath(truth, "camera", "board");
  PixelSample s;
  s.q.assign(6, 0.0);
  s.pixel = Eigen::Vector2d(std::nan(""), 3);
  try {
    MakePixelBuilder(path, "cam", Intrinsics(), {PixelSample(), s}, LossOptions());
    ADD_FAILURE() << "a NaN pixel was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pixel: camera 'cam', sample 2: a pixel or point is not finite"),
              std::string::npos)
        << e.what();
  }
  s.pixel = Eigen::Vector2d(1, 2);
  s.noise = NoiseModel::Isotropic(0.3, 3);
  EXPECT_THROW(MakePixelBuilder(path, "cam", Intrinsics(), {s}, LossOptions()), InputError);
  EXPECT_THROW(MakePixelBuilder(path, "", Intrinsics(), {}, LossOptions()), InputError);
}

}  // namespace
}  // namespace calib
