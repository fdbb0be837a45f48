// The same job and seed give the same results byte for byte (timings aside),
// from run to run, whatever the output folder is called, and on 1 and 2
// threads: for a run (dense and eliminating solvers), an analysis, a
// simulation and a Monte Carlo study.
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

// The job's outputs that must not change: result.json without times and the
// job file's name, and the other files byte for byte.
void ExpectSameOutputs(const fs::path& a, const fs::path& b) {
  for (const char* file : {"robot.json", "residuals.csv", "identifiability.json"}) {
    EXPECT_EQ(test::ReadText(a / file), test::ReadText(b / file)) << file;
  }
  nlohmann::json ra = ResultOf(a), rb = ResultOf(b);
  ra["solver"].erase("num_threads");
  rb["solver"].erase("num_threads");
  EXPECT_EQ(ra.dump(1), rb.dump(1));
  EXPECT_GT(ra.dump().size(), 20000u);  // a whole result, not an error's
}

// Output folders with names of different lengths: the heap then lays the
// parameter blocks out differently, and an order taken from their addresses
// (as Ceres' Problem::GetParameterBlocks and ceres::Covariance have) changed
// the last bits of the noise-free re-solve and of the covariance.
TEST(Determinism, ARunRepeatedGivesTheSameBytes) {
  const fs::path dir = test::ScratchDir("run");
  const fs::path job = SeedJob(dir, 2);
  test::RunJobResult(job, dir / "first");
  test::RunJobResult(job, dir / "second_with_a_much_longer_name_than_the_first");
  test::RunJobResult(job, dir / "3");
  ExpectSameOutputs(dir / "first", dir / "second_with_a_much_longer_name_than_the_first");
  ExpectSameOutputs(dir / "first", dir / "3");
}

// The cache hands Ceres the same numbers whatever the partition, and the
// problem's columns are in the same order: 1 and 2 threads give the same bytes.
TEST(Determinism, OneAndTwoThreadsGiveTheSameBytes) {
  const fs::path dir = test::ScratchDir("threads");
  test::RunJobResult(SeedJob(dir, 1), dir / "one");
  test::RunJobResult(SeedJob(dir, 2), dir / "two");
  ExpectSameOutputs(dir / "one", dir / "two");
}

// The same with per-sample joint corrections, eliminated by SPARSE_SCHUR.
TEST(Determinism, AnEliminatingSolverGivesTheSameBytesOnOneAndTwoThreads) {
  const fs::path dir = test::ScratchDir("schur");
  nlohmann::json job = nlohmann::json::parse(test::ReadText(test::Source("examples/seed1/exp1_eiv.json")));
  job["robot"] = test::Source("examples/seed1/") + job["robot"].get<std::string>();
  for (auto& d : job["datasets"]) d["path"] = test::Source("examples/seed1/") + d["path"].get<std::string>();
  ASSERT_EQ(job["solver"]["linear_solver"], "sparse_schur");
  for (int threads : {1, 2}) {
    job["solver"]["num_threads"] = threads;
    test::WriteFile(dir / ("eiv" + std::to_string(threads) + ".json"), job.dump(1));
  }
  test::RunJobResult(dir / "eiv1.json", dir / "one");
  test::RunJobResult(dir / "eiv2.json", dir / "two_threads_and_a_longer_name");
  ExpectSameOutputs(dir / "one", dir / "two_threads_and_a_longer_name");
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
  EXPECT_EQ(a.nees, c.nees);
  EXPECT_EQ(a.whitened_cost, c.whitened_cost);
  ASSERT_EQ(a.parameters.size(), c.parameters.size());
  for (size_t i = 0; i < a.parameters.size(); ++i) {
    EXPECT_EQ(a.parameters[i].variance_ratio, c.parameters[i].variance_ratio) << i;
  }
}

}  // namespace
}  // namespace calib
