// The `calib` command line as a user meets it: help, bad input, failed solves
// (non-zero exit, nothing written) and a complete simulate -> run round trip.
#include <ceres/version.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "calib_version.h"
#include "datasets/dataset.h"
#include "datasets/io/robot_io.h"
#include "datasets/skin_touch/skin_touch_dataset.h"
#include "models/base/quantity.h"
#include "tests/job_fixture.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::ScratchDir;
using test::Source;

using test::Calib;
using test::Output;

// A job on the self-touch dataset in `data`, with `solver` as its solver block.
test::JobBuilder JobFor(const std::filesystem::path& data, const nlohmann::json& solver) {
  test::JobBuilder job(Source("models/robots/icub_v1.json"));
  job.AcceptImplausible()
      .Dataset("skin_touch", data / "dataset.json")
      .Free({"r_*", "l_shoulder_*", "l_elbow", "l_wrist_prosup"})
      .Fixed({"r_eye_*"})
      .Set("perturbation", {{"fraction", 0.1}, {"trials", 2}, {"seed", 3}})
      .Set("solver", solver);
  return job;
}

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // One folder per process: ctest -j runs the cases of this suite in parallel processes.
    data_ = new std::filesystem::path(std::filesystem::path(::testing::TempDir()) /
                                      ("calib_cli_data_" + std::to_string(getpid())));
    std::filesystem::remove_all(*data_);
    const Output sim = Calib("simulate --quiet --samples 80 --held_out 30 --seed 4 --robot " +
                             Source("models/robots/icub_v1.json") + " --out " + data_->string());
    ASSERT_EQ(sim.code, 0) << sim.text;
  }
  static std::filesystem::path* data_;
};
std::filesystem::path* CliTest::data_ = nullptr;

TEST_F(CliTest, HelpDocumentsCommandsAndFlags) {
  const Output top = Calib("--help");
  EXPECT_EQ(top.code, 0);
  for (const char* c : {"run", "simulate", "tables"}) EXPECT_NE(top.text.find(c), std::string::npos);
  const Output run = Calib("run --help");
  EXPECT_EQ(run.code, 0);
  EXPECT_NE(run.text.find("--out"), std::string::npos);
  EXPECT_NE(run.text.find("--quiet"), std::string::npos);
  const Output sim = Calib("simulate --help");
  EXPECT_NE(sim.text.find("--encoder_sigma_deg"), std::string::npos);
}

TEST_F(CliTest, VersionNamesTheEngineAndCeres) {
  for (const char* arg : {"--version", "version"}) {
    const Output v = Calib(arg);
    EXPECT_EQ(v.code, 0) << arg;
    EXPECT_EQ(v.text, std::string("calib ") + CALIB_VERSION + " (Ceres Solver " + CERES_VERSION_STRING + ")\n") << arg;
  }
}

// Whole datasets drawn again from the recipe the simulation recorded, each
// calibrated by the job; a dataset without a recipe, or a bad --draw, is refused.
TEST_F(CliTest, MonteCarloRedrawsTheSimulatedDatasetAndRefusesOneWithoutItsRecipe) {
  const std::filesystem::path dir = ScratchDir("montecarlo");
  const nlohmann::json meta = nlohmann::json::parse(test::ReadText(*data_ / "dataset.json"));
  ASSERT_EQ(meta["simulation"]["recipe"]["scenario"], "self_touch");
  EXPECT_EQ(meta["simulation"]["recipe"]["samples"], 80);
  EXPECT_EQ(meta["simulation"]["recipe"]["seed"], 4);
  JobFor(*data_, {{"linear_solver", "dense_qr"}}).Write(dir);
  std::filesystem::create_directories(dir / "tmp");  // where the draws go (TMPDIR)
  const Output o = test::RunShell("TMPDIR=" + (dir / "tmp").string() + " " + CALIB_BINARY + " montecarlo " +
                                  (dir / "job.json").string() + " --out " + (dir / "mc").string() +
                                  " --draws 2 --seed 11 --threads 1 --quiet");
  ASSERT_EQ(o.code, 0) << o.text;
  const nlohmann::json r = nlohmann::json::parse(test::ReadText(dir / "mc" / "montecarlo.json"));
  EXPECT_EQ(r["draw"], "simulator");
  EXPECT_EQ(r["seeds"], nlohmann::json::parse("[11, 12]"));
  ASSERT_EQ(r["jobs"].size(), 1u);
  EXPECT_EQ(r["jobs"][0]["runs"], 2) << r.dump(1);
  EXPECT_GT(r["jobs"][0]["values"].get<int>(), 2 * 30);
  EXPECT_TRUE(std::isfinite(r["jobs"][0]["pooled_rms_z"].get<double>()));
  EXPECT_NE(o.text.find("pooled rms z"), std::string::npos) << o.text;
  // The draws were made in folders of their own, and none is left behind.
  EXPECT_TRUE(std::filesystem::is_empty(dir / "tmp"));

  JobFor(Source("datasets/data/icub_selftouch"), {{"linear_solver", "dense_qr"}}).Write(dir, "bundled.json");
  const Output bundled =
      Calib("montecarlo " + (dir / "bundled.json").string() + " --out " + (dir / "mc2").string() + " --draws 2");
  EXPECT_EQ(bundled.code, 2) << bundled.text;
  EXPECT_NE(bundled.text.find("simulation.recipe"), std::string::npos) << bundled.text;
  EXPECT_FALSE(std::filesystem::exists(dir / "mc2"));
  // No draw can be made (no temporary folder): a failed study, nothing written.
  const Output failed = test::RunShell("TMPDIR=" + (dir / "missing").string() + " " + CALIB_BINARY + " montecarlo " +
                                       (dir / "job.json").string() + " --out " + (dir / "mc4").string() +
                                       " --draws 2 --quiet");
  EXPECT_EQ(failed.code, 1) << failed.text;
  EXPECT_NE(failed.text.find("0 of 2 draws gave a truth check"), std::string::npos) << failed.text;
  EXPECT_FALSE(std::filesystem::exists(dir / "mc4"));
  const Output bad = Calib("montecarlo " + (dir / "job.json").string() + " --out " + (dir / "mc3").string() +
                           " --draw noise");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.text.find("--draw: expected simulator or model"), std::string::npos) << bad.text;
}

TEST_F(CliTest, CorrectHasNoDefaultRobot) {
  // The calibrated model must be given: no default robot (once the iCub's,
  // whatever robot the map was made from).
  const Output help = Calib("correct --help");
  ASSERT_EQ(help.code, 0);
  const size_t robot = help.text.find("--robot");
  ASSERT_NE(robot, std::string::npos);
  EXPECT_NE(help.text.find("(default: \"\")", robot), std::string::npos) << help.text;
}

TEST_F(CliTest, NoFreeValueReadByAnyDatasetIsAClearError) {
  // The eyes are on no self-touch path: run and analyze say so, exit 2, no abort.
  const auto dir = ScratchDir("offpath");
  test::IcubSkinTouchJob().Free({"l_eye_tilt"}).Write(dir);
  for (const char* command : {"run", "analyze"}) {
    const Output out =
        Calib(std::string(command) + " --quiet " + (dir / "job.json").string() + " --out " + (dir / command).string());
    EXPECT_EQ(out.code, 2) << command << ": " << out.text;
    EXPECT_NE(out.text.find("no free parameter is read by any dataset"), std::string::npos) << out.text;
    EXPECT_FALSE(std::filesystem::exists(dir / command));
  }
}

TEST_F(CliTest, UnknownCommandAndFlagAreRejected) {
  EXPECT_EQ(Calib("calibrate x.json").code, 2);
  const Output flag = Calib("run x.json --out /tmp/x --samples 3");
  EXPECT_EQ(flag.code, 2);
  EXPECT_NE(flag.text.find("calib run: --samples is not a flag of run (simulate takes it)"), std::string::npos)
      << flag.text;
  const Output unknown = Calib("run x.json --out /tmp/x --no_such_flag 3");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.text.find("calib run: unknown flag --no_such_flag"), std::string::npos) << unknown.text;
  EXPECT_NE(unknown.text.find("usage: calib run JOB.json --out DIR"), std::string::npos) << unknown.text;
}

// A usage error names what is missing or extra, and what was expected.
TEST_F(CliTest, UsageErrorsNameWhatIsMissing) {
  const auto dir = ScratchDir("usage");
  const std::string cd = "cd " + dir.string() + " && " + CALIB_BINARY + " ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"run job.json", "error: calib run: missing --out DIR (the output folder)\nusage: calib run JOB.json"},
      {"run", "calib run: missing --out DIR (the output folder); expected 1 job file (JOB.json), got 0\n"},
      {"run a.json b.json --out o", "calib run: expected 1 job file (JOB.json), got 2: 'a.json', 'b.json'\n"},
      {"evaluate robot.json --out o",
       "calib evaluate: expected 2 or more files (MODEL.json, then one or more DATASET.json), got 1: 'robot.json'"},
      {"montecarlo --out o", "calib montecarlo: expected 1 or more job files (JOB.json...), got 0"},
      {"simulate extra --out o", "calib simulate: expected no positional arguments (only flags), got 1: 'extra'"},
      {"correct --points p.csv", "calib correct: missing --out OUT.csv (the file to write)"},
      {"correct --targets t.csv --out o.csv",
       "calib correct: missing --robot CALIBRATED (the calibrated robot.json), "
       "--nominal NOMINAL"},
      {"tables", "calib tables: expected 1 or more folders"},
      {"analyze job.json --count 3 --out o",
       "calib analyze: --count is not a flag of analyze (select-poses takes it); see calib analyze --help"},
      {"run job.json --out", "calib run: --out: missing value"},
      {"run job.json --out o --quiet=maybe", "calib run: --quiet: invalid value 'maybe'"},
  };
  for (const auto& [args, message] : cases) {
    const Output o = test::RunShell(cd + args);
    EXPECT_EQ(o.code, 2) << args << ": " << o.text;
    EXPECT_NE(o.text.find(message), std::string::npos) << args << ": " << o.text;
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

// --quiet: the run's final lines (the result, the rank, what was written)
// and nothing else; without it, the warnings and the per-frame lines too.
TEST_F(CliTest, QuietPrintsOnlyErrorsAndTheFinalLines) {
  const auto dir = ScratchDir("quiet");
  JobFor(*data_, {{"max_iterations", 300}}).Write(dir);
  const Output loud = Calib("run " + (dir / "job.json").string() + " --out " + (dir / "loud").string());
  ASSERT_EQ(loud.code, 0) << loud.text;
  for (const char* part : {"WARNING: rank-deficient", "frame accuracy in", "[start 1/2]"}) {
    EXPECT_NE(loud.text.find(part), std::string::npos) << part << "\n" << loud.text;
  }
  const Output quiet = Calib("run --quiet " + (dir / "job.json").string() + " --out " + (dir / "quiet").string());
  ASSERT_EQ(quiet.code, 0) << quiet.text;
  const nlohmann::json r = nlohmann::json::parse(test::ReadText(dir / "quiet" / "result.json"));
  const std::string name = r["job"]["name"];
  std::istringstream lines(quiet.text);
  std::vector<std::string> got;
  for (std::string line; std::getline(lines, line);) got.push_back(line);
  ASSERT_EQ(got.size(), 3u) << quiet.text;
  const std::string before = Length(r["metrics"]["before"]["mean_m"].get<double>());
  const std::string after = Length(r["metrics"]["after"]["mean_m"].get<double>());
  EXPECT_EQ(got[0].rfind(name + ": mean error " + before + " -> " + after + " over ", 0), 0u) << got[0];
  EXPECT_EQ(got[1].rfind("identifiability: rank ", 0), 0u) << got[1];
  EXPECT_EQ(got[2].rfind("wrote " + (dir / "quiet").string() + "/{result.json,", 0), 0u) << got[2];
  // The warnings are still in the files.
  EXPECT_NE(test::ReadText(dir / "quiet" / "report.md").find("rank"), std::string::npos);
  // analyze --quiet: its result line and what it wrote, not the list of combinations.
  const Output analyze = Calib("analyze --quiet " + (dir / "job.json").string() + " --out " + (dir / "an").string());
  ASSERT_EQ(analyze.code, 0) << analyze.text;
  EXPECT_EQ(analyze.text.find("  - "), std::string::npos) << analyze.text;
  EXPECT_EQ(std::count(analyze.text.begin(), analyze.text.end(), '\n'), 2) << analyze.text;
}

TEST_F(CliTest, BadJobExitsNonZeroAndWritesNothing) {
  const auto dir = ScratchDir("bad");
  test::JobBuilder("r.json").Set("parameters", nlohmann::json::object()).Set("typo", 1).Write(dir);
  const Output out = Calib("run " + (dir / "job.json").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(out.code, 2);
  EXPECT_NE(out.text.find("job.json"), std::string::npos) << out.text;
  EXPECT_NE(out.text.find("typo: unknown key"), std::string::npos) << out.text;  // refused for the key, not the robot
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
}

TEST_F(CliTest, NonConvergedSolveExitsNonZeroAndKeepsOldOutput) {
  const auto dir = ScratchDir("noconv");
  JobFor(*data_, {{"max_iterations", 1}}).Write(dir);
  // An earlier output of calib in the place: an analysis.
  ASSERT_EQ(Calib("analyze --quiet " + (dir / "job.json").string() + " --out " + (dir / "out").string()).code, 0);
  const std::string before = test::ReadText(dir / "out" / "identifiability.json");
  const Output out = Calib("run --quiet " + (dir / "job.json").string() + " --out " + (dir / "out").string());
  EXPECT_EQ(out.code, 1);
  EXPECT_NE(out.text.find("no start converged"), std::string::npos) << out.text;
  EXPECT_EQ(test::ReadText(dir / "out" / "identifiability.json"), before);
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "result.json"));
}

TEST_F(CliTest, RunWritesResultRobotAndReport) {
  const auto dir = ScratchDir("good");
  JobFor(*data_, {{"max_iterations", 300}}).Write(dir);
  const Output out = Calib("run --quiet " + (dir / "job.json").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(out.code, 0) << out.text;
  nlohmann::json r;
  std::ifstream(dir / "out" / "result.json") >> r;
  for (const char* k : {"parameters", "metrics", "trials", "solver"}) ASSERT_TRUE(r.contains(k)) << k;
  for (const char* k : {"name", "nominal", "initial", "final", "free"})
    EXPECT_TRUE(r["parameters"][0].contains(k)) << k;
  for (const char* phase : {"before", "after"}) {
    for (const char* k : {"mean_m", "rms_m", "median_m", "max_m", "per_dataset", "held_out"}) {
      EXPECT_TRUE(r["metrics"][phase].contains(k)) << phase << "." << k;
    }
  }
  EXPECT_EQ(r["trials"].size(), 2u);
  for (const char* k : {"iterations", "termination", "time_s"}) EXPECT_TRUE(r["solver"].contains(k)) << k;
  EXPECT_LT(r["metrics"]["after"]["held_out"]["mean_m"].get<double>(),
            0.2 * r["metrics"]["before"]["held_out"]["mean_m"].get<double>());
  // Each estimate's std, truth-equivalent and z-score, and their summary.
  int with_z = 0, beyond = 0;
  double sum_sq = 0;
  for (const nlohmann::json& p : r["parameters"]) {
    if (!p.contains("z_score")) continue;
    ++with_z;
    const double z = p["z_score"];
    EXPECT_NEAR(z, (p["final"].get<double>() - p["truth_equivalent"].get<double>()) / p["std"].get<double>(), 1e-9);
    sum_sq += z * z;
    beyond += std::abs(z) > 3;
  }
  ASSERT_GT(with_z, 0);
  const nlohmann::json& check = r["metrics"]["truth_check"];
  EXPECT_EQ(check["count"], with_z);
  EXPECT_NEAR(check["z_rms"].get<double>(), std::sqrt(sum_sq / with_z), 1e-9);
  EXPECT_EQ(check["beyond_3_sigma"], beyond);
  // residuals.csv: one row per sample; its errors and whitened norms agree with
  // result.json (the mean error, and sum |W r|^2 = 2 x the final cost: no loss, no priors).
  {
    std::ifstream csv(dir / "out" / "residuals.csv");
    std::string line;
    int rows = 0;
    double mean_after = 0, chi2 = 0;
    while (std::getline(csv, line)) {
      if (line.empty() || line[0] == '#' || line.rfind("dataset,", 0) == 0) continue;
      std::stringstream cells(line);
      std::vector<std::string> c;
      for (std::string x; std::getline(cells, x, ',');) c.push_back(x);
      ASSERT_EQ(c.size(), 6u) << line;
      EXPECT_EQ(c[1], std::to_string(rows));
      mean_after += std::stod(c[3]);
      chi2 += std::stod(c[4]) * std::stod(c[4]);
      ++rows;
    }
    ASSERT_EQ(rows, r["metrics"]["after"]["count"].get<int>());
    EXPECT_NEAR(mean_after / rows, r["metrics"]["after"]["mean_m"].get<double>(), 1e-8);
    EXPECT_NEAR(chi2, 2 * r["solver"]["final_cost"].get<double>(), 1e-4 * chi2);
  }
  // The calibrated model loads as a robot model and reproduces the reported error.
  const RobotModel calibrated = LoadRobotModel(dir / "out" / "robot.json");
  DatasetSpec spec;
  spec.kind = "skin_touch";
  spec.path = *data_ / "dataset.json";
  const Dataset d = LoadDataset(spec, calibrated, SilentReporter());
  ParameterValues values = calibrated.Values();
  ConstBlocks view;
  for (const auto& v : values) view.model.push_back(v.data());
  const std::vector<double> e = d.builder->SampleErrors(view);
  double mean = 0;
  for (double x : e) mean += x / e.size();
  EXPECT_NEAR(mean, r["metrics"]["after"]["mean_m"].get<double>(), 1e-9);
  std::ifstream report(dir / "out" / "report.md");
  std::stringstream text;
  text << report.rdbuf();
  EXPECT_NE(text.str().find("End-effector error"), std::string::npos);
  // Table command reads it back.
  const Output tables = Calib("tables " + (dir / "out").string());
  EXPECT_EQ(tables.code, 0) << tables.text;
  EXPECT_NE(tables.text.find("Table II"), std::string::npos);
}

TEST_F(CliTest, RunWritesIdentifiabilityReport) {
  const auto dir = ScratchDir("ident");
  JobFor(*data_, {{"max_iterations", 300}}).Write(dir);
  const Output out = Calib("run " + (dir / "job.json").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(out.code, 0) << out.text;
  // The seed-like chain is rank-deficient by one: the run warns loudly.
  EXPECT_NE(out.text.find("WARNING: rank-deficient problem"), std::string::npos) << out.text;
  nlohmann::json id;
  std::ifstream(dir / "out" / "identifiability.json") >> id;
  for (const char* k : {"num_parameters",
                        "rank",
                        "tolerance",
                        "scaling",
                        "singular_values",
                        "observability",
                        "unidentifiable",
                        "weakly_identifiable",
                        "identifiable_set",
                        "dependent",
                        "covariance"}) {
    EXPECT_TRUE(id.contains(k)) << k;
  }
  for (const char* k : {"O1", "O2", "O3", "O4", "O5"}) EXPECT_TRUE(id["observability"][k].contains("formula")) << k;
  for (const char* k : {"parameters", "std", "correlation"}) EXPECT_TRUE(id["covariance"].contains(k)) << k;
  EXPECT_EQ(id["rank"].get<int>() + static_cast<int>(id["unidentifiable"].size()), id["num_parameters"].get<int>());
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "report.html"));
}

TEST_F(CliTest, AutoFixAndAnalyze) {
  const auto dir = ScratchDir("autofix");
  JobFor(*data_, {{"max_iterations", 300}}).Set("identifiability", {{"auto_fix", true}}).Write(dir);
  const Output run = Calib("run --quiet " + (dir / "job.json").string() + " --out " + (dir / "run").string());
  ASSERT_EQ(run.code, 0) << run.text;
  nlohmann::json r;
  std::ifstream(dir / "run" / "result.json") >> r;
  EXPECT_EQ(r["identifiability"]["auto_fixed"].size(), r["identifiability"]["dependent"].size());
  EXPECT_GE(r["identifiability"]["auto_fixed"].size(), 1u);
  const Output analyze = Calib("analyze --quiet " + (dir / "job.json").string() + " --out " + (dir / "an").string());
  ASSERT_EQ(analyze.code, 0) << analyze.text;
  EXPECT_TRUE(std::filesystem::exists(dir / "an" / "identifiability.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "an" / "report.md"));
}

TEST_F(CliTest, SelectPosesWritesALoadableSubset) {
  const auto dir = ScratchDir("select");
  JobFor(*data_, {{"max_iterations", 300}}).Write(dir);
  const Output out = Calib("select-poses --quiet " + (dir / "job.json").string() + " --count 20 --criterion O1 --out " +
                           (dir / "sel").string());
  ASSERT_EQ(out.code, 0) << out.text;
  nlohmann::json sel;
  std::ifstream(dir / "sel" / "selection.json") >> sel;
  EXPECT_EQ(sel["indices"].size(), 20u);
  EXPECT_GT(sel["index"]["after_exchange"].get<double>(), sel["index"]["random_mean"].get<double>());
  // The subset is a dataset a job can use, with the truth and held-out set.
  JobFor(dir / "sel", {{"max_iterations", 300}}).Write(dir, "job2.json");
  const Output run = Calib("run --quiet " + (dir / "job2.json").string() + " --out " + (dir / "run").string());
  ASSERT_EQ(run.code, 0) << run.text;
  nlohmann::json r;
  std::ifstream(dir / "run" / "result.json") >> r;
  EXPECT_EQ(r["metrics"]["after"]["count"].get<int>(), 20);
  EXPECT_TRUE(r["metrics"]["after"].contains("held_out"));
  EXPECT_EQ(Calib("select-poses " + (dir / "job.json").string() + " --count 5000 --out " + (dir / "x").string()).code,
            2);
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
}

TEST_F(CliTest, TablesOnMissingRunFails) {
  const Output out = Calib("tables /nonexistent/run");
  EXPECT_EQ(out.code, 2);
  EXPECT_NE(out.text.find("/nonexistent/run: no such folder"), std::string::npos) << out.text;
}

}  // namespace
}  // namespace calib
