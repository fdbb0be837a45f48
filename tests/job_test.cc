// Job files: every documented key is read, and bad input fails with a message
// naming the file and the field.
#include "calib/engine/job.h"

#include <gtest/gtest.h>

#include "datasets/io/json_reader.h"
#include "tests/job_fixture.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::ScratchDir;
using test::Source;
using test::WriteFile;

// A valid job against the bundled dataset, with the top-level keys of `extra`
// added (or replaced) and `parameters` as its parameters block.
nlohmann::json JobWith(const nlohmann::json& extra, const nlohmann::json& parameters = {{"free", {"r_elbow"}}}) {
  nlohmann::json job = test::JobBuilder(Source("models/robots/icub_v1.json"))
                           .Dataset("skin_touch", Source("datasets/data/icub_selftouch/dataset.json"))
                           .Set("parameters", parameters)
                           .json();
  if (!extra.is_null()) job.update(extra);
  return job;
}

// The error of loading `text` as job.json ("": none).
std::string LoadTextError(const std::string& text) {
  const auto dir = ScratchDir("job");
  WriteFile(dir / "job.json", text);
  try {
    LoadJob(dir / "job.json", SilentReporter());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
std::string LoadError(const nlohmann::json& job) { return LoadTextError(job.dump(2)); }

TEST(Job, LoadsDocumentedKeys) {
  const auto dir = ScratchDir("job");
  const nlohmann::json solver = {{"linear_solver", "dense_normal_cholesky"},
                                 {"trust_region_strategy", "dogleg"},
                                 {"max_iterations", 7},
                                 {"function_tolerance", 1e-9},
                                 {"gradient_tolerance", 1e-11},
                                 {"parameter_tolerance", 1e-9},
                                 {"num_threads", 2},
                                 {"loss", {{"type", "huber"}, {"scale", 2.5}}}};
  const nlohmann::json parameters = {{"free", {"r_*"}},
                                     {"fixed", {"r_wrist_yaw.alpha"}},
                                     {"bounds", {{"r_elbow.a", {0.0, 0.03}}}},
                                     {"priors", {{"r_elbow.d", {{"sigma", 0.001}}}}}};
  test::WriteJson(dir / "job.json",
                  JobWith({{"name", "t"},
                           {"description", "d"},
                           {"perturbation", {{"fraction", 0.1}, {"trials", 3}, {"seed", 4}}},
                           {"solver", solver}},
                          parameters));
  const CalibrationProblem job = LoadJob(dir / "job.json", SilentReporter());
  EXPECT_EQ(job.name, "t");
  EXPECT_EQ(job.perturbation.trials, 3);
  EXPECT_DOUBLE_EQ(job.perturbation.fraction, 0.1);
  EXPECT_EQ(job.solver.linear_solver, LinearSolver::kDenseNormalCholesky);
  EXPECT_EQ(job.solver.trust_region_strategy, TrustRegion::kDoglegTraditional);
  EXPECT_EQ(job.solver.max_iterations, 7);
  EXPECT_EQ(job.solver.num_threads, 2);
  EXPECT_EQ(job.datasets[0].spec.loss.type, LossType::kHuber);
  EXPECT_DOUBLE_EQ(job.datasets[0].spec.loss.scale, 2.5);
  // r_* matches r_torso_yaw, the 7 right-arm joints and the right eye tilt and
  // pan links (10 joints), and the r_index_tip frame's pose (6), minus one
  // fixed value.
  EXPECT_EQ(job.parameters.NumFree(), 10 * 4 + 6 - 1);
  const int elbow = job.model->JointIndex("r_elbow");
  EXPECT_DOUBLE_EQ(job.parameters.upper[elbow][kDhA], 0.03);
  EXPECT_TRUE(job.parameters.prior[elbow][kDhD].active);
  EXPECT_DOUBLE_EQ(job.parameters.prior[elbow][kDhD].mean, job.model->joints[elbow].p[kDhD]);
}

TEST(Job, UnknownKeyIsAnError) {
  const std::string e = LoadError(JobWith({{"solver", {{"max_iteration", 10}}}}));
  EXPECT_NE(e.find("job.json: solver.max_iteration: unknown key"), std::string::npos) << e;
}

TEST(Job, UnknownTopLevelKeyIsAnError) {
  const std::string e = LoadError(JobWith({{"outptu", "x"}}));
  EXPECT_NE(e.find("outptu: unknown key"), std::string::npos) << e;
}

TEST(Job, MalformedJsonNamesTheFile) {
  const std::string e = LoadTextError("{\"robot\": \"x\",\n  \"datasets\": [}");
  EXPECT_NE(e.find("job.json: malformed JSON"), std::string::npos) << e;
  EXPECT_NE(e.find("line 2"), std::string::npos) << e;
}

TEST(Job, WrongTypeNamesFieldAndValue) {
  const std::string e = LoadError(JobWith({{"solver", {{"max_iterations", "lots"}}}}));
  EXPECT_NE(e.find("solver.max_iterations: expected an integer in [1, 1000000], got string"), std::string::npos) << e;
}

TEST(Job, DoglegWithAnIterativeLinearSolverIsAnError) {
  const std::string e =
      LoadError(JobWith({{"solver", {{"linear_solver", "cgnr"}, {"trust_region_strategy", "dogleg"}}}}));
  EXPECT_NE(e.find("solver.trust_region_strategy: dogleg needs a factorizing linear solver"), std::string::npos) << e;
}

TEST(Job, PatternMatchingNothingIsAnError) {
  const std::string e = LoadError(JobWith({}, {{"free", {"r_elbo.a"}}}));
  EXPECT_NE(e.find("parameters.free: 'r_elbo.a' matches no parameter"), std::string::npos) << e;
}

TEST(Job, NoFreeParameterIsAnError) {
  const std::string e = LoadError(JobWith({}, {{"free", {"r_elbow"}}, {"fixed", {"r_elbow"}}}));
  EXPECT_NE(e.find("nothing to calibrate"), std::string::npos) << e;
}

TEST(Job, BadChoicesAndRangesAreErrors) {
  EXPECT_NE(LoadError(JobWith({{"solver", {{"linear_solver", "magic"}}}})).find("expected one of"), std::string::npos);
  EXPECT_NE(LoadError(JobWith({{"solver", {{"loss", {{"type", "huber"}, {"scale", -1}}}}}}))
                .find("solver.loss.scale: expected a positive number"),
            std::string::npos);
  EXPECT_NE(LoadError(JobWith({{"perturbation", {{"fraction", 30}}}})).find("perturbation.fraction"),
            std::string::npos);
  EXPECT_NE(LoadError(JobWith({}, {{"free", {"r_elbow"}}, {"bounds", {{"r_elbow.a", {0.1, 0.2}}}}}))
                .find("outside the bounds"),
            std::string::npos);
}

TEST(Job, MissingRobotFileIsNamed) {
  const std::string e = LoadError(test::JobBuilder("nope.json").Free({"x"}).json());
  EXPECT_NE(e.find("nope.json: no such file"), std::string::npos) << e;
}

}  // namespace
}  // namespace calib
