// Validation without a simulated truth (split and cross-validation) and jobs
// of several kinds on one robot (examples/fusion): the held-out error each
// refit leaves on samples it did not see, next to what its covariance
// predicts; the fused fits against the simulated truth.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "models/base/quantity.h"
#include "tests/test_util.h"

namespace calib::test {
namespace {

nlohmann::json Exp1With(const std::string& validation) {
  nlohmann::json j = nlohmann::json::parse(ReadText(Source("examples/seed1/exp1.json")));
  j["robot"] = Source("models/robots/icub_v1.json");
  j["datasets"][0]["path"] = Source("datasets/data/icub_selftouch/dataset.json");
  j["identifiability"] = {{"auto_fix", true}};
  j.update(nlohmann::json::parse(validation));
  return j;
}

nlohmann::json RunJob(const std::filesystem::path& dir, const std::string& name, const nlohmann::json& job) {
  WriteFile(dir / (name + ".json"), job.dump());
  return test::RunJobResult(dir / (name + ".json"), dir / name);
}

TEST(Validation, CrossValidationScoresEverySampleOnceAndMatchesItsPrediction) {
  const auto dir = ScratchDir("validation_cv");
  const nlohmann::json r = RunJob(dir, "cv", Exp1With(R"({"cross_validation": {"folds": 5, "seed": 3}})"));
  const nlohmann::json& v = r["validation"];
  EXPECT_EQ(v["method"], "cross_validation");
  EXPECT_EQ(v["fits"], 5);
  const nlohmann::json& d = v["datasets"][0];
  EXPECT_EQ(d["samples"], 300);
  EXPECT_EQ(d["predicted_samples"], 300);
  const double measured = d["rms_m"], predicted = d["predicted_rms_m"];
  // Held out, a sample's error is its noise plus the refit's error there:
  // above the in-sample rms, and as large as the covariance says.
  EXPECT_GT(measured, r["metrics"]["after"]["rms_m"].get<double>());
  EXPECT_NEAR(measured / predicted, 1.0, 0.15);
  // The report carries the same figures.
  const std::string report = ReadText(dir / "cv" / "report.md");
  EXPECT_NE(report.find("Held-out validation"), std::string::npos);
  const std::string rms = "held-out rms " + Length(measured);  // in the verdict, three significant digits
  EXPECT_NE(report.find(rms), std::string::npos) << rms;
}

TEST(Validation, ASplitIsSeededAndHoldsBackItsShare) {
  const auto dir = ScratchDir("validation_split");
  const nlohmann::json a = RunJob(dir, "a", Exp1With(R"({"split": {"fraction": 0.25, "seed": 5}})"));
  const nlohmann::json b = RunJob(dir, "b", Exp1With(R"({"split": {"fraction": 0.25, "seed": 5}})"));
  const nlohmann::json c = RunJob(dir, "c", Exp1With(R"({"split": {"fraction": 0.25, "seed": 6}})"));
  EXPECT_EQ(a["validation"]["datasets"][0]["samples"], 75);
  EXPECT_EQ(a["validation"], b["validation"]);
  EXPECT_NE(a["validation"]["datasets"][0]["rms_m"], c["validation"]["datasets"][0]["rms_m"]);
  // The calibrated model itself is fit to every sample either way.
  EXPECT_EQ(a["metrics"]["after"]["count"], 300);
  EXPECT_EQ(a["parameters"], c["parameters"]);
}

TEST(Validation, MistakesAreNamed) {
  const auto dir = ScratchDir("validation_mistakes");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"split": {"fraction": 1}})", "split.fraction"},
      {R"({"split": {"fraction": 0.2, "folds": 3}})", "split.folds"},
      {R"({"cross_validation": {"folds": 1}})", "cross_validation.folds"},
      {R"({"split": {}, "cross_validation": {}})", "cross_validation"},
      {R"({"cross_validation": {"folds": 400}})", "cross_validation.folds"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const auto file = dir / ("job" + std::to_string(i) + ".json");
    WriteFile(file, Exp1With(cases[i].first).dump());
    const test::Output out = Calib("run --quiet " + file.string() + " --out " + (dir / "out").string());
    EXPECT_NE(out.code, 0) << cases[i].first;
    EXPECT_NE(out.text.find(cases[i].second), std::string::npos) << out.text;
    EXPECT_NE(out.text.find(file.string()), std::string::npos) << out.text;
    EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  }
}

TEST(Fusion, TrackerAndPlanesOnOneUr5) {
  // A position kind and a planar kind, each whitened by its own noise (15 um
  // + 6 um/m; 50 um): the covariance of the 34 identifiable values tells the
  // truth, each dataset adds what the other cannot see, and the
  // cross-validated error is the predicted one.
  const auto dir = ScratchDir("fusion_ur5");
  const nlohmann::json r = test::RunJobResult(Source("examples/fusion/ur5.json"), dir / "out");
  ASSERT_TRUE(r.contains("metrics"));
  EXPECT_LT(test::TruthCheckZRms(r, 34, 1), 1.3);
  ASSERT_EQ(r["dataset_contributions"].size(), 2u);
  for (const nlohmann::json& c : r["dataset_contributions"]) EXPECT_LT(c["rank_without"].get<int>(), 34) << c;
  for (const nlohmann::json& d : r["validation"]["datasets"]) {
    EXPECT_NEAR(d["rms_m"].get<double>() / d["predicted_rms_m"].get<double>(), 1.0, 0.2) << d;
  }
  // Each residual is in units of its own noise: the whitened costs agree.
  for (const char* name : {"tracker", "planes"}) {
    const double rms = r["metrics"]["after"]["per_dataset"][name]["rms_m"];
    EXPECT_GT(rms, 1e-5) << name;
    EXPECT_LT(rms, 2e-4) << name;
  }
}

TEST(Fusion, SkinTouchesAndClosedLoopsOnOneIcub) {
  const auto dir = ScratchDir("fusion_icub");
  const nlohmann::json r = test::RunJobResult(Source("examples/fusion/icub.json"), dir / "out");
  ASSERT_TRUE(r.contains("metrics"));
  EXPECT_EQ(r["metrics"]["truth_check"]["count"], 137);  // 47 DH values and 30 contacts
  EXPECT_LT(r["metrics"]["truth_check"]["z_rms"].get<double>(), 1.5);
  // Together closer to the truth on held-out touches than the open loop
  // alone (the same touches, the same corrections).
  const nlohmann::json a = test::RunJobResult(Source("examples/seed1/exp1_eiv.json"), dir / "alone");
  ASSERT_TRUE(a.contains("metrics"));
  EXPECT_LT(r["metrics"]["after"]["held_out"]["rms_m"].get<double>(),
            a["metrics"]["after"]["held_out"]["rms_m"].get<double>());
  for (const nlohmann::json& d : r["validation"]["datasets"]) {
    EXPECT_EQ(d["samples"], 60);
    EXPECT_NEAR(d["rms_m"].get<double>() / d["predicted_rms_m"].get<double>(), 1.0, 0.2) << d;
  }
}

}  // namespace
}  // namespace calib::test
