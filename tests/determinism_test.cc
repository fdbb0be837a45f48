// The same job and seed give the same results: byte for byte (timings aside)
// from run to run with the same thread count, for a run, an analysis, a
// simulation and a Monte Carlo study; and to round-off between 1 and 2 threads
// (calib/engine/parallel_evaluation.h says why not bit for bit), within the
// tolerance stated here and in README.md.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "calib/analysis/monte_carlo.h"
#include "calib/engine/job.h"
#include "tests/test_util.h"

namespace calib {
namespace {

namespace fs = std::filesystem;

// The seed-1 Exp 1 job with `threads` evaluation threads, its paths absolute.
fs::path SeedJob(const fs::path& dir, int threads) {
  nlohmann::json job = nlohmann::json::parse(test::ReadText(test::Source("examples/seed1/exp1.json")));
  job["robot"] = test::Source("examples/seed1/") + job["robot"].get<std::string>();
  for (auto& d : job["datasets"]) d["path"] = test::Source("examples/seed1/") + d["path"].get<std::string>();
  job["solver"]["num_threads"] = threads;
  job["name"] = "exp1";
  const fs::path file = dir / ("exp1_threads" + std::to_string(threads) + ".json");
  test::WriteFile(file, job.dump(1));
  return file;
}

// result.json without what is allowed to differ: times, and the job file's name.
nlohmann::json WithoutTimes(nlohmann::json j) {
  if (j.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string& k = it.key();
      if (k.size() >= 2 && k.compare(k.size() - 2, 2, "_s") == 0) continue;  // time_s, total_s, ...
      if (k == "file") continue;
      out[k] = WithoutTimes(it.value());
    }
    return out;
  }
  if (j.is_array()) {
    for (auto& x : j) x = WithoutTimes(x);
  }
  return j;
}

nlohmann::json ResultOf(const fs::path& dir) {
  return WithoutTimes(nlohmann::json::parse(test::ReadText(dir / "result.json")));
}

// The stated tolerance between 1 and 2 threads: estimates, costs and errors
// within 1e-9 relative (+1e-15 absolute); the statistics of the noise-free
// re-solve against the truth (truth_equivalent, z-scores, truth_check), which
// drifts along a rank-deficient direction by round-off, within 1e-6 σ.
void ExpectClose(const nlohmann::json& a, const nlohmann::json& b, const std::string& path, int* compared) {
  ASSERT_EQ(a.type(), b.type()) << path;
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      ASSERT_TRUE(b.contains(it.key())) << path << "." << it.key();
      ExpectClose(it.value(), b.at(it.key()), path + "." + it.key(), compared);
    }
  } else if (a.is_array()) {
    ASSERT_EQ(a.size(), b.size()) << path;
    for (size_t i = 0; i < a.size(); ++i) ExpectClose(a[i], b[i], path + "[" + std::to_string(i) + "]", compared);
  } else if (a.is_number_float()) {
    const double x = a.get<double>(), y = b.get<double>();
    const bool truth_statistic = path.find("truth_equivalent") != std::string::npos ||
                                 path.find("z_score") != std::string::npos ||
                                 path.find("truth_check") != std::string::npos;
    const double tolerance =
        truth_statistic ? 1e-6 * std::max(1.0, std::abs(x)) : 1e-9 * std::max(std::abs(x), std::abs(y)) + 1e-15;
    EXPECT_LE(std::abs(x - y), tolerance) << path << ": " << x << " vs " << y;
    ++*compared;
  } else if (path.size() < 8 || path.compare(path.size() - 8, 8, ".message") != 0) {
    EXPECT_EQ(a, b) << path;  // Ceres' message prints the last step's relative cost change
  }
}

TEST(Determinism, ARunRepeatedGivesTheSameBytes) {
  const fs::path dir = test::ScratchDir("run");
  const fs::path job = SeedJob(dir, 2);
  test::RunJobResult(job, dir / "first");
  test::RunJobResult(job, dir / "second");
  for (const char* file : {"robot.json", "residuals.csv", "identifiability.json"}) {
    EXPECT_EQ(test::ReadText(dir / "first" / file), test::ReadText(dir / "second" / file)) << file;
  }
  EXPECT_EQ(ResultOf(dir / "first").dump(), ResultOf(dir / "second").dump());
}

TEST(Determinism, OneAndTwoThreadsAgreeWithinTheStatedTolerance) {
  const fs::path dir = test::ScratchDir("threads");
  test::RunJobResult(SeedJob(dir, 1), dir / "one");
  test::RunJobResult(SeedJob(dir, 2), dir / "two");
  nlohmann::json one = ResultOf(dir / "one"), two = ResultOf(dir / "two");
  one["solver"].erase("num_threads");
  two["solver"].erase("num_threads");
  int compared = 0;
  ExpectClose(one, two, "result", &compared);
  EXPECT_GT(compared, 500);  // the whole file was compared, not a corner of it
  // The per-sample table agrees in every printed digit.
  EXPECT_EQ(test::ReadText(dir / "one/residuals.csv"), test::ReadText(dir / "two/residuals.csv"));
}

TEST(Determinism, AnAnalysisRepeatedGivesTheSameBytes) {
  const fs::path dir = test::ScratchDir("analyze");
  const fs::path job = SeedJob(dir, 2);
  for (const char* out : {"first", "second"}) {
    const test::Output o = test::Calib("analyze --quiet " + job.string() + " --out " + (dir / out).string());
    ASSERT_EQ(o.code, 0) << o.text;
  }
  EXPECT_EQ(test::ReadText(dir / "first/identifiability.json"), test::ReadText(dir / "second/identifiability.json"));
}

TEST(Determinism, ASimulationRepeatedGivesTheSameBytes) {
  const fs::path dir = test::ScratchDir("simulate");
  for (const char* out : {"first", "second"}) {
    const test::Output o =
        test::Calib("simulate --scenario tracker --seed 5 --samples 40 --held_out 10 --out " + (dir / out).string());
    ASSERT_EQ(o.code, 0) << o.text;
  }
  int files = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(dir / "first")) {
    if (!e.is_regular_file() || e.path().filename().string()[0] == '.') continue;  // the output marker names its writer
    EXPECT_EQ(test::ReadText(e.path()), test::ReadText(dir / "second" / e.path().filename())) << e.path().filename();
    ++files;
  }
  EXPECT_GE(files, 3);
}

TEST(Determinism, AMonteCarloStudyDoesNotDependOnItsThreads) {
  const CalibrationProblem job = LoadJob(test::Source("examples/seed1/exp1.json"), SilentReporter());
  MonteCarloOptions o;
  o.draws = 12;
  o.seed = 3;
  o.threads = 2;
  const MonteCarloResult a = RunMonteCarlo(job, o, SilentReporter());
  const MonteCarloResult b = RunMonteCarlo(job, o, SilentReporter());
  EXPECT_EQ(a.nees, b.nees);  // bit for bit: each draw has its own stream and solve
  EXPECT_EQ(a.whitened_cost, b.whitened_cost);
  o.threads = 1;
  const MonteCarloResult c = RunMonteCarlo(job, o, SilentReporter());
  EXPECT_NEAR(a.nees, c.nees, 1e-9 * a.nees);
  EXPECT_NEAR(a.whitened_cost, c.whitened_cost, 1e-9);
  ASSERT_EQ(a.parameters.size(), c.parameters.size());
  for (size_t i = 0; i < a.parameters.size(); ++i) {
    EXPECT_NEAR(a.parameters[i].variance_ratio, c.parameters[i].variance_ratio, 1e-9) << i;
  }
}

}  // namespace
}  // namespace calib
