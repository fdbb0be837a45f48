// Numerical faults end in a clear outcome, never a crash or a silently wrong
// result: residuals that turn NaN, a cost function that fails away from the
// start, a start perturbed by 100 %, configurations that see nothing of some
// parameters (singular), fewer residuals than unknowns, and a covariance that
// is singular. The faulty residuals come from a builder that wraps the
// bad-input corpus's valid position dataset.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/analysis/analysis.h"
#include "calib/engine/job.h"
#include "calib/engine/solve.h"
#include "tests/test_util.h"

namespace calib {
namespace {

namespace fs = std::filesystem;

enum class Fault { kNanEverywhere, kFailsFarFromStart };

// A cost function that gives NaN, or fails when its first value moves more
// than 1 cm (or 10 mrad) from where it started.
class FaultyCost : public ceres::CostFunction {
 public:
  FaultyCost(const ceres::CostFunction* inner, Fault fault, double start)
      : inner_(inner), fault_(fault), start_(start) {
    set_num_residuals(inner->num_residuals());
    *mutable_parameter_block_sizes() = inner->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (fault_ == Fault::kFailsFarFromStart && std::abs(parameters[watched_block_][0] - start_) > 0.01) return false;
    if (!inner_->Evaluate(parameters, residuals, jacobians)) return false;
    if (fault_ == Fault::kNanEverywhere) residuals[0] = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  void Watch(int block) { watched_block_ = block; }

 private:
  const ceres::CostFunction* inner_;
  Fault fault_;
  double start_;
  int watched_block_ = 0;
};

// Another builder's samples with its cost functions wrapped.
class FaultyBuilder : public ProblemBuilder {
 public:
  // `watched`: the model block (layout index) whose first value FaultyCost watches.
  FaultyBuilder(std::shared_ptr<const ProblemBuilder> inner, Fault fault, int watched)
      : inner_(std::move(inner)), fault_(fault), watched_(watched) {}
  const std::string& kind() const override { return inner_->kind(); }
  int num_samples() const override { return inner_->num_samples(); }
  void AddResidualBlocks(const MutableBlocks& blocks,
                         ceres::Problem* problem,
                         std::vector<ceres::ResidualBlockId>* ids,
                         const ResidualOptions& options) const override {
    staging_.push_back(std::make_unique<ceres::Problem>());
    const double* watched = blocks.model[watched_];
    std::vector<ceres::ResidualBlockId> inner_ids;
    inner_->AddResidualBlocks(blocks, staging_.back().get(), &inner_ids, options);
    for (ceres::ResidualBlockId id : inner_ids) {
      std::vector<double*> parameter_blocks;
      staging_.back()->GetParameterBlocksForResidualBlock(id, &parameter_blocks);
      auto* cost = new FaultyCost(staging_.back()->GetCostFunctionForResidualBlock(id), fault_, *watched);
      for (size_t b = 0; b < parameter_blocks.size(); ++b) {
        if (parameter_blocks[b] == watched) cost->Watch(static_cast<int>(b));
      }
      ids->push_back(problem->AddResidualBlock(cost, nullptr, parameter_blocks));
    }
  }
  bool noise_stated() const override { return inner_->noise_stated(); }
  double equivalent_sigma_m() const override { return inner_->equivalent_sigma_m(); }
  Eigen::MatrixXd ResidualToMetres(int sample) const override { return inner_->ResidualToMetres(sample); }
  std::vector<double> SampleErrors(const ConstBlocks& values) const override { return inner_->SampleErrors(values); }
  std::unique_ptr<ProblemBuilder> Subset(const std::vector<int>& indices) const override {
    return std::make_unique<FaultyBuilder>(
        std::shared_ptr<const ProblemBuilder>(inner_->Subset(indices)), fault_, watched_);
  }
  std::unique_ptr<ProblemBuilder> Resampled(const ConstBlocks& truth,
                                            double sigma,
                                            std::mt19937_64* rng) const override {
    return std::make_unique<FaultyBuilder>(
        std::shared_ptr<const ProblemBuilder>(inner_->Resampled(truth, sigma, rng)), fault_, watched_);
  }
  std::vector<PathJoint> path() const override { return inner_->path(); }
  const KinematicPath* MeasuredPath() const override { return inner_->MeasuredPath(); }
  std::vector<std::vector<double>> Configurations() const override { return inner_->Configurations(); }

 private:
  std::shared_ptr<const ProblemBuilder> inner_;
  Fault fault_;
  int watched_;
  mutable std::vector<std::unique_ptr<ceres::Problem>> staging_;  // owns the wrapped cost functions
};

// The corpus's job (the fingertip's position, three free values), its paths absolute.
fs::path CorpusJob(const fs::path& dir, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json job = nlohmann::json::parse(test::ReadText(test::Source("tests/bad_inputs/common/job.json")));
  job["robot"] = test::Source("tests/bad_inputs/common/robot.json");
  job["datasets"][0]["path"] = test::Source("tests/bad_inputs/common/position.json");
  edit(job);
  const fs::path file = dir / "job.json";
  test::WriteFile(file, job.dump(1));
  return file;
}

// The layout index of r2's DH block.
int R2Block(const CalibrationProblem& p) {
  for (int b = 0; b < p.layout.size(); ++b) {
    if (p.layout[b].name == "r2") return b;
  }
  return -1;
}

TEST(NumericalFaults, NanResidualsEndInAFailedStartWithTheReason) {
  CalibrationProblem p = LoadJob(CorpusJob(test::ScratchDir("nan"), [](nlohmann::json&) {}), SilentReporter());
  const int r2 = R2Block(p);
  ASSERT_GE(r2, 0);
  p.datasets[0].builder = std::make_shared<FaultyBuilder>(p.datasets[0].builder, Fault::kNanEverywhere, r2);
  const RunResult r = calib::Run(p, p.parameters, SilentReporter());
  ASSERT_EQ(r.trials.size(), 1u);
  EXPECT_FALSE(r.trials[0].converged);
  EXPECT_EQ(r.best, -1);
  EXPECT_EQ(r.trials[0].termination, "FAILURE");
  EXPECT_NE(r.trials[0].message.find("evaluation failed"), std::string::npos) << r.trials[0].message;
}

TEST(NumericalFaults, ACostThatFailsAwayFromTheStartIsSteppedAround) {
  // The fit wants r2.a 5 cm away (the data were made with another r2.a); the
  // cost fails beyond 1 cm: Ceres takes the failed steps as unsuccessful and
  // ends at the edge of the region, converged, with the cost evaluated there.
  CalibrationProblem p = LoadJob(CorpusJob(test::ScratchDir("fails"), [](nlohmann::json&) {}), SilentReporter());
  const int r2 = R2Block(p);
  ASSERT_GE(r2, 0);
  p.initial[r2][0] += 0.05;  // the nominal r2.a the job starts from
  p.datasets[0].builder = std::make_shared<FaultyBuilder>(p.datasets[0].builder, Fault::kFailsFarFromStart, r2);
  const RunResult r = calib::Run(p, p.parameters, SilentReporter());
  ASSERT_EQ(r.trials.size(), 1u);
  const TrialResult& t = r.trials[0];
  EXPECT_TRUE(std::isfinite(t.final_cost));
  EXPECT_LT(t.final_cost, t.initial_cost);
  EXPECT_LE(std::abs(t.final[r2][0] - p.initial[r2][0]), 0.01 + 1e-12);  // never past where it fails
  for (const auto& block : t.final) {
    for (double x : block) EXPECT_TRUE(std::isfinite(x));
  }
}

TEST(NumericalFaults, AHundredPercentPerturbationEndsConvergedOrSaysWhy) {
  const fs::path dir = test::ScratchDir("perturbed");
  const fs::path job = CorpusJob(dir, [](nlohmann::json& j) {
    j["perturbation"] = {{"fraction", 1.0}, {"trials", 6}, {"seed", 4}};
    j["parameters"]["free"] = {"r2.a", "r3.a", "r2.offset", "r3.offset"};
  });
  const nlohmann::json result = test::RunJobResult(job, dir / "out");
  ASSERT_TRUE(result.contains("trials"));
  int converged = 0;
  for (const auto& t : result["trials"]) {
    if (t["converged"].get<bool>()) {
      ++converged;
    } else {
      EXPECT_FALSE(t["message"].get<std::string>().empty()) << t.dump();
    }
  }
  EXPECT_GE(converged, 1);
  // The best start recovers the values the noise-free data were made with.
  EXPECT_LT(result["metrics"]["after"]["mean_m"].get<double>(), 1e-6) << result["metrics"].dump();
}

TEST(NumericalFaults, SingularConfigurationsAreNamedAndTheirCovarianceConditional) {
  // All samples at one configuration: three points' worth of information for
  // the values of a whole arm; the run warns, names what is not seen, and the
  // covariance is that of the identifiable values with the rest held.
  const fs::path dir = test::ScratchDir("singular");
  const std::string csv = test::ReadText(test::Source("tests/bad_inputs/common/position.csv"));
  std::vector<std::string> lines;
  for (size_t a = 0, b; (b = csv.find('\n', a)) != std::string::npos; a = b + 1) lines.push_back(csv.substr(a, b - a));
  std::string same = lines[0] + "\n" + lines[1] + "\n";
  for (int i = 0; i < 8; ++i) same += lines[2] + "\n";
  test::WriteFile(dir / "same.csv", same);
  nlohmann::json ds = nlohmann::json::parse(test::ReadText(test::Source("tests/bad_inputs/common/position.json")));
  ds["samples"] = "same.csv";
  test::WriteFile(dir / "same.json", ds.dump());
  const fs::path job = CorpusJob(dir, [&](nlohmann::json& j) {
    j["datasets"][0]["path"] = (dir / "same.json").string();
    j["parameters"]["free"] = {"r2", "r3"};
  });
  const test::Output o = test::Calib("run " + job.string() + " --out " + (dir / "out").string());
  ASSERT_EQ(o.code, 0) << o.text;
  EXPECT_NE(o.text.find("WARNING: rank-deficient problem"), std::string::npos) << o.text;
  const nlohmann::json result = nlohmann::json::parse(test::ReadText(dir / "out/result.json"));
  int with_std = 0, without = 0;
  for (const auto& p : result["parameters"]) {
    if (p.contains("std") && p["std"].is_number()) {
      EXPECT_TRUE(std::isfinite(p["std"].get<double>()));
      ++with_std;
    } else if (p.value("free", false)) {
      ++without;
    }
  }
  EXPECT_GE(with_std, 1);
  EXPECT_GE(without, 1);  // the dependent ones get none, rather than a huge or NaN one
}

TEST(NumericalFaults, FewerResidualsThanUnknownsIsRefusedBeforeSolving) {
  const fs::path dir = test::ScratchDir("few");
  const fs::path job = CorpusJob(dir, [](nlohmann::json& j) { j["parameters"]["free"] = {"r1", "r2", "r3"}; });
  nlohmann::json ds = nlohmann::json::parse(test::ReadText(test::Source("tests/bad_inputs/common/position.json")));
  const std::string csv = test::ReadText(test::Source("tests/bad_inputs/common/position.csv"));
  size_t end = csv.find('\n', csv.find('\n', csv.find('\n') + 1) + 1);
  test::WriteFile(dir / "one.csv", csv.substr(0, end + 1));
  ds["samples"] = "one.csv";
  test::WriteFile(dir / "one.json", ds.dump());
  nlohmann::json j = nlohmann::json::parse(test::ReadText(job));
  j["datasets"][0]["path"] = (dir / "one.json").string();
  test::WriteFile(job, j.dump());
  const test::Output o = test::Calib("run --quiet " + job.string() + " --out " + (dir / "out").string());
  EXPECT_EQ(o.code, 2) << o.text;
  EXPECT_NE(o.text.find("3 residuals for 12 free parameters"), std::string::npos) << o.text;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace calib
