// Errors in the joint angles and covariance that tells the truth: the
// truth-equivalent of a base parameter is where noise-free data lead; the
// skin's contact estimate on a curved skin; per-sample angle corrections
// projected out of the analysis equal the encoder noise propagated into each
// point's covariance; the bundled Exp 1 with corrections meets the issue's
// covariance target; and the mistakes a job can make with them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <sstream>
#include <map>
#include <random>
#include <nlohmann/json.hpp>

#include "calib/analysis/analysis.h"
#include "calib/engine/job.h"
#include "datasets/skin_touch/self_touch_simulator.h"
#include "datasets/skin_touch/skin_touch_dataset.h"
#include "models/base/errors.h"
#include "models/base/reporter.h"
#include "problems/skin_touch/skin_touch_builder.h"
#include "tests/job_fixture.h"
#include "tests/test_util.h"

namespace calib::test {
namespace {

const std::vector<std::string>& kFree = IcubSelfTouchJoints();

// The twelve joints of the seed on the self-touch dataset `data`, whose entry
// gets the keys of `entry_extra`.
nlohmann::json Job(const std::string& data, const nlohmann::json& entry_extra, const nlohmann::json& solver) {
  return test::IcubSkinTouchJob(data, entry_extra)
      .Free(kFree)
      .Set("identifiability", {{"auto_fix", true}})
      .Set("solver", solver)
      .json();
}

TEST(TruthEquivalent, NoiseFreeDataLandOnIt) {
  // No encoder noise, contacts exactly on a taxel that alone fires: the data
  // are the truth's own predictions (to the touch solver's 1e-6 m). The
  // dependent value stays at its CAD value while the truth's differs, so
  // the others move far (an offset by 0.07 rad); the estimate must be the
  // truth-equivalent, as the first-order formula was not (0.03 rad off).
  const auto dir = ScratchDir("eiv_noise_free");
  const test::Output sim = Calib("simulate --quiet --robot " + Source("models/robots/icub_v1.json") +
                                 " --samples 150 --held_out 10 --encoder_sigma_deg 0 --contact_offset_m 0"
                                 " --activation_radius_m 0.001 --out " +
                                 (dir / "data").string());
  ASSERT_EQ(sim.code, 0) << sim.text;
  test::WriteJson(
      dir / "job.json",
      Job((dir / "data" / "dataset.json").string(), nlohmann::json::object(), {{"loss", {{"type", "none"}}}}));
  const nlohmann::json r = test::RunJobResult(dir / "job.json", dir / "out");
  ASSERT_TRUE(r.contains("parameters"));
  int checked = 0;
  double farthest = 0;
  for (const nlohmann::json& p : r["parameters"]) {
    if (!p.contains("truth_equivalent")) continue;
    ++checked;
    const double eq = p["truth_equivalent"], est = p["final"], truth = p["truth"];
    farthest = std::max(farthest, std::abs(eq - truth));
    EXPECT_NEAR(est, eq, 1e-6) << p["name"];
  }
  EXPECT_EQ(checked, 47);
  EXPECT_GT(farthest, 0.01) << "the dependent value's error moved some base parameter far from its truth";
}

RobotModel CylinderSkin(double radius, double pitch) {
  // Taxels on a cylinder about z (outward normals), in rings `pitch` apart.
  RobotModel m;
  SkinPatch patch;
  patch.name = "cylinder";
  patch.link = 0;
  int id = 0;
  for (int ring = -3; ring <= 3; ++ring) {
    for (int k = -6; k <= 6; ++k) {
      const double phi = k * pitch / radius;
      Taxel t;
      t.id = id++;
      t.normal = Eigen::Vector3d(std::cos(phi), std::sin(phi), 0);
      t.position = radius * t.normal + Eigen::Vector3d(0, 0, ring * pitch);
      patch.taxels.push_back(t);
    }
  }
  m.skin.push_back(patch);
  return m;
}

TEST(SkinContact, TheEstimateOnTheSurfaceLiesOnACurvedSkin) {
  // A 3 cm cylinder, 4 mm taxel pitch: the mean of the taxels within 8 mm of
  // a taxel lies inside the skin by ~r phi^2 / 2; moved halfway to their
  // tangent planes it lies on the skin to second order.
  const double radius = 0.03, pitch = 0.004;
  const RobotModel m = CylinderSkin(radius, pitch);
  const Eigen::Vector3d contact = m.skin[0].taxels[3 * 13 + 6].position;  // middle ring, phi = 0
  std::vector<int> fired;
  for (const Taxel& t : m.skin[0].taxels) {
    if ((t.position - contact).norm() < 0.008) fired.push_back(t.id);
  }
  ASSERT_GT(fired.size(), 10u);
  const SkinContact mean = EstimateContact(m, fired, false);
  const SkinContact on = EstimateContact(m, fired, true);
  const double inside = radius - mean.point.head<2>().norm();
  const double after = radius - on.point.head<2>().norm();
  EXPECT_GT(inside, 1e-4) << "the plain mean lies inside the curved skin";
  EXPECT_LT(std::abs(after), 0.05 * inside) << "the estimate on the surface lies on it";
  EXPECT_NEAR(on.normal.dot(Eigen::Vector3d::UnitX()), 1.0, 1e-12);
  // Along and across the skin: the covariance has the stated sigmas there.
  TaxelNoise n;
  n.tangent_sigma_m = 0.002;
  n.normal_sigma_m = 0.0001;
  const Eigen::Matrix3d C = TaxelCovariance(n, on.normal);
  EXPECT_NEAR(C(0, 0), 1e-8, 1e-20);
  EXPECT_NEAR(C(1, 1), 4e-6, 1e-18);
  EXPECT_NEAR(C(2, 2), 4e-6, 1e-18);
}

// The contact model against drawing contacts as the simulator does (a taxel
// at random, a point in a disc around it in its tangent plane, every taxel
// closer than the activation radius fires): for the touches that fire the same
// taxels, the mean of the drawn contacts is ContactPosterior's mean (grid
// integration) to Monte Carlo error, at a patch's end, where the taxels' mean
// is pulled inwards by the cut activation, and inside it alike.
TEST(SkinContact, TheContactModelMatchesDrawnContactsAtAPatchEndAndInside) {
  const double radius = 0.03, pitch = 0.004, activation = 0.006, offset = 0.002;
  const RobotModel m = CylinderSkin(radius, pitch);
  const std::vector<Taxel>& taxels = m.skin[0].taxels;
  struct Stats {
    long n = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  };
  std::map<std::vector<int>, Stats> by_set;
  std::mt19937_64 rng(20261218);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(taxels.size()) - 1);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int draw = 0; draw < 1500000; ++draw) {
    const Taxel& t = taxels[pick(rng)];
    const Eigen::Vector3d u = t.normal.unitOrthogonal(), w = t.normal.cross(u);
    const double r = offset * std::sqrt(unit(rng)), phi = 2 * M_PI * unit(rng);
    const Eigen::Vector3d c = t.position + r * (std::cos(phi) * u + std::sin(phi) * w);
    std::vector<int> fired;
    for (const Taxel& k : taxels) {
      if ((k.position - c).norm() < activation) fired.push_back(k.id);
    }
    Stats& st = by_set[fired];
    ++st.n;
    st.sum += c;
    st.sum2 += c.cwiseProduct(c);
  }
  // The most frequent set whose taxels include the top ring's middle one
  // (ring +3, phi = 0: a patch end) and, inside, the middle ring's.
  for (const int centre : {6 * 13 + 6, 3 * 13 + 6}) {
    SCOPED_TRACE(centre == 3 * 13 + 6 ? "inside the patch" : "at the patch's end");
    const std::vector<int>* best = nullptr;
    long most = 0;
    for (const auto& [set, st] : by_set) {
      if (st.n > most && std::find(set.begin(), set.end(), centre) != set.end() && set.size() >= 3) {
        most = st.n;
        best = &set;
      }
    }
    ASSERT_NE(best, nullptr);
    const Stats& st = by_set[*best];
    ASSERT_GT(st.n, 2000);
    const Eigen::Vector3d drawn = st.sum / st.n;
    const Eigen::Vector3d spread = (st.sum2 / st.n - drawn.cwiseProduct(drawn)).cwiseMax(0).cwiseSqrt();
    const std::optional<ContactDistribution> posterior = ContactPosterior(m, 0, *best, {activation, offset});
    ASSERT_TRUE(posterior.has_value());
    const Eigen::Vector3d& mean = posterior->mean;
    const Eigen::Matrix3d& cov = posterior->covariance;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(mean[i], drawn[i], 4 * spread[i] / std::sqrt(double(st.n)) + 2e-6) << "axis " << i;
      EXPECT_NEAR(std::sqrt(cov(i, i)), spread[i], 0.05 * spread[i] + 2e-6) << "axis " << i;
    }
    if (centre == 6 * 13 + 6) {
      EXPECT_LT(MeanTaxelPosition(m, *best).z() - drawn.z(), -5e-4)
          << "at the end the taxels' mean lies inwards of the contacts (below the top ring)";
    }
  }
  // Taxels no contact fires together (two far apart): outside the model.
  EXPECT_FALSE(ContactPosterior(m, 0, {0, 90}, {activation, offset}).has_value());
}

TEST(JointCorrections, ProjectedOutTheyEqualTheEncoderNoisePropagatedIntoEachPoint) {
  // Woodbury: eliminating each sample's corrections (prior sigma_q) leaves
  // the information J^T (Sigma + sigma_q^2 J_q J_q^T)^-1 J, the same as the
  // propagated noise at the same angles. The analysis with corrections
  // linearises at the corrected angles (the corrections at their best for the
  // values analysed), so the propagated analysis of the same touches recorded
  // at those angles must agree with it to round-off, and the one at the
  // recorded angles must not.
  const CalibrationProblem propagated = LoadJob(Source("examples/seed1/exp1.json"), SilentReporter());
  const CalibrationProblem corrected = LoadJob(Source("examples/seed1/exp1_eiv.json"), SilentReporter());
  ASSERT_EQ(propagated.datasets[0].builder->NuisanceSize(), 0);
  ASSERT_GT(corrected.datasets[0].builder->NuisanceSize(), 10);  // the path's angles
  const Identifiability id = AnalyzeAt(propagated, propagated.initial, propagated.parameters).identifiability;
  const ParameterSet set = FixDependent(propagated.parameters, id);
  const Analysis b = AnalyzeAt(corrected, corrected.initial, set);
  // The corrected angles: the recorded ones of the bundled CSV plus each
  // sample's settled corrections, on the touch path's variables.
  const IdentificationJacobian jb = ComputeIdentificationJacobian(corrected, corrected.initial, set);
  const std::vector<int> vars = SkinTouchPath(*corrected.model, "l_wrist_prosup", "r_index_tip")->Variables();
  const auto dir = ScratchDir("eiv_corrected_angles");
  const std::string csv = ReadText(Source("datasets/data/icub_selftouch/samples.csv"));
  std::istringstream in(csv);
  std::string line, out;
  std::vector<std::string> header;
  size_t sample = 0;
  double largest = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream cs(line);
    for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
    if (header.empty()) {
      header = cells;
      out += line + "\n";
      continue;
    }
    ASSERT_LT(sample, jb.nuisance.size());
    ASSERT_EQ(jb.nuisance[sample].size(), vars.size());
    for (size_t j = 0; j < vars.size(); ++j) {
      const std::string& name = corrected.model->variables[vars[j]].name;
      const size_t col = std::find(header.begin(), header.end(), name) - header.begin();
      ASSERT_LT(col, cells.size()) << name;
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", std::stod(cells[col]) + jb.nuisance[sample][j]);
      cells[col] = buf;
      largest = std::max(largest, std::abs(jb.nuisance[sample][j]));
    }
    for (size_t c = 0; c < cells.size(); ++c) out += (c ? "," : "") + cells[c];
    out += "\n";
    ++sample;
  }
  ASSERT_EQ(sample, jb.nuisance.size());
  EXPECT_GT(largest, 1e-3) << "the corrections at the CAD values are not small: the test sees the difference";
  // At the CAD values the corrections absorb the model's error and take some
  // angles past their limits: the same robot with wider limits (limits do
  // not enter the analysis).
  nlohmann::json robot = nlohmann::json::parse(ReadText(Source("models/robots/icub_v1.json")));
  for (nlohmann::json& joint : robot["joints"]) {
    if (joint.contains("limits")) joint["limits"] = {-6.0, 6.0};
  }
  WriteFile(dir / "robot.json", robot.dump(1));
  nlohmann::json meta = nlohmann::json::parse(ReadText(Source("datasets/data/icub_selftouch/dataset.json")));
  meta["samples"] = "samples.csv";
  meta["robot"] = (dir / "robot.json").string();
  meta.erase("held_out");
  meta.erase("truth");
  WriteFile(dir / "samples.csv", out);
  WriteFile(dir / "dataset.json", meta.dump(1));
  nlohmann::json job = nlohmann::json::parse(ReadText(Source("examples/seed1/exp1.json")));
  job["robot"] = (dir / "robot.json").string();
  job["datasets"][0]["path"] = (dir / "dataset.json").string();
  WriteFile(dir / "job.json", job.dump(1));
  const CalibrationProblem at_corrected = LoadJob(dir / "job.json", SilentReporter());
  const Analysis a = AnalyzeAt(at_corrected, at_corrected.initial, set);
  const Analysis recorded = AnalyzeAt(propagated, propagated.initial, set);
  ASSERT_TRUE(a.covariance.ok) << a.covariance.message;
  ASSERT_TRUE(b.covariance.ok) << b.covariance.message;
  ASSERT_EQ(a.covariance.std.size(), 47);
  ASSERT_EQ(b.covariance.std.size(), 47);
  double off_recorded = 0;
  for (int i = 0; i < 47; ++i) {
    EXPECT_NEAR(b.covariance.std[i] / a.covariance.std[i], 1.0, 1e-6) << a.covariance.parameters[i];
    off_recorded = std::max(off_recorded, std::abs(b.covariance.std[i] / recorded.covariance.std[i] - 1.0));
  }
  EXPECT_GT(off_recorded, 1e-3) << "linearised at the recorded angles the two would agree";
  EXPECT_EQ(a.identifiability.rank, b.identifiability.rank);
  EXPECT_NEAR(b.identifiability.observability.O1 / a.identifiability.observability.O1, 1.0, 1e-6);
  EXPECT_NEAR(b.covariance.position_std_mean_m / a.covariance.position_std_mean_m, 1.0, 1e-6);
}

TEST(JointCorrections, TheBundledExp1MeetsTheCovarianceTarget) {
  // The target on the bundled seed-1 data, auto_fix on: estimates
  // within rms 1.3 sigma of their truth-equivalents, at most 2 of 47 beyond 3.
  const auto dir = ScratchDir("eiv_exp1");
  const nlohmann::json r = test::RunJobResult(Source("examples/seed1/exp1_eiv.json"), dir / "out");
  ASSERT_TRUE(r.contains("metrics"));
  EXPECT_LE(test::TruthCheckZRms(r, 47, 2), 1.3);
  // Corrected angles fit the skin's noise alone: the variance factor near 1.
  EXPECT_NEAR(r["solver"]["variance_factor"].get<double>(), 1.0, 0.2);
}

// With analysis.bias_correction_draws the run's estimate is the least-squares
// one minus the parametric bootstrap's bias, exactly, and that bias is the
// pull of noisy recorded angles on the link lengths (cramer_rao
// --encoder_sigma_deg 0.1 shows it at the truth: l_shoulder_yaw.d -0.9 sigma).
TEST(BiasCorrection, TheEstimateIsTheLeastSquaresOneMinusTheBootstrapBias) {
  const CalibrationProblem job = LoadJob(Source("examples/seed1/exp1.json"), SilentReporter());
  ASSERT_EQ(job.analysis.bias_correction_draws, 200);
  CalibrationProblem plain = job;
  plain.analysis.bias_correction_draws = 0;
  const AnalyzedRun corrected = RunAndAnalyze(job, SilentReporter(), false);
  const AnalyzedRun uncorrected = RunAndAnalyze(plain, SilentReporter(), false);
  ASSERT_TRUE(corrected.bias.has_value());
  EXPECT_FALSE(uncorrected.bias.has_value());
  const BiasEstimate& b = *corrected.bias;
  EXPECT_EQ(b.converged, 200);
  ASSERT_EQ(b.parameters.size(), 47u);  // the identifiable set: r_wrist_yaw.alpha held
  const std::vector<double> x1 =
      CoordinateValues(job.layout, corrected.run.trials[corrected.run.best].final, job.initial);
  std::vector<double> expected =
      CoordinateValues(job.layout, uncorrected.run.trials[uncorrected.run.best].final, job.initial);
  for (size_t j = 0; j < b.coordinates.size(); ++j) expected[b.coordinates[j]] -= b.bias[j];
  for (size_t k = 0; k < x1.size(); ++k) EXPECT_NEAR(x1[k], expected[k], 1e-12) << k;
  const CovarianceReport& cov = corrected.at_solution.covariance;
  ASSERT_TRUE(cov.ok);
  for (size_t j = 0; j < b.parameters.size(); ++j) {
    if (b.parameters[j] != "l_shoulder_yaw.d") continue;
    const auto at = std::find(cov.parameters.begin(), cov.parameters.end(), b.parameters[j]);
    ASSERT_NE(at, cov.parameters.end());
    const double sigma = cov.std[at - cov.parameters.begin()];
    EXPECT_LT(b.bias[j], -0.4 * sigma) << "the arm is not pulled shorter";
    EXPECT_GT(b.bias[j], -1.5 * sigma);
    EXPECT_LT(b.standard_error[j], 0.1 * sigma);  // 200 draws: about sigma / sqrt(200)
  }
}

TEST(JointCorrections, MistakesAreNamed) {
  const auto dir = ScratchDir("eiv_mistakes");
  const std::string data = Source("datasets/data/icub_selftouch/dataset.json");
  struct Case {
    nlohmann::json entry, solver;
    std::string wanted;
  };
  const std::vector<Case> cases = {
      {{{"joint_corrections", true}}, {{"linear_solver", "dense_qr"}}, "joint_corrections"},
      {{{"joint_corrections", true}, {"encoder_sigma_rad", -1}},
       {{"linear_solver", "sparse_schur"}},
       "encoder_sigma_rad"},
      {{{"joint_corrections", "yes"}}, {{"linear_solver", "sparse_schur"}}, "joint_corrections"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const auto file = dir / ("job" + std::to_string(i) + ".json");
    test::WriteJson(file, Job(data, cases[i].entry, cases[i].solver));
    const test::Output out = Calib("run --quiet " + file.string() + " --out " + (dir / "out").string());
    EXPECT_NE(out.code, 0) << cases[i].entry;
    EXPECT_NE(out.text.find(cases[i].wanted), std::string::npos) << out.text;
    EXPECT_NE(out.text.find(file.string()), std::string::npos) << out.text;
    EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  }
  // A kind that does not model angle errors says so.
  const auto planar = dir / "planar.json";
  test::WriteJson(planar,
                  test::OneDatasetJob(Source("models/robots/ur5_probe.json"),
                                      "planar",
                                      Source("examples/planar/data_table/dataset.json"),
                                      {{"joint_corrections", true}})
                      .Free({"shoulder_lift"})
                      .Set("solver", {{"linear_solver", "sparse_schur"}})
                      .json());
  const test::Output out = Calib("run --quiet " + planar.string() + " --out " + (dir / "out").string());
  EXPECT_NE(out.code, 0);
  EXPECT_NE(out.text.find("does not model errors in the joint angles"), std::string::npos) << out.text;
  // Without an encoder sigma anywhere.
  const auto bare = dir / "bare";
  std::filesystem::create_directories(bare);
  nlohmann::json meta = nlohmann::json::parse(ReadText(data));
  meta.erase("encoder_sigma_rad");
  meta["samples"] = Source("datasets/data/icub_selftouch/samples.csv");
  meta.erase("held_out");
  meta.erase("truth");
  meta.erase("robot");
  WriteFile(bare / "dataset.json", meta.dump());
  const auto job = dir / "bare.json";
  test::WriteJson(
      job, Job((bare / "dataset.json").string(), {{"joint_corrections", true}}, {{"linear_solver", "sparse_schur"}}));
  const test::Output no_sigma = Calib("run --quiet " + job.string() + " --out " + (dir / "out").string());
  EXPECT_NE(no_sigma.code, 0);
  EXPECT_NE(no_sigma.text.find("encoder_sigma_rad"), std::string::npos) << no_sigma.text;
}

}  // namespace
}  // namespace calib::test
