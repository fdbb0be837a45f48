// `calib bench`: which settings a "bench" block names, that every setting
// that should reach the reference's solution does (numeric differences and
// other linear solvers are independent routes to the same minimum), that a
// setting changing the cost function is not counted as agreeing, and the
// command's files and errors.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "calib/analysis/settings_bench.h"
#include "calib/engine/job.h"
#include "models/base/errors.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Calib;
using test::Output;
using test::ReadText;
using test::ScratchDir;
using test::Source;
using test::WriteFile;

const CalibrationProblem& Exp1() {
  static const CalibrationProblem p = LoadJob(Source("examples/seed1/exp1.json"), SilentReporter());
  return p;
}

const CalibrationProblem& Fixture() {
  static const CalibrationProblem p = LoadJob(Source("examples/planar/fixture.json"), SilentReporter());
  return p;
}

std::set<std::string> Names(const BenchOptions& o) {
  std::set<std::string> names;
  for (const BenchSetting& s : o.settings) names.insert(s.name);
  return names;
}

TEST(BenchSettings, DefaultsVaryEachDimensionAroundTheJobsSettings) {
  const BenchOptions o = ReadBenchOptions(Exp1(), nullptr, "exp1.json", "bench");
  ASSERT_FALSE(o.settings.empty());
  const BenchSetting& ref = o.settings[0];
  EXPECT_EQ(ref.name, "reference");
  EXPECT_EQ(ref.linear_solver, LinearSolver::kDenseQr);  // the job's own
  EXPECT_EQ(ref.trust_region, TrustRegion::kLevenbergMarquardt);
  EXPECT_EQ(ref.derivatives, Derivatives::kChainRule);
  EXPECT_FALSE(ref.loss.has_value());
  const std::set<std::string> names = Names(o);
  EXPECT_EQ(names.size(), o.settings.size()) << "names are unique";
  for (const char* n : {"dense_qr (lapack)",
                        "dense_normal_cholesky (eigen)",
                        "sparse_normal_cholesky (suite_sparse)",
                        "sparse_normal_cholesky (eigen_sparse)",
                        "cgnr",
                        "dogleg",
                        "dogleg_subspace",
                        "no jacobi scaling",
                        "2 threads",
                        "loss huber(1)",
                        "chain_autodiff derivatives",
                        "numeric derivatives"}) {
    EXPECT_TRUE(names.count(n)) << n;
  }
  // Each non-reference setting differs from the reference in one dimension.
  for (size_t k = 1; k < o.settings.size(); ++k) EXPECT_EQ(o.settings[k].name.find(", "), std::string::npos);
  // The self-touch problem has no blocks Schur elimination could remove.
  for (const BenchSetting& s : o.settings) EXPECT_FALSE(IsSchur(s.linear_solver)) << s.name;
  EXPECT_EQ(o.repeats, 5);
  EXPECT_EQ(o.warmup, 1);
  EXPECT_DOUBLE_EQ(o.cost_tolerance, 1e-9);
}

TEST(BenchSettings, SchurSolversWhenTheDatasetsOwnBlocksAreFree) {
  // The fixture's three planes are free: eliminable blocks.
  const std::set<std::string> names = Names(ReadBenchOptions(Fixture(), nullptr, "fixture.json", "bench"));
  for (const char* n : {"dense_schur (eigen)", "sparse_schur (suite_sparse)", "iterative_schur"}) {
    EXPECT_TRUE(names.count(n)) << n;
  }
}

TEST(BenchSettings, ProductTakesEveryCombinationOfTheListedValues) {
  const nlohmann::json block = {{"combine", "product"},
                                {"linear_solver", {"dense_qr", "dense_normal_cholesky"}},
                                {"dense_backend", {"eigen"}},
                                {"derivatives", {"chain_rule", "numeric"}},
                                {"repeats", 2},
                                {"warmup", 0}};
  const BenchOptions o = ReadBenchOptions(Exp1(), block, "s.json", "");
  // The reference, then 2 x 2 combinations less the one equal to it.
  ASSERT_EQ(o.settings.size(), 4u);
  EXPECT_EQ(o.settings[0].name, "reference");
  const std::set<std::string> names = Names(o);
  EXPECT_TRUE(names.count("numeric derivatives"));
  EXPECT_TRUE(names.count("dense_normal_cholesky (eigen)"));
  EXPECT_TRUE(names.count("dense_normal_cholesky (eigen), numeric derivatives"));
  EXPECT_EQ(o.repeats, 2);
  EXPECT_EQ(o.warmup, 0);
}

void ExpectError(const nlohmann::json& block, const std::string& expected) {
  try {
    ReadBenchOptions(Exp1(), block, "job.json", "bench");
    ADD_FAILURE() << "accepted " << block.dump();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("job.json"), std::string::npos) << what;
    EXPECT_NE(what.find(expected), std::string::npos) << what;
  }
}

TEST(BenchSettings, BadBlocksAreErrorsNamingTheFileAndKey) {
  ExpectError({{"linear_solvers", {"dense_qr"}}}, "bench.linear_solvers");
  ExpectError({{"trust_region", {"newton"}}}, "newton");
  ExpectError({{"threads", {0}}}, "bench.threads");
  ExpectError({{"threads", {1.5}}}, "bench.threads");
  ExpectError({{"jacobi_scaling", {"yes"}}}, "bench.jacobi_scaling");
  ExpectError({{"repeats", 0}}, "bench.repeats");
  ExpectError({{"combine", "all"}}, "bench.combine");
  ExpectError({{"derivatives", nlohmann::json::array()}}, "bench.derivatives");
  ExpectError({{"loss", {{{"type", "huber"}, {"scal", 1}}}}}, "scal");
}

TEST(BenchSettings, AJobsBenchBlockIsCheckedWhenTheJobLoads) {
  RegisterBenchJobBlock();  // as calib does: the block is the bench command's
  const auto dir = ScratchDir("job");
  nlohmann::json job = nlohmann::json::parse(ReadText(Source("examples/seed1/exp1.json")));
  job["robot"] = Source("models/robots/icub_v1.json");
  job["datasets"][0]["path"] = Source("datasets/data/icub_selftouch/dataset.json");
  job["bench"] = {{"repeat", 3}};
  WriteFile(dir / "job.json", job.dump());
  try {
    LoadJob(dir / "job.json", SilentReporter());
    ADD_FAILURE() << "a misspelt bench key was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bench.repeat"), std::string::npos) << e.what();
  }
}

TEST(SettingsBench, RoutesToTheSameMinimumAgreeAndALossDoesNotCount) {
  nlohmann::json block = {{"linear_solver", {"dense_qr", "dense_normal_cholesky"}},
                          {"dense_backend", {"eigen"}},
                          {"trust_region", {"levenberg_marquardt", "dogleg_traditional"}},
                          {"jacobi_scaling", {true}},
                          {"threads", {1}},
                          {"loss", {{{"type", "huber"}, {"scale", 1.0}}}},
                          {"derivatives", {"chain_rule", "numeric"}},
                          {"repeats", 1},
                          {"warmup", 0}};
  BenchOptions o = ReadBenchOptions(Exp1(), block, "s.json", "");
  ASSERT_EQ(o.settings.size(), 5u);  // reference, cholesky, dogleg, huber, numeric
  o.combine_winners = false;         // (tested below)
  const BenchReport r = RunSettingsBench(Exp1(), o, SilentReporter());
  ASSERT_EQ(r.results.size(), 5u);
  EXPECT_EQ(r.num_residuals, 900);
  EXPECT_EQ(r.num_parameters, 48);
  const BenchResult& ref = r.results[0];
  EXPECT_TRUE(ref.converged);
  EXPECT_TRUE(ref.agrees);
  EXPECT_EQ(ref.cost_relative_difference, 0.0);
  EXPECT_LT(ref.final_cost, ref.initial_cost);
  for (const BenchResult& b : r.results) {
    ASSERT_TRUE(b.error.empty()) << b.setting.name << ": " << b.error;
    ASSERT_EQ(b.times_s.size(), 1u);
    EXPECT_GT(b.median_s, 0);
    EXPECT_LE(b.min_s, b.median_s);
    EXPECT_LE(b.median_s, b.max_s);
    if (b.setting.loss) {
      EXPECT_FALSE(b.comparable);
      EXPECT_FALSE(b.agrees);
      // A robust loss weighs the samples differently: a different cost.
      EXPECT_GT(b.cost_relative_difference, 1e-3);
      continue;
    }
    // Numeric differences, another factorisation, another trust region: the
    // same minimum, the same solution to well under the data's resolution.
    EXPECT_TRUE(b.agrees) << b.setting.name << ": relative cost difference " << b.cost_relative_difference;
    // Parameters: within a small fraction of their standard deviation.
    EXPECT_GE(b.parameter_max_difference_sigma, 0) << b.setting.name;
    EXPECT_LT(b.parameter_max_difference_sigma, 0.05) << b.setting.name;
  }
  ASSERT_GE(r.fastest_agreeing, 0);
  EXPECT_TRUE(r.results[r.fastest_agreeing].agrees);
  const nlohmann::json j = ToJson(r);
  EXPECT_EQ(j["results"].size(), 5u);
  EXPECT_EQ(j["fastest"]["name"], r.results[r.fastest_agreeing].setting.name);
}

// The extra setting after one-at-a-time: each solver dimension at its
// fastest agreeing value. Which values win depends on the machine; what
// must hold is that each is the reference's or that of a faster agreeing
// setting that varied that dimension alone.
TEST(SettingsBench, FastestOfEachCombinesTheWinnersOfEachDimension) {
  const nlohmann::json block = {{"linear_solver", {"dense_qr", "dense_normal_cholesky"}},
                                {"dense_backend", {"eigen"}},
                                {"trust_region", {"levenberg_marquardt", "dogleg_traditional"}},
                                {"threads", {1, 2}},
                                {"derivatives", {"chain_rule"}},
                                {"jacobi_scaling", {true}},
                                {"repeats", 3},
                                {"warmup", 1}};
  const BenchOptions o = ReadBenchOptions(Exp1(), block, "s.json", "");
  ASSERT_TRUE(o.combine_winners);
  const size_t n = o.settings.size();
  const BenchReport r = RunSettingsBench(Exp1(), o, SilentReporter());
  ASSERT_GE(r.results.size(), n);
  ASSERT_LE(r.results.size(), n + 1);
  const BenchResult& ref = r.results[0];
  ASSERT_TRUE(ref.agrees);
  // The fastest agreeing setting that differs from the reference in the
  // dimension `d` alone (0 linear solver, 1 trust region, 2 threads).
  auto winner_of = [&](int d) {
    const BenchResult* best = &ref;
    for (size_t k = 1; k < n; ++k) {
      const BenchSetting& s = r.results[k].setting;
      const bool diff[3] = {s.linear_solver != ref.setting.linear_solver || s.backend != ref.setting.backend,
                            s.trust_region != ref.setting.trust_region,
                            s.threads != ref.setting.threads};
      const bool only_d = diff[d] && diff[(d + 1) % 3] == false && diff[(d + 2) % 3] == false && !s.loss &&
                          s.derivatives == ref.setting.derivatives && s.jacobi_scaling == ref.setting.jacobi_scaling;
      if (only_d && r.results[k].agrees && r.results[k].median_s < best->median_s) best = &r.results[k];
    }
    return best->setting;
  };
  const BenchSetting solver = winner_of(0), region = winner_of(1), threads = winner_of(2);
  const int changed = (solver.linear_solver != ref.setting.linear_solver) +
                      (region.trust_region != ref.setting.trust_region) + (threads.threads != ref.setting.threads);
  if (changed < 2) {
    EXPECT_EQ(r.results.size(), n) << "one winner or none: that setting was timed already";
    return;
  }
  ASSERT_EQ(r.results.size(), n + 1);
  const BenchSetting& c = r.results[n].setting;
  EXPECT_EQ(c.name.rfind("fastest of each: ", 0), 0u) << c.name;
  EXPECT_EQ(c.linear_solver, solver.linear_solver);
  EXPECT_EQ(c.trust_region, region.trust_region);
  EXPECT_EQ(c.threads, threads.threads);
  EXPECT_EQ(c.derivatives, Derivatives::kChainRule);
  EXPECT_TRUE(r.results[n].agrees) << r.results[n].cost_relative_difference;
}

TEST(SettingsBench, SchurEliminationOfThePlanesReachesTheReference) {
  const nlohmann::json block = {{"combine", "product"},
                                {"linear_solver", {"dense_schur", "sparse_schur", "iterative_schur"}},
                                {"repeats", 1},
                                {"warmup", 0}};
  const BenchReport r = RunSettingsBench(Fixture(), ReadBenchOptions(Fixture(), block, "s.json", ""), SilentReporter());
  ASSERT_EQ(r.results.size(), 6u);  // reference + (dense_schur, sparse_schur) x 2 backends + iterative_schur
  for (const BenchResult& b : r.results) {
    ASSERT_TRUE(b.error.empty()) << b.setting.name << ": " << b.error;
    EXPECT_TRUE(b.agrees) << b.setting.name << ": " << b.termination << ", " << b.cost_relative_difference;
  }
}

TEST(BenchCommand, WritesTheTablesAndNamesTheFastestAgreeingSetting) {
  const auto dir = ScratchDir("cli");
  WriteFile(dir / "settings.json",
            R"({"combine": "product", "linear_solver": ["dense_qr", "dense_normal_cholesky"],
                "dense_backend": ["eigen"], "warmup": 0})");
  const Output out = Calib("bench " + Source("examples/seed1/exp1.json") + " --out " + (dir / "b").string() +
                           " --settings " + (dir / "settings.json").string() + " --repeats 2");
  ASSERT_EQ(out.code, 0) << out.text;
  EXPECT_NE(out.text.find("bench [2/2] dense_normal_cholesky (eigen)"), std::string::npos) << out.text;
  EXPECT_NE(out.text.find("fastest agreeing setting"), std::string::npos) << out.text;
  const nlohmann::json j = nlohmann::json::parse(ReadText(dir / "b" / "bench.json"));
  EXPECT_EQ(j["repeats"], 2);
  ASSERT_EQ(j["results"].size(), 2u);
  EXPECT_EQ(j["results"][1]["times_s"].size(), 2u);
  const std::string md = ReadText(dir / "b" / "bench.md");
  EXPECT_NE(md.find("Fastest setting that agrees"), std::string::npos);
  EXPECT_NE(md.find("plots/bench.svg"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "b" / "plots" / "bench.svg"));
  EXPECT_NE(ReadText(dir / "b" / "bench.html").find("data:image/svg+xml;base64,"), std::string::npos);
}

TEST(BenchCommand, ABadSettingsFileIsExit2AndWritesNothing) {
  const auto dir = ScratchDir("bad");
  WriteFile(dir / "settings.json", R"({"linear_solver": ["dense_qr", "cholesky"]})");
  const Output out = Calib("bench " + Source("examples/seed1/exp1.json") + " --out " + (dir / "b").string() +
                           " --settings " + (dir / "settings.json").string());
  EXPECT_EQ(out.code, 2) << out.text;
  EXPECT_NE(out.text.find("settings.json"), std::string::npos) << out.text;
  EXPECT_NE(out.text.find("linear_solver"), std::string::npos) << out.text;
  EXPECT_NE(out.text.find("cholesky"), std::string::npos) << out.text;
  EXPECT_FALSE(std::filesystem::exists(dir / "b"));
}

}  // namespace
}  // namespace calib
